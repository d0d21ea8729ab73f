#pragma once
// Parameters of the perception pipeline (reconstruction, filters, segmentation).

#include <cstdint>
#include <string>
#include <vector>

namespace sweep::perception {

/// All knobs of the perception pipeline, defaults for a wrist RGB-D camera (structured light /
/// active stereo, 0.2-3 m) looking at pipes, panels and tanks from about 1 m.
struct PerceptionConfig {
  // TSDF reconstruction (Curless & Levoy 1996; voxel hashing after Niessner et al. 2013).
  double voxel_size_m = 0.01;      ///< TSDF voxel edge
  double truncation_m = 0.04;      ///< TSDF truncation band (>= 2 voxels)
  double depth_min_m = 0.2;        ///< measurements nearer than this are ignored
  double depth_max_m = 3.0;        ///< measurements farther than this are ignored
  double max_weight = 64.0;        ///< cap of the running TSDF weight (keeps it adaptive)
  double min_extract_weight = 1.0;  ///< voxels seen less than this are not surface

  // Filters.
  double downsample_leaf_m = 0.01;  ///< voxel down-sampling cell edge (0: off)
  double outlier_radius_m = 0.03;   ///< radius outlier removal: neighbourhood radius (0: off)
  int outlier_min_neighbors = 4;    ///< ... a point needs at least this many neighbours
  double normal_radius_m = 0.03;    ///< PCA normal estimation radius for clouds without normals

  // Segmentation: RANSAC planes (Fischler & Bolles 1981), then Euclidean clustering (Rusu 2009).
  double plane_distance_m = 0.015;   ///< RANSAC inlier distance
  double plane_normal_deg = 25.0;    ///< an inlier's normal must be within this of the plane's
  int min_plane_inliers = 3000;      ///< stop extracting planes below this support
  int max_planes = 4;                ///< at most this many dominant planes
  int ransac_iterations = 300;       ///< hypotheses per plane
  double cluster_tolerance_m = 0.025;  ///< Euclidean clustering distance
  int min_cluster_size = 200;        ///< smaller clusters (and plane pieces) stay unlabelled
  int max_cluster_size = 2000000;    ///< larger clusters are split no further but kept
  /// Plane fringes (0: off): object points within this of a found plane, over that plane's
  /// points, are its fringe (TSDF rounding where an object meets the floor, noise along a wall's
  /// foot). An object at least 90 % within it is a piece of the plane and joins its segment;
  /// otherwise the fringe points facing like the plane (within 45 degrees) leave the object,
  /// and an object left with fewer than min_cluster_size points is unassigned.
  double fringe_distance_m = 0.03;
  std::uint64_t seed = 1;            ///< RANSAC sampling seed (fixed seed: same result)

  /// Every problem with the values, one message each (empty when valid).
  std::vector<std::string> Problems() const;
  /// Throws sweep::Error(kInvalidArgument) listing all problems at once.
  void Validate() const;
};

}  // namespace sweep::perception
