#include "sweep/planner/perception.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "sweep/core/check.h"
#include "sweep/core/crc32.h"
#include "sweep/core/log.h"
#include "sweep/geometry/cloud_io.h"
#include "sweep/perception/filters.h"
#include "sweep/perception/segmentation.h"
#include "sweep/perception/tsdf.h"

namespace sweep::planner {
using geometry::PointCloud;
using geometry::Vec3;
using perception::PerceptionConfig;

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Report(const ProgressFn& p, double f) {
  if (p) p(f);
}

int CountSources(const ScanSource& s) {
  return !s.tum_dir.empty() + !s.rgbd_dir.empty() + !s.cloud_file.empty();
}

// Filters and segments a world-frame cloud (TSDF output or a loaded cloud).
void FilterAndSegment(PointCloud cloud, const PerceptionConfig& cfg, const std::string& what, Scene* scene,
                      const ProgressFn& progress) {
  double t0 = Now();
  SWEEP_THROW_UNLESS(!cloud.points.empty(), "{}: no surface points (check depth range [{}, {}] m and depth scale)",
                     what, cfg.depth_min_m, cfg.depth_max_m);
  if (cfg.downsample_leaf_m > 0) cloud = perception::VoxelDownsample(cloud, cfg.downsample_leaf_m);
  if (cloud.normals.empty()) perception::EstimateNormals(cloud, cfg.normal_radius_m, Vec3::Zero());
  if (cfg.outlier_radius_m > 0 && cfg.outlier_min_neighbors > 0)
    cloud = perception::Subset(cloud, perception::RadiusInliers(cloud, cfg.outlier_radius_m, cfg.outlier_min_neighbors));
  SWEEP_THROW_UNLESS(!cloud.points.empty(), "{}: no points left after outlier removal (radius {} m, {} neighbours)",
                     what, cfg.outlier_radius_m, cfg.outlier_min_neighbors);
  scene->seconds_filter = Now() - t0;
  Report(progress, 0.85);
  t0 = Now();
  const perception::Segmentation seg = perception::SegmentScene(cloud, cfg);
  scene->seconds_segment = Now() - t0;
  for (const perception::Plane& p : seg.planes) scene->planes.push_back({p.id, p.normal, p.offset, p.inliers});
  for (const perception::Segment& s : seg.segments)
    scene->segments.push_back({s.id, s.points, s.centroid, s.bbox_min, s.bbox_max, s.color, s.area_m2,
                               perception::ToString(s.kind), s.plane});
  scene->points = static_cast<int>(cloud.size());
  scene->cloud = std::move(cloud);
  scene->labels = seg.labels;
  Report(progress, 1.0);
}

}  // namespace

perception::Scan LoadScan(const ScanSource& source) {
  SWEEP_THROW_UNLESS(CountSources(source) == 1, "give exactly one of --tum DIR, --rgbd DIR, --cloud FILE (got {})",
                     CountSources(source));
  SWEEP_THROW_UNLESS(source.cloud_file.empty(), "LoadScan: '{}' is a cloud, not depth frames", source.cloud_file);
  if (!source.tum_dir.empty()) return perception::LoadTumScan(source.tum_dir, source.depth_scale);
  return perception::LoadRgbdScan(source.rgbd_dir);
}

Scene ReconstructScene(const ScanSource& source, const PerceptionConfig& config, const std::string& scene_id,
                       const ProgressFn& progress) {
  config.Validate();
  SWEEP_THROW_UNLESS(CountSources(source) == 1, "give exactly one of --tum DIR, --rgbd DIR, --cloud FILE (got {})",
                     CountSources(source));
  const double t0 = Now();
  if (!source.cloud_file.empty()) {
    geometry::CloudLoadOptions o;
    o.drop_non_finite = source.drop_nan;
    std::size_t invalid = 0;
    o.invalid_points = &invalid;
    PointCloud cloud = geometry::LoadCloud(source.cloud_file, o);
    const double load = Now() - t0;
    Scene s = SegmentCloud(std::move(cloud), config, scene_id, progress);
    s.seconds_load = load;
    s.invalid_points = static_cast<int>(invalid);
    return s;
  }
  const perception::Scan scan = LoadScan(source);
  const double load = Now() - t0;
  Report(progress, 0.1);
  auto scaled = [&](double f) { Report(progress, 0.1 + 0.9 * f); };
  Scene s = ReconstructScene(scan, config, scene_id, progress ? ProgressFn(scaled) : ProgressFn());
  s.seconds_load = load;
  return s;
}

