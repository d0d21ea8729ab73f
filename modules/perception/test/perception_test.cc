// Perception stages on the built-in synthetic scene (exact truth) and on real TUM RGB-D frames.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <cstdio>
#include <set>

#include "sweep/core/check.h"
#include "sweep/geometry/image.h"
#include "sweep/perception/config.h"
#include "sweep/perception/filters.h"
#include "sweep/perception/scan.h"
#include "sweep/perception/segmentation.h"
#include "sweep/perception/selection.h"
#include "sweep/perception/synth.h"
#include "sweep/perception/tsdf.h"

namespace sweep::perception {
namespace {

namespace fs = std::filesystem;
using geometry::PointCloud;
using geometry::Vec3;

std::string TmpDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sweep_perc_" + std::to_string(::getpid()) + "_" + name);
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

// Unsigned distance of p_W to the surface of a made object.
double DistanceToObject(const SynthObject& o, const Vec3& p_W) {
  const Vec3 p = o.X_WO.inverse() * p_W;
  if (o.type == "box") {
    const Vec3 q = p.cwiseAbs() - 0.5 * o.dimensions;
    return std::abs(q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0));
  }
  if (o.type == "cylinder") {
    const Eigen::Vector2d d(std::hypot(p.x(), p.y()) - o.dimensions.x(), std::abs(p.z()) - 0.5 * o.dimensions.z());
    return std::abs(d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0));
  }
  return std::abs(p.norm() - o.dimensions.x());  // sphere
}

// The nearest made object, or nullptr when none is within tol.
const SynthObject* NearestObject(const std::vector<SynthObject>& objects, const Vec3& p, double tol) {
  double best = tol;
  const SynthObject* o = nullptr;
  for (const SynthObject& q : objects) {
    const double d = DistanceToObject(q, p);
    if (d <= best) {
      best = d;
      o = &q;
    }
  }
  return o;
}

struct Pipeline {
  PerceptionConfig config;
  Scan scan;
  PointCloud surface;  // TSDF output
  PointCloud cloud;    // filtered
  Segmentation seg;
};

// synth scene -> rgbd layout on disk -> loader -> TSDF -> filters -> segmentation.
Pipeline RunSynth(const std::string& dir, double noise) {
  SynthOptions so;
  so.out_dir = dir;
  so.noise_sigma_m = noise;
  SynthScene(so);
  Pipeline p;
  p.scan = LoadRgbdScan(dir);
  TsdfOptions t;
  t.voxel_size_m = p.config.voxel_size_m;
  t.truncation_m = p.config.truncation_m;
  TsdfVolume vol(t);
  for (const ScanFrame& f : p.scan.frames) vol.Integrate(f.depth, f.color, p.scan.intrinsics, p.scan.depth_scale, f.X_WC);
  p.surface = vol.ExtractSurface(p.config.min_extract_weight);
  p.cloud = VoxelDownsample(p.surface, p.config.downsample_leaf_m);
  p.cloud = Subset(p.cloud, RadiusInliers(p.cloud, p.config.outlier_radius_m, p.config.outlier_min_neighbors));
  p.seg = SegmentScene(p.cloud, p.config);
  return p;
}

const Pipeline& SynthClean() {
  static const Pipeline p = RunSynth(TmpDir("clean"), 0.0);
  return p;
}

TEST(Synth, WritesRgbdLayoutAndTruth) {
  const std::string dir = TmpDir("layout");
  SynthOptions so;
  so.out_dir = dir;
  so.views = 3;
  const SynthResult r = SynthScene(so);
  EXPECT_EQ(r.frames, 3);
  for (const char* f : {"intrinsics.json", "frames.txt", "scene_truth.json", "depth/000.png", "color/002.png"})
    EXPECT_TRUE(fs::exists(fs::path(dir) / f)) << f;
  const Scan scan = LoadRgbdScan(dir);
  ASSERT_EQ(scan.frames.size(), 3u);
  EXPECT_EQ(scan.intrinsics.width, so.width);
  EXPECT_DOUBLE_EQ(scan.depth_scale, 5000.0);
  std::set<std::string> groups;
  for (const SynthObject& o : r.objects) groups.insert(o.group);
  for (const char* g : {"floor", "wall", "pipe_vertical", "pipe_horizontal", "tank", "box"}) EXPECT_TRUE(groups.count(g)) << g;
  EXPECT_THROW(SynthSceneObjects("no-such-scene"), sweep::Error);
  so.noise_sigma_m = -1;
  EXPECT_TRUE(ThrowsWith([&] { SynthScene(so); }, {"noise"}));
}

