#include "sweep/perception/selection.h"

#include <cmath>

#include "sweep/core/check.h"
#include "sweep/perception/filters.h"

namespace sweep::perception {
using geometry::Vec3;

bool OrientedBox::Contains(const Vec3& p_W) const {
  const Eigen::Matrix3d R_WB = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                                Eigen::AngleAxisd(roll, Vec3::UnitX()))
                                   .toRotationMatrix();
  const Vec3 p_B = R_WB.transpose() * (p_W - center);
  return (p_B.cwiseAbs().array() <= half_extents.array()).all();
}

std::vector<Selection> Select(const geometry::PointCloud& cloud, const std::vector<int>& labels,
                              const std::vector<Segment>& segments, const std::vector<int>& segment_ids,
                              const std::vector<OrientedBox>& boxes, const SelectOptions& options) {
  SWEEP_THROW_UNLESS(!segment_ids.empty() || !boxes.empty(),
                     "empty selection: give at least one segment id or one box");
  SWEEP_THROW_UNLESS(labels.size() == cloud.size(), "selection: {} labels for {} points", labels.size(), cloud.size());
  SWEEP_THROW_UNLESS(cloud.normals.size() == cloud.size(), "selection: the scene cloud has no normals");
  for (int id : segment_ids) {
    bool known = false;
    for (const Segment& s : segments) known |= s.id == id;
    SWEEP_THROW_UNLESS(known, "unknown segment id {} (the scene has {} segments, ids 0..{})", id, segments.size(),
                       static_cast<int>(segments.size()) - 1);
  }
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const OrientedBox& box = boxes[b];
    SWEEP_THROW_UNLESS(box.center.allFinite() && std::isfinite(box.roll) && std::isfinite(box.pitch) &&
                           std::isfinite(box.yaw),
                       "box {}: centre and angles must be finite", b);
    SWEEP_THROW_UNLESS(box.half_extents.allFinite() && (box.half_extents.array() > 0).all(),
                       "box {}: half extents must be > 0, got ({}, {}, {})", b, box.half_extents.x(),
                       box.half_extents.y(), box.half_extents.z());
  }
  std::vector<std::vector<int>> picks;
  std::vector<std::string> names;
  for (int id : segment_ids) {
    std::vector<int> idx;
    for (std::size_t i = 0; i < labels.size(); ++i)
      if (labels[i] == id) idx.push_back(static_cast<int>(i));
    SWEEP_THROW_UNLESS(!idx.empty(), "segment {} has no points in the scene cloud", id);
    picks.push_back(std::move(idx));
    names.push_back("segment-" + std::to_string(id));
  }
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    std::vector<int> idx;
    for (std::size_t i = 0; i < cloud.size(); ++i)
      if (boxes[b].Contains(cloud.points[i])) idx.push_back(static_cast<int>(i));
    SWEEP_THROW_UNLESS(!idx.empty(), "box {} (centre {:.3f} {:.3f} {:.3f}) holds no point of the scene", b,
                       boxes[b].center.x(), boxes[b].center.y(), boxes[b].center.z());
    picks.push_back(std::move(idx));
    names.push_back("box-" + std::to_string(b));
  }
  if (options.merge) {
    std::vector<char> mask(cloud.size(), 0);
    for (const auto& p : picks)
      for (int i : p) mask[i] = 1;
    std::vector<int> all;
    for (std::size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) all.push_back(static_cast<int>(i));
    picks = {all};
    names = {"merged"};
  }
  std::vector<Selection> out;
  for (std::size_t k = 0; k < picks.size(); ++k) {
    Selection s;
    s.name = names[k];
    s.points = Subset(cloud, picks[k]);
    s.area_m2 = SurfaceAreaEstimate(s.points.points, s.points.normals, options.area_cell_m);
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace sweep::perception