Scene ReconstructScene(const perception::Scan& scan, const PerceptionConfig& config, const std::string& scene_id,
                       const ProgressFn& progress) {
  config.Validate();
  SWEEP_THROW_UNLESS(!scan.frames.empty(), "scan '{}' has no frames", scene_id);
  Scene scene;
  scene.scene = scene_id;
  scene.frames = static_cast<int>(scan.frames.size());
  const double t0 = Now();
  perception::TsdfOptions topt;
  topt.voxel_size_m = config.voxel_size_m;
  topt.truncation_m = config.truncation_m;
  topt.depth_min_m = config.depth_min_m;
  topt.depth_max_m = config.depth_max_m;
  topt.max_weight = config.max_weight;
  perception::TsdfVolume volume(topt);
  for (std::size_t i = 0; i < scan.frames.size(); ++i) {
    const perception::ScanFrame& f = scan.frames[i];
    const int used = volume.Integrate(f.depth, f.color, scan.intrinsics, scan.depth_scale, f.X_WC);
    if (used == 0)
      log::Warn("frame '{}' has no depth within [{}, {}] m", f.depth_path, config.depth_min_m, config.depth_max_m);
    Report(progress, 0.7 * static_cast<double>(i + 1) / scan.frames.size());
  }
  PointCloud cloud = volume.ExtractSurface(config.min_extract_weight);
  scene.seconds_integrate = Now() - t0;
  Report(progress, 0.75);
  FilterAndSegment(std::move(cloud), config, "scan '" + scene_id + "'", &scene, progress);
  return scene;
}

Scene SegmentCloud(PointCloud cloud, const PerceptionConfig& config, const std::string& scene_id,
                   const ProgressFn& progress) {
  config.Validate();
  Scene scene;
  scene.scene = scene_id;
  FilterAndSegment(std::move(cloud), config, "cloud '" + scene_id + "'", &scene, progress);
  return scene;
}

Json ToJson(const Scene& s) {
  Json planes = Json::array(), segments = Json::array();
  for (const ScenePlane& p : s.planes)
    planes.push_back({{"id", p.id}, {"normal", ToJson(p.normal)}, {"offset", p.offset}, {"inliers", p.inliers}});
  for (const SceneSegment& g : s.segments)
    segments.push_back({{"id", g.id},
                        {"points", g.points},
                        {"centroid", ToJson(g.centroid)},
                        {"bbox_min", ToJson(g.bbox_min)},
                        {"bbox_max", ToJson(g.bbox_max)},
                        {"color", {g.color[0], g.color[1], g.color[2]}},
                        {"area", g.area},
                        {"kind", g.kind},
                        {"plane", g.plane}});
  return {{"format", "sweep.scene.v1"},
          {"scene", s.scene},
          {"frames", s.frames},
          {"points", s.points},
          {"invalid_points", s.invalid_points},
          {"planes", planes},
          {"segments", segments},
          {"seconds",
           {{"load", s.seconds_load}, {"integrate", s.seconds_integrate}, {"filter", s.seconds_filter},
            {"segment", s.seconds_segment}}}};
}

