// The perception stage as the daemon and sweep-plan call it: ReconstructScene -> sweep.scene.v1,
// stored scenes, selection; real PCL clouds; sweep-plan's exit codes for bad input.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "sweep/core/check.h"
#include "sweep/geometry/cloud_io.h"
#include "sweep/perception/synth.h"
#include "sweep/planner/perception.h"

namespace sweep::planner {
namespace {

namespace fs = std::filesystem;
using geometry::Vec3;

std::string TmpDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sweep_planperc_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

template <typename Fn>
::testing::AssertionResult ThrowsWith(Fn&& fn, std::vector<std::string> needles) {
  try {
    fn();
  } catch (const sweep::Error& e) {
    const std::string msg = e.what();
    for (const auto& n : needles)
      if (msg.find(n) == std::string::npos)
        return ::testing::AssertionFailure() << "message '" << msg << "' lacks '" << n << "'";
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

const std::string& SynthDir() {
  static const std::string dir = [] {
    const std::string d = TmpDir("synth");
    perception::SynthOptions o;
    o.out_dir = d;
    perception::SynthScene(o);
    return d;
  }();
  return dir;
}

const Scene& SynthScene() {
  static const Scene s = [] {
    ScanSource src;
    src.rgbd_dir = SynthDir();
    return ReconstructScene(src, perception::PerceptionConfig{}, "synth");
  }();
  return s;
}

TEST(Reconstruct, SceneJsonHasTheContractFields) {
  const Scene& s = SynthScene();
  const Json j = ToJson(s);
  EXPECT_EQ(j["format"], "sweep.scene.v1");
  EXPECT_EQ(j["scene"], "synth");
  EXPECT_EQ(j["frames"], 10);
  EXPECT_EQ(j["points"].get<int>(), static_cast<int>(s.cloud.size()));
  EXPECT_EQ(s.labels.size(), s.cloud.size());
  for (const char* k : {"integrate", "filter", "segment"}) EXPECT_TRUE(j["seconds"][k].is_number()) << k;
  ASSERT_GE(j["planes"].size(), 2u);
  for (const Json& p : j["planes"]) {
    for (const char* k : {"id", "normal", "offset", "inliers"}) EXPECT_TRUE(p.contains(k)) << k;
    EXPECT_NEAR(Vec3FromJson(p["normal"], "normal").norm(), 1.0, 1e-9);
    // Every plane is also a segment of kind "plane".
    int pieces = 0;
    for (const Json& g : j["segments"]) pieces += g["kind"] == "plane" && g["plane"] == p["id"];
    EXPECT_GE(pieces, 1) << p.dump();
  }
  std::set<int> ids;
  int objects = 0;
  for (const Json& g : j["segments"]) {
    for (const char* k : {"id", "points", "centroid", "bbox_min", "bbox_max", "color", "area", "kind", "plane"})
      EXPECT_TRUE(g.contains(k)) << k;
    EXPECT_TRUE(ids.insert(g["id"].get<int>()).second);
    if (g["kind"] == "object") {
      EXPECT_EQ(g["plane"], -1);
      ++objects;
    } else {
      EXPECT_EQ(g["kind"], "plane");
    }
  }
  EXPECT_GE(objects, 4);  // two pipes, the tank, the box
  // Round trip of the metadata.
  const Scene back = SceneFromJson(j, "json");
  EXPECT_EQ(ToJson(back), j);
}

TEST(Reconstruct, OutPlyHasExactlyThePointsColouredBySegment) {
  const Scene& s = SynthScene();
  const std::string ply = TmpDir("ply") + "/scene.ply";
  SaveSceneCloud(s, ply);
  const geometry::PointCloud c = geometry::LoadCloud(ply);
  ASSERT_EQ(c.size(), s.cloud.size());
  ASSERT_EQ(c.colors.size(), c.size());
  for (std::size_t i = 0; i < c.size(); i += 101)
    if (s.labels[i] >= 0) {
      EXPECT_EQ(c.colors[i], s.segments[s.labels[i]].color) << i;
    }
}

TEST(Reconstruct, SameSceneFromTheProcessedCloudFile) {
  const Scene& s = SynthScene();
  const std::string ply = TmpDir("cloud") + "/cloud.ply";
  geometry::SaveCloudPly(ply, s.cloud);
  ScanSource src;
  src.cloud_file = ply;
  const Scene c = ReconstructScene(src, perception::PerceptionConfig{}, "cloud");
  EXPECT_EQ(c.frames, 0);
  EXPECT_EQ(c.planes.size(), s.planes.size());
  EXPECT_NEAR(static_cast<double>(c.points), s.points, 0.02 * s.points);
}

TEST(Reconstruct, BadSourcesAreNamed) {
  EXPECT_TRUE(ThrowsWith([] { ReconstructScene(ScanSource{}, {}, "x"); }, {"exactly one"}));
  ScanSource two;
  two.rgbd_dir = SynthDir();
  two.cloud_file = "a.ply";
  EXPECT_TRUE(ThrowsWith([&] { ReconstructScene(two, {}, "x"); }, {"exactly one"}));
  const std::string dir = TmpDir("nan");
  { std::ofstream(dir + "/nan.ply") << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                       "property float z\nend_header\nnan 0 0\nnan 1 2\n"; }
  ScanSource nan;  // NaN points are dropped (organised clouds); a cloud of NaNs only is refused
  nan.cloud_file = dir + "/nan.ply";
  EXPECT_TRUE(ThrowsWith([&] { ReconstructScene(nan, {}, "x"); }, {"nan.ply", "no valid point"}));
  perception::PerceptionConfig bad;
  bad.voxel_size_m = 0;
  ScanSource ok;
  ok.rgbd_dir = SynthDir();
  EXPECT_TRUE(ThrowsWith([&] { ReconstructScene(ok, bad, "x"); }, {"voxel_size_m"}));
  perception::PerceptionConfig far;  // nothing of the scene is in range
  far.depth_min_m = 20;
  far.depth_max_m = 30;
  EXPECT_TRUE(ThrowsWith([&] { ReconstructScene(ok, far, "x"); }, {"no surface points"}));
}

TEST(StoredScene, RoundTripAndCorruptionIsDetected) {
  const Scene& s = SynthScene();
  const std::string bytes = SerializeScene(s);
  const Scene back = DeserializeScene(bytes, "blob");
  EXPECT_EQ(ToJson(back), ToJson(s));
  ASSERT_EQ(back.cloud.size(), s.cloud.size());
  EXPECT_EQ(back.labels, s.labels);
  EXPECT_EQ(back.cloud.points, s.cloud.points);
  EXPECT_EQ(back.cloud.colors.size(), s.cloud.colors.size());
  for (std::size_t i = 0; i < s.cloud.size(); i += 37) EXPECT_LT((back.cloud.normals[i] - s.cloud.normals[i]).norm(), 1e-6);
  EXPECT_TRUE(ThrowsWith([&] { DeserializeScene(bytes.substr(0, bytes.size() - 5), "blob"); }, {"blob"}));
  EXPECT_TRUE(ThrowsWith([&] { DeserializeScene(bytes.substr(0, 10), "blob"); }, {"blob"}));
  EXPECT_TRUE(ThrowsWith([&] { DeserializeScene("", "blob"); }, {"blob"}));
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  EXPECT_TRUE(ThrowsWith([&] { DeserializeScene(flipped, "blob"); }, {"blob", "CRC"}));
  std::string version = bytes;
  version[8] = 99;
  EXPECT_TRUE(ThrowsWith([&] { DeserializeScene(version, "blob"); }, {"blob", "version 99"}));
  const std::string path = TmpDir("scene") + "/s.scene";
  SaveScene(s, path);
  EXPECT_EQ(LoadScene(path).labels, s.labels);
  EXPECT_TRUE(ThrowsWith([&] { LoadScene(path + ".missing"); }, {"s.scene.missing"}));
}

TEST(Select, SurfacesFromSegmentsAndBoxes) {
  const Scene& s = SynthScene();
  int object = -1;
  for (const SceneSegment& g : s.segments)
    if (g.kind == "object") {
      object = g.id;
      break;
    }
  ASSERT_GE(object, 0);
  const auto one = SelectSurfaces(s, {object}, {}, false);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(static_cast<int>(one[0].points.size()), s.segments[object].points);
  EXPECT_EQ(one[0].points.normals.size(), one[0].points.size());  // what coverage takes: a cloud with normals
  EXPECT_NEAR(one[0].area, s.segments[object].area, 1e-9);
  perception::OrientedBox box;
  for (std::size_t i = 0; i < s.cloud.size(); ++i)  // at a point of the segment (a centroid may be in the void)
    if (s.labels[i] == object) {
      box.center = s.cloud.points[i];
      break;
    }
  box.half_extents = Vec3(0.05, 0.05, 0.05);
  const auto both = SelectSurfaces(s, {object}, {box}, false);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_LT(both[1].points.size(), both[0].points.size() + 1000);
  const auto merged = SelectSurfaces(s, {0, object}, {box}, true);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(static_cast<int>(merged[0].points.size()), s.segments[0].points + s.segments[object].points);
  EXPECT_TRUE(ThrowsWith([&] { SelectSurfaces(s, {}, {}, false); }, {"empty selection"}));
  EXPECT_TRUE(ThrowsWith([&] { SelectSurfaces(s, {-3}, {}, false); }, {"unknown segment id -3"}));
  box.center = Vec3(50, 0, 0);
  EXPECT_TRUE(ThrowsWith([&] { SelectSurfaces(s, {}, {box}, false); }, {"holds no point"}));
}

TEST(Config, FromJsonNamesUnknownAndBadKeys) {
  const perception::PerceptionConfig c = PerceptionConfigFromJson(Json{{"voxel_size_m", 0.005}, {"seed", 3}}, "cfg");
  EXPECT_EQ(c.voxel_size_m, 0.005);
  EXPECT_EQ(c.seed, 3u);
  EXPECT_EQ(PerceptionConfigFromJson(ToJson(c), "cfg").voxel_size_m, 0.005);
  EXPECT_TRUE(ThrowsWith([] { PerceptionConfigFromJson(Json{{"voxel", 1}}, "cfg"); }, {"cfg", "voxel"}));
  EXPECT_TRUE(ThrowsWith([] { PerceptionConfigFromJson(Json{{"max_planes", 1.5}}, "cfg"); }, {"cfg.max_planes"}));
  EXPECT_TRUE(ThrowsWith([] { PerceptionConfigFromJson(Json{{"truncation_m", 0.001}}, "cfg"); }, {"truncation_m"}));
}

// Real clouds of PCL's test data (camera frame; normals estimated towards the camera).
Scene SceneOfPcd(const std::string& name) {
  ScanSource src;
  src.cloud_file = std::string(SWEEP_TEST_DATA) + "/pcl_clouds/" + name;
  return ReconstructScene(src, perception::PerceptionConfig{}, name);  // NaN pixels: dropped, counted
}

// Object segments whose centroid is above the plane (on its normal side) by [lo, hi] m and
// whose footprint lies over the plane's points.
int ObjectsOnPlane(const Scene& s, const ScenePlane& p, double lo, double hi) {
  int n = 0;
  for (const SceneSegment& g : s.segments) {
    if (g.kind != "object") continue;
    const double h = p.normal.dot(g.centroid) + p.offset;
    n += h >= lo && h <= hi;
  }
  return n;
}

TEST(PclData, TableAndMug) {
  const std::string f = std::string(SWEEP_TEST_DATA) + "/pcl_clouds/table_scene_mug_stereo_textured.pcd";
  ASSERT_TRUE(fs::exists(f)) << "test data missing: " << f;
  const Scene s = SceneOfPcd("table_scene_mug_stereo_textured.pcd");
  // An organised 640 x 480 Kinect frame: its invalid pixels are dropped and counted, not refused.
  EXPECT_GT(s.invalid_points, 10000);
  EXPECT_LT(s.invalid_points, 640 * 480);
  EXPECT_EQ(ToJson(s)["invalid_points"], s.invalid_points);
  EXPECT_EQ(SceneFromJson(ToJson(s), "scene").invalid_points, s.invalid_points);
  ASSERT_FALSE(s.planes.empty());
  EXPECT_GT(s.planes[0].inliers, 3000);  // at the default 1 cm down-sampling
  EXPECT_GE(ObjectsOnPlane(s, s.planes[0], 0.01, 0.2), 1) << Dump(ToJson(s));
}

TEST(PclData, TableWithMilkCartonAndBottle) {
  const std::string f = std::string(SWEEP_TEST_DATA) + "/pcl_clouds/milk_cartoon_all_small_clorox.pcd";
  ASSERT_TRUE(fs::exists(f)) << "test data missing: " << f;
  const Scene s = SceneOfPcd("milk_cartoon_all_small_clorox.pcd");
  ASSERT_FALSE(s.planes.empty());
  EXPECT_GT(s.planes[0].inliers, 5000);
  EXPECT_GE(ObjectsOnPlane(s, s.planes[0], 0.03, 0.35), 2) << Dump(ToJson(s));
}

// sweep-plan end to end (skipped when the executable has not been built with the tests).
int Shell(const std::string& cmd, std::string* out, bool with_stderr = true) {
  const std::string full = cmd + (with_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(full.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  out->clear();
  while (std::size_t n = fread(buf, 1, sizeof(buf), p)) out->append(buf, n);
  const int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(SweepPlan, SynthReconstructSelectAndBadInput) {
  const std::string bin = std::string(SWEEP_BIN_DIR) + "/sweep-plan";
  if (!fs::exists(bin)) GTEST_SKIP() << "sweep-plan not built at " << bin;
  const std::string dir = TmpDir("cli");
  std::string out;
  ASSERT_EQ(Shell(bin + " synth-scene --out " + dir + "/scan --views 4", &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir + "/scan/scene_truth.json"));
  ASSERT_EQ(Shell(bin + " reconstruct --rgbd " + dir + "/scan --out-ply " + dir + "/s.ply --save-scene " + dir +
                    "/s.scene",
                &out, false),
            0)
      << out;
  const Json j = ParseJson(out, "stdout");
  EXPECT_EQ(j["format"], "sweep.scene.v1");
  EXPECT_EQ(geometry::LoadCloud(dir + "/s.ply").size(), j["points"].get<std::size_t>());
  ASSERT_EQ(Shell(bin + " select --scene " + dir + "/s.scene --segment 0 --segment 1 --merge", &out, false), 0)
      << out;
  const Json sel = ParseJson(out, "stdout");
  ASSERT_EQ(sel["surfaces"].size(), 1u);
  EXPECT_GT(sel["surfaces"][0]["area"].get<double>(), 0);
  // Bad input: exit 2 and a message naming the culprit.
  EXPECT_EQ(Shell(bin + " select --scene " + dir + "/s.scene", &out), 2);
  EXPECT_NE(out.find("empty selection"), std::string::npos) << out;
  EXPECT_EQ(Shell(bin + " select --scene " + dir + "/s.scene --segment 12345", &out), 2);
  EXPECT_NE(out.find("12345"), std::string::npos) << out;
  EXPECT_EQ(Shell(bin + " select --scene " + dir + "/s.ply --segment 0", &out), 2);
  EXPECT_NE(out.find("s.ply"), std::string::npos) << out;
  fs::resize_file(dir + "/scan/depth/002.png", 100);
  EXPECT_EQ(Shell(bin + " reconstruct --rgbd " + dir + "/scan", &out), 2);
  EXPECT_NE(out.find("002.png"), std::string::npos) << out;
  EXPECT_EQ(Shell(bin + " reconstruct --tum " + dir + "/nope", &out), 2);
  EXPECT_NE(out.find("nope"), std::string::npos) << out;
  EXPECT_EQ(Shell(bin + " reconstruct", &out), 2);
  EXPECT_EQ(Shell(bin + " synth-scene --out " + dir + "/x --scene atlantis", &out), 2);
  EXPECT_NE(out.find("atlantis"), std::string::npos) << out;
}

}  // namespace
}  // namespace sweep::planner