TEST(Tsdf, SinglePlaneFrameIsRecoveredWithNormalsTowardsCamera) {
  CameraIntrinsics K{160, 120, 130, 130, 79.5, 59.5};
  geometry::DepthImage d{K.width, K.height, std::vector<std::uint16_t>(160 * 120, 5000)};  // plane z = 1 m
  TsdfVolume vol(TsdfOptions{});
  geometry::Iso3 X_WC = geometry::Iso3::Identity();
  X_WC.translation() = Vec3(0.1, -0.2, 0.3);
  EXPECT_EQ(vol.Integrate(d, {}, K, 5000.0, X_WC), 160 * 120);
  const PointCloud c = vol.ExtractSurface(1.0);
  ASSERT_GT(c.size(), 1000u);
  ASSERT_EQ(c.normals.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_NEAR(c.points[i].z(), 1.3, 0.002) << i;
    ASSERT_LT(c.normals[i].z(), -0.95) << i;  // towards the camera at z = 0.3
  }
  double s = 0;
  ASSERT_TRUE(vol.Sample(Vec3(0.1, -0.2, 1.28), &s));
  EXPECT_NEAR(s, 0.02, 0.003);
  ASSERT_TRUE(vol.Sample(Vec3(0.1, -0.2, 1.32), &s));
  EXPECT_NEAR(s, -0.02, 0.003);
  EXPECT_FALSE(vol.Sample(Vec3(5, 5, 5), &s));
  EXPECT_GT(vol.num_blocks(), 0u);
  EXPECT_THROW(vol.Integrate(geometry::DepthImage{10, 10, std::vector<std::uint16_t>(100, 1)}, {}, K, 5000, X_WC),
               sweep::Error);
  TsdfOptions bad;
  bad.truncation_m = 0.001;
  EXPECT_TRUE(ThrowsWith([&] { TsdfVolume v(bad); }, {"truncation_m"}));
  // The memory bound: the plane needs more blocks than allowed; refused naming the bound.
  TsdfOptions small;
  small.max_blocks = 10;
  TsdfVolume tight(small);
  EXPECT_TRUE(ThrowsWith([&] { tight.Integrate(d, {}, K, 5000.0, X_WC); }, {"max_blocks 10", "voxel_size_m"}));
  EXPECT_LE(tight.num_blocks(), 10u);
}

TEST(Filters, VoxelDownsampleOutliersNormalsArea) {
  PointCloud c;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) c.points.emplace_back(0.0025 * i, 0.0025 * j, 0.0);  // 25 cm square, 4 pts/cm
  c.points.emplace_back(0.1, 0.1, 0.5);  // an outlier
  const PointCloud d = VoxelDownsample(c, 0.01);
  EXPECT_EQ(d.size(), 26u * 26u + 1u);  // cells centred on multiples of 1 cm: 0 .. 0.25 m are 26 a side
  const std::vector<int> in = RadiusInliers(d, 0.03, 4);
  EXPECT_EQ(in.size(), 26u * 26u);
  PointCloud f = Subset(d, in);
  EstimateNormals(f, 0.03, Vec3(0, 0, 1));
  for (const Vec3& n : f.normals) ASSERT_GT(n.z(), 0.999);
  EXPECT_NEAR(SurfaceAreaEstimate(f.points, f.normals, 0.01), 0.0625, 0.007);  // up to a cell row at the rim
  EXPECT_THROW(VoxelDownsample(c, 0.0), sweep::Error);
  EXPECT_THROW(VoxelDownsample(c, 1e-9), sweep::Error);  // extent / leaf too large: error, not the input back
}

TEST(Filters, RadiusInliersAgreeWithBruteForce) {
  // Dense blobs (kept by the octant shortcut), sparse points around them (searched), on both
  // sides of the origin (negative cell coordinates), for a few neighbour counts.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> blob(0, 0.01);
  std::uniform_real_distribution<double> wide(-0.4, 0.4);
  PointCloud c;
  for (int b = 0; b < 6; ++b) {
    const Vec3 centre(wide(rng), wide(rng), wide(rng));
    for (int i = 0; i < 300; ++i) c.points.push_back(centre + Vec3(blob(rng), blob(rng), blob(rng)));
  }
  for (int i = 0; i < 2000; ++i) c.points.emplace_back(wide(rng), wide(rng), wide(rng));
  for (int k : {1, 4, 9}) {
    const double r = 0.03;
    std::vector<int> brute;
    for (std::size_t i = 0; i < c.size(); ++i) {
      int n = 0;
      for (std::size_t j = 0; j < c.size(); ++j) n += j != i && (c.points[j] - c.points[i]).squaredNorm() <= r * r;
      if (n >= k) brute.push_back(static_cast<int>(i));
    }
    EXPECT_EQ(RadiusInliers(c, r, k), brute) << "min_neighbors " << k;
  }
}