Scene SceneFromJson(const Json& j, const std::string& where) {
  SWEEP_THROW_UNLESS(HasFormat(j, "sweep.scene.v1"), "{}: not a sweep.scene.v1 document",
                     where);
  constexpr long long kMaxInt = 2147483647;
  Scene s;
  s.scene = StringField(j, "scene", where);
  s.frames = static_cast<int>(IntField(j, "frames", where, 0, kMaxInt));
  s.points = static_cast<int>(IntField(j, "points", where, 0, kMaxInt));
  s.invalid_points = static_cast<int>(IntField(j, "invalid_points", where, 0, kMaxInt, 0));
  SWEEP_THROW_UNLESS(j.contains("planes") && j["planes"].is_array(), "{}: 'planes' must be an array", where);
  SWEEP_THROW_UNLESS(j.contains("segments") && j["segments"].is_array(), "{}: 'segments' must be an array", where);
  for (std::size_t k = 0; k < j["planes"].size(); ++k) {
    const Json& p = j["planes"][k];
    const std::string w = fmt::format("{}.planes[{}]", where, k);
    s.planes.push_back({static_cast<int>(IntField(p, "id", w, -1, kMaxInt)), Vec3FromJson(Member(p, "normal"), w + ".normal"),
                        NumberField(p, "offset", w), static_cast<int>(IntField(p, "inliers", w, 0, kMaxInt))});
  }
  for (std::size_t k = 0; k < j["segments"].size(); ++k) {
    const Json& g = j["segments"][k];
    const std::string w = fmt::format("{}.segments[{}]", where, k);
    SceneSegment seg;
    seg.id = static_cast<int>(IntField(g, "id", w, -1, kMaxInt));
    seg.points = static_cast<int>(IntField(g, "points", w, 0, kMaxInt));
    seg.centroid = Vec3FromJson(Member(g, "centroid"), w + ".centroid");
    seg.bbox_min = Vec3FromJson(Member(g, "bbox_min"), w + ".bbox_min");
    seg.bbox_max = Vec3FromJson(Member(g, "bbox_max"), w + ".bbox_max");
    const Vec3 c = Vec3FromJson(Member(g, "color"), w + ".color");
    for (int i = 0; i < 3; ++i) seg.color[i] = static_cast<std::uint8_t>(std::clamp(c[i], 0.0, 255.0));
    seg.area = NumberField(g, "area", w);
    seg.kind = StringField(g, "kind", w);
    seg.plane = static_cast<int>(IntField(g, "plane", w, -1, kMaxInt));
    s.segments.push_back(seg);
  }
  if (j.contains("seconds") && j["seconds"].is_object()) {
    const Json& t = j["seconds"];
    s.seconds_load = NumberField(t, "load", where + ".seconds", 0.0);
    s.seconds_integrate = NumberField(t, "integrate", where + ".seconds", 0.0);
    s.seconds_filter = NumberField(t, "filter", where + ".seconds", 0.0);
    s.seconds_segment = NumberField(t, "segment", where + ".seconds", 0.0);
  }
  return s;
}

void SaveSceneCloud(const Scene& scene, const std::string& ply_path) {
  SWEEP_THROW_UNLESS(scene.labels.size() == scene.cloud.size(), "scene '{}': {} labels for {} points", scene.scene,
                     scene.labels.size(), scene.cloud.size());
  PointCloud c;
  c.points = scene.cloud.points;
  c.normals = scene.cloud.normals;
  c.colors.resize(c.points.size(), geometry::Rgb{128, 128, 128});
  std::vector<geometry::Rgb> by_id;
  for (const SceneSegment& s : scene.segments) {
    if (s.id >= static_cast<int>(by_id.size())) by_id.resize(s.id + 1, geometry::Rgb{128, 128, 128});
    by_id[s.id] = s.color;
  }
  for (std::size_t i = 0; i < c.points.size(); ++i)
    if (scene.labels[i] >= 0 && scene.labels[i] < static_cast<int>(by_id.size())) c.colors[i] = by_id[scene.labels[i]];
  geometry::SaveCloudPly(ply_path, c);
}

namespace {
// Stored scene layout (little-endian, as written by this build; the store keeps it as a blob):
//   header  : magic "SWSCENE\0" (8) | version u32 | payload bytes u64 | payload CRC-32 u32
//   payload : meta length u64 | sweep.scene.v1 JSON | point count u64 | flags u8 (bit 0: colours)
//             | per point: x y z f64, nx ny nz f32, [r g b u8], label i32
constexpr char kMagic[8] = {'S', 'W', 'S', 'C', 'E', 'N', 'E', '\0'};
constexpr std::uint32_t kSceneVersion = 2;
constexpr std::size_t kHeaderBytes = 8 + 4 + 8 + 4;

template <typename T>
void Put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Bounds-checked reader over the payload.
class Reader {
 public:
  Reader(std::string_view in, const std::string& what) : in_(in), what_(what) {}
  template <typename T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string_view Bytes(std::uint64_t n) {
    Need(n);
    const std::string_view s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  std::uint64_t left() const { return in_.size() - pos_; }

 private:
  void Need(std::uint64_t n) const {
    SWEEP_THROW_UNLESS(n <= in_.size() - pos_, "{}: stored scene is truncated (need {} more bytes at offset {}, {} left)",
                       what_, n, pos_, in_.size() - pos_);
  }
  std::string_view in_;
  const std::string& what_;
  std::size_t pos_ = 0;
};
}  // namespace

std::string SerializeScene(const Scene& s) {
  SWEEP_THROW_UNLESS(s.labels.size() == s.cloud.size() && s.cloud.normals.size() == s.cloud.size() &&
                         (s.cloud.colors.empty() || s.cloud.colors.size() == s.cloud.size()),
                     "scene '{}': cloud ({}), normals ({}), colours ({}) and labels ({}) differ in size", s.scene,
                     s.cloud.size(), s.cloud.normals.size(), s.cloud.colors.size(), s.labels.size());
  SWEEP_THROW_UNLESS(static_cast<std::size_t>(s.points) == s.cloud.size(), "scene '{}': points = {} but the cloud has {}",
                     s.scene, s.points, s.cloud.size());
  const std::string meta = ToJson(s).dump();
  const bool colors = !s.cloud.colors.empty();
  const std::uint64_t n = s.cloud.size();
  std::string payload;
  payload.reserve(8 + meta.size() + 9 + n * (40 + (colors ? 3 : 0)));
  Put<std::uint64_t>(payload, meta.size());
  payload += meta;
  Put(payload, n);
  Put<std::uint8_t>(payload, colors ? 1 : 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) Put(payload, s.cloud.points[i][k]);
    for (int k = 0; k < 3; ++k) Put(payload, static_cast<float>(s.cloud.normals[i][k]));
    if (colors) payload.append(reinterpret_cast<const char*>(s.cloud.colors[i].data()), 3);
    Put<std::int32_t>(payload, s.labels[i]);
  }
  std::string out(kMagic, sizeof(kMagic));
  Put(out, kSceneVersion);
  Put<std::uint64_t>(out, payload.size());
  Put<std::uint32_t>(out, Crc32(payload.data(), payload.size()));
  out += payload;
  return out;
}

