#pragma once
// The scene as a distance field (docs/formats.md#obstacle-scene): the distance from any point to the
// nearest scene point, sampled on a regular grid of nodes and interpolated trilinearly, with
// its gradient. Nodes near the scene hold the exact distance to the nearest point; nodes further
// out hold a Euclidean distance transform lowered by half a node diagonal, so the field never
// claims more room than there is by more than the interpolation error. Built once per scene;
// a query allocates nothing.

#include <cstddef>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::motion {

struct DistanceFieldConfig {
  double voxel_m = 0.02;            ///< node spacing (enlarged until the grid fits max_nodes)
  double max_distance_m = 0.5;      ///< distances are capped here; the grid is padded by it
  std::size_t max_nodes = 20'000'000;  ///< about 80 MB of float nodes
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

class DistanceField {
 public:
  DistanceField() = default;
  /// Builds the field of `points`; non-finite points are dropped (counted in invalid_points()).
  /// An empty (or all non-finite) input gives an empty field. Throws sweep::Error
  /// (kInvalidArgument) for a bad config.
  static DistanceField FromPoints(const std::vector<geometry::Vec3>& points,
                                  const DistanceFieldConfig& config = {});

  /// Distance (m) from p to the scene, capped at max_distance(); max_distance() for an empty
  /// field and outside the grid.
  double Distance(const geometry::Vec3& p) const;
  /// The same with the gradient of the interpolated field (zero outside the grid).
  double Distance(const geometry::Vec3& p, geometry::Vec3* gradient) const;

  bool empty() const { return points_.empty(); }
  double voxel() const { return h_; }
  double max_distance() const { return max_d_; }
  /// The finite scene points the field was built from (for messages and independent checks).
  const std::vector<geometry::Vec3>& points() const { return points_; }
  std::size_t invalid_points() const { return invalid_; }
  std::size_t num_nodes() const { return values_.size(); }
  /// The scene point nearest to p (a linear scan: for messages, not for loops); -1 when empty.
  int NearestPoint(const geometry::Vec3& p) const;

 private:
  std::vector<geometry::Vec3> points_;
  std::vector<float> values_;
  geometry::Vec3 origin_ = geometry::Vec3::Zero();
  long nx_ = 0, ny_ = 0, nz_ = 0;
  double h_ = 0, max_d_ = 1.0;
  std::size_t invalid_ = 0;
  float At(long x, long y, long z) const {
    return values_[static_cast<std::size_t>((z * ny_ + y) * nx_ + x)];
  }
};

}  // namespace sweep::motion