TEST(Clustering, ComponentsBySizeAndAgreesWithPcl) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Vec3> pts;
  const int sizes[3] = {500, 300, 120};
  const Vec3 centres[3] = {{0, 0, 0}, {0.5, 0, 0}, {0, 0.5, 0.2}};
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < sizes[k]; ++i) pts.push_back(centres[k] + Vec3(u(rng), u(rng), u(rng)));
  pts.emplace_back(2, 2, 2);
  std::vector<int> idx(pts.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  int n = 0;
  const std::vector<int> lab = EuclideanClusters(pts, idx, 0.03, 50, &n);
  ASSERT_EQ(n, 3);
  for (int k = 0, i = 0; k < 3; ++k)
    for (int j = 0; j < sizes[k]; ++j, ++i) ASSERT_EQ(lab[i], k);
  EXPECT_EQ(lab.back(), -1);
  std::vector<int> pcl_lab;
  int pcl_n = 0;
  if (!EuclideanClustersPcl(pts, 0.03, 50, &pcl_lab, &pcl_n)) GTEST_SKIP() << "built without PCL";
  EXPECT_EQ(pcl_n, n);
  std::map<int, int> map;  // ours -> pcl's, must be a bijection
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (lab[i] < 0) {
      EXPECT_EQ(pcl_lab[i], -1);
      continue;
    }
    auto [it, fresh] = map.emplace(lab[i], pcl_lab[i]);
    ASSERT_EQ(it->second, pcl_lab[i]) << i;
  }
}

// A 2 m x 2 m floor at 1 cm, a 0.3 x 0.3 x 0.4 m box on it whose foot is rounded the way a
// TSDF rounds it (a ring 0-2 cm high with normals 30 degrees off vertical), and a loose slab of
// noise 2 cm above the floor: the box is one object without its ring, the slab joins the floor.
TEST(Segmentation, PlaneFringesAreNoObjects) {
  PointCloud c;
  auto add = [&](const Vec3& p, const Vec3& n, int tag) {
    c.points.push_back(p);
    c.normals.push_back(n.normalized());
    return tag;
  };
  std::vector<int> tag;  // 0 floor, 1 box, 2 ring, 3 slab
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) {
      const Vec3 p(-1 + 0.01 * i, -1 + 0.01 * j, 0);
      if (std::abs(p.x()) < 0.17 && std::abs(p.y()) < 0.17) continue;  // under the box and its ring
      tag.push_back(add(p, Vec3::UnitZ(), 0));
    }
  for (int k = 0; k < 120; ++k)  // box sides from 2 cm up, top
    for (int h = 2; h <= 40; ++h) {
      const double t = -0.15 + 0.3 * k / 120, z = 0.01 * h;
      tag.push_back(add(Vec3(t, -0.15, z), -Vec3::UnitY(), 1));
      tag.push_back(add(Vec3(t, 0.15, z), Vec3::UnitY(), 1));
      tag.push_back(add(Vec3(-0.15, t, z), -Vec3::UnitX(), 1));
      tag.push_back(add(Vec3(0.15, t, z), Vec3::UnitX(), 1));
    }
  for (int i = 0; i <= 30; ++i)
    for (int j = 0; j <= 30; ++j) tag.push_back(add(Vec3(-0.15 + 0.01 * i, -0.15 + 0.01 * j, 0.4), Vec3::UnitZ(), 1));
  for (int k = 0; k < 120; ++k)  // the rounded foot: 2 cm out from the sides, 0-2 cm high
    for (int r = 0; r <= 2; ++r) {
      const double t = -0.15 + 0.3 * k / 120, o = 0.15 + 0.01 * r, z = 0.01 * (2 - r), lean = std::tan(M_PI / 6);
      tag.push_back(add(Vec3(t, -o, z), Vec3(0, -lean, 1), 2));
      tag.push_back(add(Vec3(t, o, z), Vec3(0, lean, 1), 2));
      tag.push_back(add(Vec3(-o, t, z), Vec3(-lean, 0, 1), 2));
      tag.push_back(add(Vec3(o, t, z), Vec3(lean, 0, 1), 2));
    }
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 10; ++j) tag.push_back(add(Vec3(0.4 + 0.01 * i, 0.5 + 0.01 * j, 0.02), Vec3::UnitZ(), 3));
  PerceptionConfig cfg;
  cfg.min_plane_inliers = 1000;
  cfg.max_planes = 1;  // the floor (the box's sides would be planes too)
  const Segmentation seg = SegmentScene(c, cfg);
  ASSERT_EQ(seg.planes.size(), 1u);
  int objects = 0, box = -1;
  for (const Segment& s : seg.segments) {
    if (s.kind != SegmentKind::kObject) continue;
    ++objects;
    box = s.id;
  }
  EXPECT_EQ(objects, 1);
  EXPECT_EQ(seg.merged_objects, 1);  // the slab, a piece of the floor
  int box_points = 0, ring_in_box = 0, slab_labelled = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    box_points += tag[i] == 1 && seg.labels[i] == box;
    ring_in_box += tag[i] == 2 && seg.labels[i] == box;
    slab_labelled += tag[i] == 3 && seg.labels[i] >= 0;
  }
  EXPECT_EQ(box_points, 4 * 120 * 39 + 31 * 31);
  EXPECT_EQ(ring_in_box, 0);
  EXPECT_EQ(slab_labelled, 500);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (tag[i] == 3) {
      EXPECT_EQ(seg.segments[seg.labels[i]].plane, seg.planes[0].id);
    }
  }
  EXPECT_GE(seg.fringe_points, 4 * 120 * 3);
  // Off: the ring stays with the box and the slab is an object.
  cfg.fringe_distance_m = 0;
  const Segmentation raw = SegmentScene(c, cfg);
  EXPECT_EQ(raw.fringe_points, 0);
  int raw_objects = 0;
  for (const Segment& s : raw.segments) raw_objects += s.kind == SegmentKind::kObject;
  EXPECT_EQ(raw_objects, 2);
}