Scene DeserializeScene(const std::string& in, const std::string& what) {
  SWEEP_THROW_UNLESS(in.size() >= kHeaderBytes && std::memcmp(in.data(), kMagic, sizeof(kMagic)) == 0,
                     "{}: not a stored sweep scene ({} bytes, bad magic)", what, in.size());
  Reader header(std::string_view(in).substr(sizeof(kMagic), kHeaderBytes - sizeof(kMagic)), what);
  const auto version = header.Get<std::uint32_t>();
  SWEEP_THROW_UNLESS(version == kSceneVersion, "{}: stored scene version {} is not supported (this build reads {})",
                     what, version, kSceneVersion);
  const auto size = header.Get<std::uint64_t>();
  const auto crc = header.Get<std::uint32_t>();
  SWEEP_THROW_UNLESS(size == in.size() - kHeaderBytes, "{}: stored scene says {} payload bytes, has {}", what, size,
                     in.size() - kHeaderBytes);
  const std::string_view payload = std::string_view(in).substr(kHeaderBytes);
  SWEEP_THROW_UNLESS(Crc32(payload.data(), payload.size()) == crc, "{}: stored scene fails its CRC check (corrupt)",
                     what);
  Reader r(payload, what);
  const auto mlen = r.Get<std::uint64_t>();
  Scene s = SceneFromJson(ParseJson(r.Bytes(mlen), what), what);
  const auto n = r.Get<std::uint64_t>();
  const auto flags = r.Get<std::uint8_t>();
  SWEEP_THROW_UNLESS(flags <= 1, "{}: stored scene has unknown flags {}", what, flags);
  const bool colors = (flags & 1) != 0;
  SWEEP_THROW_UNLESS(n == static_cast<std::uint64_t>(s.points), "{}: {} stored points, metadata says {}", what, n,
                     s.points);
  const std::uint64_t per_point = 24 + 12 + (colors ? 3 : 0) + 4;
  SWEEP_THROW_UNLESS(r.left() == n * per_point, "{}: stored cloud has {} bytes for {} points ({} expected)", what,
                     r.left(), n, n * per_point);
  int max_id = -1;
  for (const SceneSegment& g : s.segments) max_id = std::max(max_id, g.id);
  s.cloud.points.resize(n);
  s.cloud.normals.resize(n);
  if (colors) s.cloud.colors.resize(n);
  s.labels.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) s.cloud.points[i][k] = r.Get<double>();
    for (int k = 0; k < 3; ++k) s.cloud.normals[i][k] = r.Get<float>();
    if (colors) std::memcpy(s.cloud.colors[i].data(), r.Bytes(3).data(), 3);
    s.labels[i] = r.Get<std::int32_t>();
    SWEEP_THROW_UNLESS(s.cloud.points[i].allFinite() && s.cloud.normals[i].allFinite(),
                       "{}: stored point {} is not finite", what, i);
    SWEEP_THROW_UNLESS(s.labels[i] >= -1 && s.labels[i] <= max_id, "{}: stored point {} has label {} (segments 0..{})",
                       what, i, s.labels[i], max_id);
  }
  return s;
}

