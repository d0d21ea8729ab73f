#pragma once
// Scene segmentation (paper section II-A.2): dominant planes by RANSAC (Fischler & Bolles,
// "Random Sample Consensus", CACM 1981, the paper's ref. [27]), split into connected pieces,
// then Euclidean clustering of the rest (Rusu, "Semantic 3D Object Maps for Everyday
// Manipulation in Human Living Environments", 2009, ref. [28]).

#include <string>
#include <vector>

#include "sweep/geometry/types.h"
#include "sweep/perception/config.h"

namespace sweep::perception {

/// The set of points x with normal . x + offset = 0 (unit normal).
struct Plane {
  int id = 0;
  geometry::Vec3 normal = geometry::Vec3::UnitZ();
  double offset = 0;
  int inliers = 0;
};

enum class SegmentKind { kPlane, kObject };

struct Segment {
  int id = 0;
  SegmentKind kind = SegmentKind::kObject;
  int plane = -1;  ///< the plane id for kind kPlane, -1 for objects
  int points = 0;
  geometry::Vec3 centroid = geometry::Vec3::Zero();
  geometry::Vec3 bbox_min = geometry::Vec3::Zero();
  geometry::Vec3 bbox_max = geometry::Vec3::Zero();
  geometry::Rgb color{};
  double area_m2 = 0;  ///< SurfaceAreaEstimate of its points
};

struct Segmentation {
  std::vector<Plane> planes;
  std::vector<Segment> segments;  ///< ids 0..n-1 in order: plane pieces, then objects
  std::vector<int> labels;        ///< segment id per input point, -1 unassigned
  int fringe_points = 0;          ///< object points left unassigned as a plane's fringe
  int merged_objects = 0;         ///< objects that lay on a plane, joined to its segment
};

/// Segments a cloud with unit normals (required: RANSAC checks normal agreement and the area
/// estimate uses them). Planes: up to config.max_planes, each with >= min_plane_inliers points
/// within plane_distance_m and normals within plane_normal_deg; each plane's inliers are split
/// into connected pieces (cluster_tolerance_m) of >= min_cluster_size points, each a segment.
/// The remaining points are clustered the same way into objects, and the planes' fringes are
/// taken out of them (config.fringe_distance_m). Deterministic for a fixed
/// config.seed. Throws sweep::Error when the cloud has no normals or the config is invalid.
Segmentation SegmentScene(const geometry::PointCloud& cloud, const PerceptionConfig& config);

/// Connected components of the points at `indices` under the distance `tolerance_m`
/// (uniform-grid neighbour search, union-find; exact distances). Returns one label per entry of
/// `indices` (components numbered by decreasing size, ties by first index), -1 for components
/// with fewer than `min_size` points.
std::vector<int> EuclideanClusters(const std::vector<geometry::Vec3>& points, const std::vector<int>& indices,
                                   double tolerance_m, int min_size, int* num_clusters);

/// Same contract computed with PCL's EuclideanClusterExtraction (KdTree), for side-by-side
/// benchmarks. Returns false when sweep was built without PCL.
bool EuclideanClustersPcl(const std::vector<geometry::Vec3>& points, double tolerance_m, int min_size,
                          std::vector<int>* labels, int* num_clusters);

/// A well-separated colour for segment `id` (golden-ratio hues).
geometry::Rgb SegmentColor(int id);

std::string ToString(SegmentKind kind);

}  // namespace sweep::perception