TEST(SynthPipeline, PlanesWithinTwoDegreesAndOneCentimetre) {
  const Pipeline& p = SynthClean();
  ASSERT_GE(p.seg.planes.size(), 2u);
  struct Truth {
    Vec3 n;
    double d;
  };
  for (const Truth& t : {Truth{Vec3(0, 0, 1), 0.0}, Truth{Vec3(0, -1, 0), 2.0}}) {
    bool found = false;
    for (const Plane& pl : p.seg.planes) {
      const double deg = std::acos(std::clamp(pl.normal.dot(t.n), -1.0, 1.0)) * 180 / M_PI;
      if (deg < 2.0 && std::abs(pl.offset - t.d) < 0.01) found = true;
    }
    EXPECT_TRUE(found) << "plane n=" << t.n.transpose() << " d=" << t.d;
  }
}

TEST(SynthPipeline, PointsOnTheMadeSurfacesAtConfiguredDensity) {
  const Pipeline& p = SynthClean();
  const std::vector<SynthObject> objects = SynthSceneObjects("plant");
  ASSERT_GT(p.cloud.size(), 20000u);
  int near = 0;
  for (const Vec3& q : p.cloud.points) near += NearestObject(objects, q, 0.01) != nullptr;
  EXPECT_GT(near, 0.98 * p.cloud.size());
  // Density: a down-sampled cloud has at most one point per leaf cell, and on a plane about
  // one per cell (the floor's points per m^2 against 1 / leaf^2).
  const double leaf = p.config.downsample_leaf_m, inv = 1.0 / leaf;
  std::set<std::tuple<int, int, int>> cells;
  for (const Vec3& q : p.cloud.points)
    cells.insert({static_cast<int>(std::floor(q.x() * inv + 0.5)), static_cast<int>(std::floor(q.y() * inv + 0.5)),
                  static_cast<int>(std::floor(q.z() * inv + 0.5))});
  EXPECT_EQ(cells.size(), p.cloud.size());  // one point per leaf cell
  // ... and no holes: on a seen part of the middle wall panel about one point per leaf^2.
  int wall_pts = 0;
  for (const Vec3& q : p.cloud.points)
    wall_pts += q.x() > -0.3 && q.x() < 0.3 && q.z() > 0.6 && q.z() < 1.0 && std::abs(q.y() - 2.0) < 0.01;
  const double per_cell = wall_pts / (0.6 * 0.4) * leaf * leaf;
  EXPECT_GT(per_cell, 0.85);
  EXPECT_LT(per_cell, 1.15);
}

