#include "sweep/perception/config.h"

#include <cmath>

#include <fmt/format.h>

#include "sweep/core/check.h"

namespace sweep::perception {

std::vector<std::string> PerceptionConfig::Problems() const {
  std::vector<std::string> p;
  auto positive = [&](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0)) p.push_back(fmt::format("{} must be > 0, got {}", name, v));
  };
  auto non_negative = [&](double v, const char* name) {
    if (!(std::isfinite(v) && v >= 0)) p.push_back(fmt::format("{} must be >= 0, got {}", name, v));
  };
  positive(voxel_size_m, "voxel_size_m");
  // Bounded work (issue 13): sizes whose cost grows as 1/voxel^3 or with the neighbourhood's
  // point count are held to what a depth camera's scan of a room can use.
  auto at_most = [&](double v, double hi, const char* name, const char* why) {
    if (std::isfinite(v) && v > hi) p.push_back(fmt::format("{} must be <= {} ({}), got {}", name, hi, why, v));
  };
  if (std::isfinite(voxel_size_m) && voxel_size_m > 0 && voxel_size_m < 0.002)
    p.push_back(fmt::format("voxel_size_m must be >= 0.002 m (finer than a depth camera's noise), got {}",
                            voxel_size_m));
  at_most(voxel_size_m, 0.5, "voxel_size_m", "m");
  at_most(truncation_m, 2.0, "truncation_m", "m");
  at_most(depth_max_m, 50.0, "depth_max_m", "m");
  at_most(normal_radius_m, 1.0, "normal_radius_m", "m; a neighbourhood of the whole scan is quadratic");
  at_most(outlier_radius_m, 1.0, "outlier_radius_m", "m; a neighbourhood of the whole scan is quadratic");
  at_most(cluster_tolerance_m, 1.0, "cluster_tolerance_m", "m; a neighbourhood of the whole scan is quadratic");
  at_most(ransac_iterations, 1e6, "ransac_iterations", "per plane");
  at_most(max_planes, 1000, "max_planes", "planes");
  positive(truncation_m, "truncation_m");
  if (std::isfinite(truncation_m) && std::isfinite(voxel_size_m) && truncation_m < 2 * voxel_size_m)
    p.push_back(fmt::format("truncation_m ({}) must be >= 2 x voxel_size_m ({})", truncation_m, voxel_size_m));
  non_negative(depth_min_m, "depth_min_m");
  positive(depth_max_m, "depth_max_m");
  if (depth_max_m <= depth_min_m)
    p.push_back(fmt::format("depth_max_m ({}) must be > depth_min_m ({})", depth_max_m, depth_min_m));
  if (!(max_weight >= 1)) p.push_back(fmt::format("max_weight must be >= 1, got {}", max_weight));
  if (!(min_extract_weight > 0 && min_extract_weight <= max_weight))
    p.push_back(fmt::format("min_extract_weight must be in (0, max_weight], got {}", min_extract_weight));
  non_negative(downsample_leaf_m, "downsample_leaf_m");
  non_negative(outlier_radius_m, "outlier_radius_m");
  if (outlier_min_neighbors < 0)
    p.push_back(fmt::format("outlier_min_neighbors must be >= 0, got {}", outlier_min_neighbors));
  positive(normal_radius_m, "normal_radius_m");
  positive(plane_distance_m, "plane_distance_m");
  if (!(plane_normal_deg > 0 && plane_normal_deg <= 90))
    p.push_back(fmt::format("plane_normal_deg must be in (0, 90], got {}", plane_normal_deg));
  if (min_plane_inliers < 3) p.push_back(fmt::format("min_plane_inliers must be >= 3, got {}", min_plane_inliers));
  if (max_planes < 0) p.push_back(fmt::format("max_planes must be >= 0, got {}", max_planes));
  if (ransac_iterations < 1) p.push_back(fmt::format("ransac_iterations must be >= 1, got {}", ransac_iterations));
  positive(cluster_tolerance_m, "cluster_tolerance_m");
  non_negative(fringe_distance_m, "fringe_distance_m");
  at_most(fringe_distance_m, 0.5, "fringe_distance_m", "m");
  if (min_cluster_size < 1) p.push_back(fmt::format("min_cluster_size must be >= 1, got {}", min_cluster_size));
  if (max_cluster_size < min_cluster_size)
    p.push_back(fmt::format("max_cluster_size ({}) must be >= min_cluster_size ({})", max_cluster_size,
                            min_cluster_size));
  return p;
}

void PerceptionConfig::Validate() const {
  const auto p = Problems();
  if (p.empty()) return;
  std::string msg = "invalid perception config:";
  for (const auto& s : p) msg += " " + s + ";";
  msg.pop_back();
  throw Error(msg);
}

}  // namespace sweep::perception
