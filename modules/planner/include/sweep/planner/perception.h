#pragma once
// The perception stage of the pipeline (paper section II-A, docs/design.md#pipeline stages 1-4):
// a scan on disk or in memory -> TSDF reconstruction -> filtered cloud -> planes and segments ->
// selections.
// The JSON is sweep.scene.v1 of docs/formats.md#scene.

#include <functional>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"
#include "sweep/perception/config.h"
#include "sweep/perception/scan.h"
#include "sweep/perception/selection.h"
#include "sweep/planner/formats.h"

namespace sweep::planner {

/// Where a scan comes from: exactly one of tum_dir / rgbd_dir / cloud_file is set.
struct ScanSource {
  std::string tum_dir;
  std::string rgbd_dir;
  std::string cloud_file;
  double depth_scale = 5000.0;  ///< TUM only: depth units per metre (--depth-scale)
  bool drop_nan = true;         ///< cloud only: NaN/inf points are dropped and counted (always, since
                                ///< docs/formats.md#cloud makes organised clouds normal input)
};

struct ScenePlane {
  int id = 0;
  geometry::Vec3 normal = geometry::Vec3::UnitZ();  ///< unit, towards the sensor side
  double offset = 0;                                ///< normal . x + offset = 0
  int inliers = 0;
};

struct SceneSegment {
  int id = 0;
  int points = 0;
  geometry::Vec3 centroid = geometry::Vec3::Zero();
  geometry::Vec3 bbox_min = geometry::Vec3::Zero();
  geometry::Vec3 bbox_max = geometry::Vec3::Zero();
  geometry::Rgb color{};
  double area = 0;            ///< m^2
  std::string kind;           ///< "plane" or "object"
  int plane = -1;             ///< plane id for kind "plane", else -1
};

/// A reconstructed, segmented scene. `cloud` (world frame, with normals, original colours when
/// the scan had them) has exactly `points` points; labels[i] is the segment id of point i or -1.
struct Scene {
  std::string scene;
  int frames = 0;
  int points = 0;
  int invalid_points = 0;  ///< --cloud: NaN/inf points dropped at load (organised clouds' missing pixels)
  std::vector<ScenePlane> planes;
  std::vector<SceneSegment> segments;
  double seconds_load = 0;
  double seconds_integrate = 0;  ///< TSDF integration + surface extraction
  double seconds_filter = 0;     ///< down-sampling, outlier removal (and normals for clouds)
  double seconds_segment = 0;
  geometry::PointCloud cloud;
  std::vector<int> labels;
};

/// Progress callback: fraction done in [0, 1].
using ProgressFn = std::function<void(double)>;

/// Loads the depth frames of a TUM or generic RGB-D scan (see perception::LoadTumScan /
/// LoadRgbdScan). Throws sweep::Error(kInvalidArgument) naming the file/field on bad input,
/// and when not exactly one source is set (or the source is a cloud).
perception::Scan LoadScan(const ScanSource& source);

/// Full reconstruction from any source. Throws sweep::Error(kInvalidArgument) naming the
/// file/field on bad input (see perception::LoadTumScan, geometry::LoadCloud), an invalid
/// config (every problem listed), or a scan that yields no surface points.
Scene ReconstructScene(const ScanSource& source, const perception::PerceptionConfig& config,
                       const std::string& scene_id, const ProgressFn& progress = {});
/// From frames already in memory (e.g. an upload the daemon assembled).
Scene ReconstructScene(const perception::Scan& scan, const perception::PerceptionConfig& config,
                       const std::string& scene_id, const ProgressFn& progress = {});
/// From a cloud already in world frame (normals estimated when absent, towards the origin).
Scene SegmentCloud(geometry::PointCloud cloud, const perception::PerceptionConfig& config,
                   const std::string& scene_id, const ProgressFn& progress = {});

/// sweep.scene.v1 (docs/formats.md#scene), without the cloud.
Json ToJson(const Scene& scene);
/// Parses a sweep.scene.v1 document (metadata only: cloud and labels stay empty).
Scene SceneFromJson(const Json& j, const std::string& where);

/// Binary PLY of the processed cloud (exactly `points` vertices, normals), each point coloured
/// by its segment's colour (unlabelled points grey).
void SaveSceneCloud(const Scene& scene, const std::string& ply_path);

/// The whole scene (metadata, cloud, labels) as one byte string, for the store, and back.
/// DeserializeScene throws sweep::Error naming `what` when the bytes are not such a scene.
std::string SerializeScene(const Scene& scene);
Scene DeserializeScene(const std::string& bytes, const std::string& what);
/// The same to and from a file.
void SaveScene(const Scene& scene, const std::string& path);
Scene LoadScene(const std::string& path);

/// A surface chosen by the operator: its points (with normals) and area estimate (m^2).
struct SelectedSurface {
  std::string name;  ///< "segment-3", "box-0" or "merged"
  geometry::PointCloud points;
  double area = 0;
};

/// One surface per segment id and per box, or one in all with `merge`
/// (docs/formats.md#selection). Throws sweep::Error(kInvalidArgument) for an empty selection,
/// an unknown id, a box with non-positive extents or without points.
std::vector<SelectedSurface> SelectSurfaces(const Scene& scene, const std::vector<int>& segment_ids,
                                            const std::vector<perception::OrientedBox>& boxes, bool merge);

/// A perception config from a JSON object whose keys are the PerceptionConfig field names
/// (unknown keys are an error naming them); missing keys keep their defaults. Validated.
perception::PerceptionConfig PerceptionConfigFromJson(const Json& j, const std::string& where);
Json ToJson(const perception::PerceptionConfig& config);

}  // namespace sweep::planner