// Each made object is found as its own segment: the segment holding most of the object's
// points is distinct per object, holds >= 85 % of them and is >= 90 % of its group (the valve
// counts with its pipe: it may be a segment of its own or part of the pipe's). The wall's
// panels are plane segments of one plane, none spanning two panels.
::testing::AssertionResult ObjectsFound(const Pipeline& p, double tol, double purity = 0.9) {
  const std::vector<SynthObject> objects = SynthSceneObjects("plant");
  std::map<std::string, std::map<int, int>> by_name, by_group;  // -> segment -> points
  std::map<int, int> seg_total;
  for (std::size_t i = 0; i < p.cloud.size(); ++i) {
    const int s = p.seg.labels[i];
    if (s >= 0) ++seg_total[s];
    const SynthObject* o = NearestObject(objects, p.cloud.points[i], tol);
    if (!o) continue;
    ++by_name[o->name][s];
    ++by_group[o->group][s];
  }
  auto best_of = [](const std::map<int, int>& m, int* best_n, int* total) {
    int best = -1;
    *best_n = *total = 0;
    for (auto [s, n] : m) {
      *total += n;
      if (s >= 0 && n > *best_n) {
        best = s;
        *best_n = n;
      }
    }
    return best;
  };
  std::set<int> used;
  const std::map<std::string, std::string> group_of = {
      {"pipe_vertical", "pipe_vertical"}, {"pipe_horizontal", "pipe_horizontal"}, {"tank_body", "tank"}, {"box", "box"}};
  for (const auto& [name, group] : group_of) {
    int best_n = 0, total = 0;
    const int best = best_of(by_name[name], &best_n, &total);
    if (best < 0) return ::testing::AssertionFailure() << name << ": no segment";
    if (p.seg.segments[best].kind != SegmentKind::kObject)
      return ::testing::AssertionFailure() << name << ": its segment " << best << " is a plane";
    if (!used.insert(best).second) return ::testing::AssertionFailure() << name << ": shares segment " << best;
    if (best_n < 0.85 * total)
      return ::testing::AssertionFailure() << name << ": segment " << best << " holds " << best_n << " of " << total;
    const int in_group = by_group[group][best];
    if (in_group < purity * seg_total[best])
      return ::testing::AssertionFailure() << name << ": segment " << best << " is only " << in_group << "/"
                                           << seg_total[best] << " " << group;
  }
  std::set<int> wall_planes;
  for (int k = 0; k < 3; ++k) {
    const std::string panel = "wall_panel_" + std::to_string(k);
    int best_n = 0, total = 0;
    const int best = best_of(by_name[panel], &best_n, &total);
    if (best < 0 || p.seg.segments[best].kind != SegmentKind::kPlane)
      return ::testing::AssertionFailure() << panel << ": no plane segment";
    if (!used.insert(best).second) return ::testing::AssertionFailure() << panel << ": shares segment " << best;
    if (best_n < 0.95 * seg_total[best])
      return ::testing::AssertionFailure() << panel << ": segment " << best << " is only " << best_n << "/"
                                           << seg_total[best] << " of it";
    wall_planes.insert(p.seg.segments[best].plane);
  }
  if (wall_planes.size() != 1) return ::testing::AssertionFailure() << "wall panels are not pieces of one plane";
  return ::testing::AssertionSuccess();
}

TEST(SynthPipeline, MadeObjectsAreSeparateSegments) {
  const Pipeline& p = SynthClean();
  EXPECT_TRUE(ObjectsFound(p, 0.01));
  for (const Segment& s : p.seg.segments) {
    EXPECT_GE(s.points, p.config.min_cluster_size);
    EXPECT_EQ(s.kind == SegmentKind::kPlane, s.plane >= 0);
    EXPECT_GT(s.area_m2, 0);
    EXPECT_TRUE((s.bbox_min.array() <= s.centroid.array()).all() && (s.centroid.array() <= s.bbox_max.array()).all());
  }
  for (const Plane& pl : p.seg.planes) {
    bool has_segment = false;
    for (const Segment& s : p.seg.segments) has_segment |= s.plane == pl.id;
    EXPECT_TRUE(has_segment) << "plane " << pl.id;
  }
}

// Object points over a plane, within fringe_distance_m of it and facing like it.
int FringeInObjects(const Pipeline& p, const Segmentation& seg) {
  int n = 0;
  for (std::size_t i = 0; i < p.cloud.size(); ++i) {
    const int s = seg.labels[i];
    if (s < 0 || seg.segments[s].kind != SegmentKind::kObject) continue;
    for (const Plane& pl : seg.planes) {
      if (std::abs(pl.normal.dot(p.cloud.points[i]) + pl.offset) > p.config.fringe_distance_m) continue;
      if (std::abs(pl.normal.dot(p.cloud.normals[i])) < std::cos(M_PI / 4)) continue;
      // over the plane's points: one of them within 5 cm
      bool over = false;
      for (std::size_t j = 0; j < p.cloud.size() && !over; j += 3)
        over = seg.labels[j] >= 0 && seg.segments[seg.labels[j]].plane == pl.id &&
               (p.cloud.points[j] - p.cloud.points[i]).norm() < 0.05;
      n += over;
      if (over) break;
    }
  }
  return n;
}

