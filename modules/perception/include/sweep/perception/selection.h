#pragma once
// Selection of surfaces from a segmented scene (paper section II-A.2: the operator picks
// segments or crops with a bounding box).

#include <string>
#include <vector>

#include "sweep/geometry/types.h"
#include "sweep/perception/segmentation.h"

namespace sweep::perception {

/// A box with centre, half extents (m, > 0) and orientation R_WB = Rz(yaw) Ry(pitch) Rx(roll).
struct OrientedBox {
  geometry::Vec3 center = geometry::Vec3::Zero();
  geometry::Vec3 half_extents = geometry::Vec3::Zero();
  double roll = 0, pitch = 0, yaw = 0;
  bool Contains(const geometry::Vec3& p_W) const;
};

struct Selection {
  std::string name;          ///< "segment-3", "box-0" or "merged"
  geometry::PointCloud points;
  double area_m2 = 0;
};

struct SelectOptions {
  bool merge = false;           ///< one selection of all (union, no duplicate points)
  double area_cell_m = 0.01;    ///< grid for SurfaceAreaEstimate
};

/// One selection per segment id and per box (in that order), or one merged selection.
/// `cloud` (with normals) and `labels` are the scene's processed cloud and its segment id per
/// point. Throws sweep::Error(kInvalidArgument) when nothing is asked for, an id is not a
/// segment of `segments`, a box has a non-positive or non-finite extent, or a box holds no point.
std::vector<Selection> Select(const geometry::PointCloud& cloud, const std::vector<int>& labels,
                              const std::vector<Segment>& segments, const std::vector<int>& segment_ids,
                              const std::vector<OrientedBox>& boxes, const SelectOptions& options = {});

}  // namespace sweep::perception