void SaveScene(const Scene& scene, const std::string& path) {
  const std::string bytes = SerializeScene(scene);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  SWEEP_THROW_UNLESS(out.good(), "cannot write scene file '{}'", path);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  SWEEP_THROW_UNLESS(out.good(), "failed writing scene file '{}'", path);
}

Scene LoadScene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  SWEEP_THROW_UNLESS(in.good(), "cannot open scene file '{}'", path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return DeserializeScene(ss.str(), path);
}

std::vector<SelectedSurface> SelectSurfaces(const Scene& scene, const std::vector<int>& segment_ids,
                                            const std::vector<perception::OrientedBox>& boxes, bool merge) {
  std::vector<perception::Segment> segs;
  for (const SceneSegment& g : scene.segments) {
    perception::Segment s;
    s.id = g.id;
    s.points = g.points;
    segs.push_back(s);
  }
  perception::SelectOptions opt;
  opt.merge = merge;
  std::vector<SelectedSurface> out;
  for (perception::Selection& s : perception::Select(scene.cloud, scene.labels, segs, segment_ids, boxes, opt)) {
    // At the precision a selection is stored in (float PLY, sweepd's store and `select
    // --out-prefix`): what sweepd meshes is what an offline run meshes from the saved file.
    for (auto& p : s.points.points) p = p.cast<float>().cast<double>();
    for (auto& n : s.points.normals) n = n.cast<float>().cast<double>();
    out.push_back({s.name, std::move(s.points), s.area_m2});
  }
  return out;
}

namespace {
// One table for the JSON mapping so that the field names cannot drift from the struct.
template <typename F>
void ForEachField(PerceptionConfig& c, F&& f) {
  f("voxel_size_m", c.voxel_size_m);
  f("truncation_m", c.truncation_m);
  f("depth_min_m", c.depth_min_m);
  f("depth_max_m", c.depth_max_m);
  f("max_weight", c.max_weight);
  f("min_extract_weight", c.min_extract_weight);
  f("downsample_leaf_m", c.downsample_leaf_m);
  f("outlier_radius_m", c.outlier_radius_m);
  f("outlier_min_neighbors", c.outlier_min_neighbors);
  f("normal_radius_m", c.normal_radius_m);
  f("plane_distance_m", c.plane_distance_m);
  f("plane_normal_deg", c.plane_normal_deg);
  f("min_plane_inliers", c.min_plane_inliers);
  f("max_planes", c.max_planes);
  f("ransac_iterations", c.ransac_iterations);
  f("cluster_tolerance_m", c.cluster_tolerance_m);
  f("min_cluster_size", c.min_cluster_size);
  f("max_cluster_size", c.max_cluster_size);
  f("fringe_distance_m", c.fringe_distance_m);
  f("seed", c.seed);
}
}  // namespace

PerceptionConfig PerceptionConfigFromJson(const Json& j, const std::string& where) {
  SWEEP_THROW_UNLESS(j.is_object(), "{}: perception config must be an object", where);
  PerceptionConfig c;
  std::vector<std::string> known;
  ForEachField(c, [&](const char* key, auto& field) {
    known.push_back(key);
    if (!j.contains(key)) return;
    SWEEP_THROW_UNLESS(j[key].is_number(), "{}.{} must be a number, got {}", where, key, j[key].dump());
    const double v = j[key].get<double>();
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_integral_v<T>) {
      SWEEP_THROW_UNLESS(v == std::floor(v) && std::abs(v) < 9e15, "{}.{} must be an integer, got {}", where, key, v);
    }
    field = static_cast<T>(v);
  });
  for (const auto& [key, value] : j.items())
    SWEEP_THROW_UNLESS(std::find(known.begin(), known.end(), key) != known.end(),
                       "{}: unknown perception config key '{}'", where, key);
  const auto problems = c.Problems();
  if (!problems.empty()) {
    std::string msg = where + ": invalid perception config:";
    for (const auto& p : problems) msg += " " + p + ";";
    msg.pop_back();
    throw Error(msg);
  }
  return c;
}

Json ToJson(const PerceptionConfig& config) {
  PerceptionConfig c = config;
  Json j = Json::object();
  ForEachField(c, [&](const char* key, auto& field) { j[key] = field; });
  return j;
}

}  // namespace sweep::planner