TEST(SynthPipeline, NoisyDepthStillFindsObjectsWithoutTheirFringes) {
  const Pipeline p = RunSynth(TmpDir("noisy"), 0.002);  // Kinect-like: 2 mm at 1 m, 8 mm at 2 m
  EXPECT_TRUE(ObjectsFound(p, 0.02, 0.85));
  // Where the tank, the box and the pipe stand on the floor the fused surface bends into it:
  // without the fringe rule those points belong to the objects (a tool covering them would
  // touch the floor), with it they do not, and no object is only a fringe.
  PerceptionConfig off = p.config;
  off.fringe_distance_m = 0;
  const Segmentation raw = SegmentScene(p.cloud, off);
  EXPECT_GT(FringeInObjects(p, raw), 50);
  EXPECT_EQ(FringeInObjects(p, p.seg), 0);
  EXPECT_GT(p.seg.fringe_points, 0);
  std::printf("noisy scene: %d fringe points left unassigned, %d objects joined to their plane\n",
              p.seg.fringe_points, p.seg.merged_objects);
}

TEST(SynthPipeline, DeterministicForAFixedSeed) {
  const Pipeline& p = SynthClean();
  const Segmentation again = SegmentScene(p.cloud, p.config);
  EXPECT_EQ(again.labels, p.seg.labels);
  ASSERT_EQ(again.planes.size(), p.seg.planes.size());
  for (std::size_t k = 0; k < again.planes.size(); ++k) EXPECT_EQ(again.planes[k].normal, p.seg.planes[k].normal);
}

TEST(Selection, SegmentsBoxesMergeAndErrors) {
  const Pipeline& p = SynthClean();
  const Segmentation& s = p.seg;
  ASSERT_GE(s.segments.size(), 2u);
  const std::vector<Selection> two = Select(p.cloud, s.labels, s.segments, {0, 1}, {});
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(static_cast<int>(two[0].points.size()), s.segments[0].points);
  EXPECT_EQ(two[1].name, "segment-1");
  OrientedBox box;  // around the box object, turned like it
  box.center = Vec3(-0.05, 1.0, 0.2);
  box.half_extents = Vec3(0.2, 0.2, 0.2);
  box.yaw = 25 * M_PI / 180;
  const std::vector<Selection> merged = Select(p.cloud, s.labels, s.segments, {0, 1}, {box}, {.merge = true});
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_GT(merged[0].points.size(), two[0].points.size() + two[1].points.size());
  EXPECT_GT(merged[0].area_m2, two[0].area_m2);
  // A box of the made box's size holds about its top and visible sides.
  const std::vector<Selection> in_box = Select(p.cloud, s.labels, s.segments, {}, {box});
  EXPECT_GT(in_box[0].area_m2, 0.1);
  EXPECT_LT(in_box[0].area_m2, 0.4);
  EXPECT_TRUE(ThrowsWith([&] { Select(p.cloud, s.labels, s.segments, {}, {}); }, {"empty selection"}));
  EXPECT_TRUE(ThrowsWith([&] { Select(p.cloud, s.labels, s.segments, {9999}, {}); }, {"unknown segment id 9999"}));
  OrientedBox empty;
  empty.center = Vec3(10, 10, 10);
  empty.half_extents = Vec3(0.1, 0.1, 0.1);
  EXPECT_TRUE(ThrowsWith([&] { Select(p.cloud, s.labels, s.segments, {}, {empty}); }, {"holds no point"}));
  empty.half_extents.y() = 0;
  EXPECT_TRUE(ThrowsWith([&] { Select(p.cloud, s.labels, s.segments, {}, {empty}); }, {"half extents"}));
}

// Bad input on disk: every case is a sweep::Error naming the file or field.
class BadScan : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TmpDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    SynthOptions so;
    so.out_dir = dir_;
    so.views = 2;
    so.width = 64;
    so.height = 48;
    SynthScene(so);
  }
  void Write(const std::string& name, const std::string& text) { std::ofstream(fs::path(dir_) / name) << text; }
  std::string Path(const std::string& name) const { return (fs::path(dir_) / name).string(); }
  std::string dir_;
};

TEST_F(BadScan, TruncatedPng) {
  const std::string png = Path("depth/001.png");
  const auto size = fs::file_size(png);
  fs::resize_file(png, size / 2);
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"001.png"}));
}

TEST_F(BadScan, WrongSizePngAndBitDepth) {
  geometry::SaveDepthPng(Path("depth/000.png"), geometry::DepthImage{32, 24, std::vector<std::uint16_t>(32 * 24, 1000)});
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"000.png"}));
  geometry::SaveColorPng(Path("depth/000.png"),
                         geometry::ColorImage{64, 48, std::vector<geometry::Rgb>(64 * 48, geometry::Rgb{1, 2, 3})});
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"000.png"}));
}

TEST_F(BadScan, NoValidDepth) {
  geometry::SaveDepthPng(Path("depth/001.png"), geometry::DepthImage{64, 48, std::vector<std::uint16_t>(64 * 48, 0)});
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"001.png", "no valid depth"}));
}

TEST_F(BadScan, NanAndNonUnitPoses) {
  Write("frames.txt", "depth/000.png - 0 0 nan 0 0 0 1\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"frames.txt:1", "not finite"}));
  Write("frames.txt", "# comment\ndepth/000.png - 0 0 1 0 0 0 2\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"frames.txt:2", "quaternion"}));
  Write("frames.txt", "depth/000.png - 0 0 1 0 0 0\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"frames.txt:1"}));
  // Image names stay inside the scan directory (issue 13: no host file through an upload).
  Write("frames.txt", "/etc/hostname - 0 0 1 0 0 0 1\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"frames.txt:1", "/etc/hostname", "must be relative"}));
  Write("frames.txt", "depth/000.png ../../color.png 0 0 1 0 0 0 1\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"frames.txt:1", "without '..'"}));
  Write("frames.txt", "depth/missing.png - 0 0 1 0 0 0 1\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"missing.png"}));
  Write("frames.txt", "# nothing\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"no frames"}));
}

TEST_F(BadScan, WrongIntrinsics) {
  Write("intrinsics.json", R"({"width": 64, "height": 48, "fx": 0, "fy": 52, "cx": 31.5, "cy": 23.5, "depth_scale": 5000})");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"intrinsics.json", "fx"}));
  Write("intrinsics.json", R"({"width": 64, "height": 48, "fx": 52, "fy": -1, "cx": 31.5, "cy": 23.5, "depth_scale": 5000})");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"intrinsics.json", "fy"}));
  Write("intrinsics.json", R"({"width": 64, "height": 48, "fx": 52, "fy": 52, "cx": 31.5, "cy": 23.5, "depth_scale": 0})");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"intrinsics.json", "depth_scale"}));
  Write("intrinsics.json", R"({"width": 640, "height": 480, "fx": 52, "fy": 52, "cx": 31.5, "cy": 23.5, "depth_scale": 5000})");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"000.png"}));  // images are 64x48
  Write("intrinsics.json", R"({"width": 64, "height": 48, "fx": 52})");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"intrinsics.json", "fy"}));
  Write("intrinsics.json", "{not json");
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(dir_); }, {"intrinsics.json"}));
  EXPECT_TRUE(ThrowsWith([&] { LoadRgbdScan(Path("nope")); }, {"nope"}));
}

TEST(Config, ProblemsListedAtOnce) {
  PerceptionConfig c;
  EXPECT_TRUE(c.Problems().empty());
  c.voxel_size_m = -1;
  c.min_cluster_size = 0;
  EXPECT_TRUE(ThrowsWith([&] { c.Validate(); }, {"voxel_size_m", "min_cluster_size"}));
  // Bounded work: sizes that cost 1/voxel^3 or a neighbourhood of the whole scan.
  c = {};
  c.voxel_size_m = 1e-4;
  c.truncation_m = 1e-3;
  c.normal_radius_m = 50;
  c.ransac_iterations = 100000000;
  EXPECT_TRUE(ThrowsWith([&] { c.Validate(); },
                         {"voxel_size_m must be >= 0.002", "normal_radius_m must be <= 1", "ransac_iterations"}));
}

// Real data: TUM fr1_rpy fused with its ground-truth poses.
TEST(Tum, FusedPointsLieOnTheMeasurementsAndTheDeskIsFound) {
  const std::string dir = std::string(SWEEP_TEST_DATA) + "/tum_fr1_rpy";
  ASSERT_TRUE(fs::is_directory(dir)) << "test data missing: " << dir;
  const Scan scan = LoadTumScan(dir);
  ASSERT_GE(scan.frames.size(), 10u);
  EXPECT_EQ(scan.intrinsics.width, 640);
  EXPECT_NEAR(scan.intrinsics.fx, 517.3, 1e-9);
  PerceptionConfig cfg;
  TsdfOptions t;
  TsdfVolume vol(t);
  for (const ScanFrame& f : scan.frames) vol.Integrate(f.depth, f.color, scan.intrinsics, scan.depth_scale, f.X_WC);
  PointCloud c = VoxelDownsample(vol.ExtractSurface(cfg.min_extract_weight), cfg.downsample_leaf_m);
  c = Subset(c, RadiusInliers(c, cfg.outlier_radius_m, cfg.outlier_min_neighbors));
  ASSERT_GT(c.size(), 20000u);
  EXPECT_EQ(c.colors.size(), c.size());
  // Each fused point against the measurements it came from: the nearest depth along its pixel
  // over the frames that see it.
  const CameraIntrinsics& K = scan.intrinsics;
  std::vector<double> err;
  for (std::size_t i = 0; i < c.size(); i += 97) {
    double best = 1e9;
    for (const ScanFrame& f : scan.frames) {
      const Vec3 p = f.X_WC.inverse() * c.points[i];
      if (p.z() < 0.1) continue;
      const int u = static_cast<int>(std::lround(K.fx * p.x() / p.z() + K.cx));
      const int v = static_cast<int>(std::lround(K.fy * p.y() / p.z() + K.cy));
      if (u < 0 || v < 0 || u >= K.width || v >= K.height || f.depth.at(u, v) == 0) continue;
      best = std::min(best, std::abs(f.depth.at(u, v) / scan.depth_scale - p.z()));
    }
    if (best < 1e9) err.push_back(best);
  }
  ASSERT_GT(err.size(), 200u);
  std::sort(err.begin(), err.end());
  // Kinect v1 noise at 1-2 m is about 1 cm, and the motion-capture poses add their own.
  EXPECT_LT(err[err.size() / 2], 0.01);
  EXPECT_LT(err[err.size() * 90 / 100], 0.02);
  std::printf("TUM: fused point to measurement: median %.4f m, 90%% %.4f m, 95%% %.4f m\n", err[err.size() / 2],
              err[err.size() * 90 / 100], err[err.size() * 95 / 100]);
  // The desk: the dominant plane, large and roughly horizontal in the mocap frame (z up).
  const Segmentation seg = SegmentScene(c, cfg);
  ASSERT_FALSE(seg.planes.empty());
  EXPECT_GT(seg.planes[0].inliers, 10000);
  // fr1: the floor (z = 0 in the motion-capture frame) and the desk top, level, at about 0.8 m.
  bool desk = false;
  for (const Plane& pl : seg.planes) desk |= std::abs(pl.normal.z()) > 0.99 && std::abs(pl.offset) > 0.6 &&
                                            std::abs(pl.offset) < 1.0 && pl.inliers > 3000;
  EXPECT_TRUE(desk);
  for (const Plane& pl : seg.planes)
    std::printf("TUM plane %d: n = (%.3f %.3f %.3f), d = %.3f, %d inliers\n", pl.id, pl.normal.x(), pl.normal.y(),
                pl.normal.z(), pl.offset, pl.inliers);
  EXPECT_GE(seg.segments.size(), 2u);
}

TEST(Tum, BadFilesAreNamed) {
  const std::string src = std::string(SWEEP_TEST_DATA) + "/tum_fr1_rpy";
  ASSERT_TRUE(fs::is_directory(src)) << "test data missing: " << src;
  const std::string dir = TmpDir("tum_bad");
  // Only the text files are copied; images are linked to the originals (never modified).
  for (const auto& e : fs::directory_iterator(src)) {
    const fs::path to = fs::path(dir) / e.path().filename();
    if (e.is_directory()) fs::create_directory_symlink(e.path(), to);
    else fs::copy_file(e.path(), to);
  }
  { std::ofstream(fs::path(dir) / "camera_intrinsics.txt") << "fx 517.3\nfy 0\ncx 318.6\ncy 255.3\n"; }
  EXPECT_TRUE(ThrowsWith([&] { LoadTumScan(dir); }, {"camera_intrinsics.txt", "fy"}));
  { std::ofstream(fs::path(dir) / "camera_intrinsics.txt") << "fx 517.3\nfy 516.5\ncx 318.6\n"; }
  EXPECT_TRUE(ThrowsWith([&] { LoadTumScan(dir); }, {"camera_intrinsics.txt", "cy"}));
  EXPECT_TRUE(ThrowsWith([&] { LoadTumScan(dir, 0.0); }, {"depth-scale"}));
}

}  // namespace
}  // namespace sweep::perception
