#include "sweep/perception/filters.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "grid.h"
#include "sweep/core/check.h"

namespace sweep::perception {
using geometry::PointCloud;
using geometry::Vec3;
using internal::PointGrid;

PointCloud VoxelDownsample(const PointCloud& cloud, double leaf_m) {
  SWEEP_THROW_UNLESS(std::isfinite(leaf_m) && leaf_m > 0, "voxel down-sampling leaf must be > 0, got {}", leaf_m);
  // Cells are centred on multiples of leaf_m: TSDF surface points lie on voxel grid lines
  // (multiples of the voxel size), which would otherwise be cell faces, and a centroid rounded
  // to either side of a face makes down-sampling unstable (a second pass merged 20 % of cells).
  std::vector<Vec3> shifted(cloud.points.size());
  const Vec3 half = Vec3::Constant(0.5 * leaf_m);
  for (std::size_t i = 0; i < shifted.size(); ++i) shifted[i] = cloud.points[i] + half;
  const PointGrid grid(shifted, nullptr, leaf_m);
  const bool has_n = !cloud.normals.empty(), has_c = !cloud.colors.empty();
  PointCloud out;
  const std::size_t m = grid.num_cells();
  out.points.resize(m);
  if (has_n) out.normals.resize(m);
  if (has_c) out.colors.resize(m);
  for (std::size_t c = 0; c < m; ++c) {
    Vec3 p = Vec3::Zero(), n = Vec3::Zero(), col = Vec3::Zero();
    const int b = grid.start[c], e = grid.start[c + 1];
    for (int k = b; k < e; ++k) {
      const int i = grid.items[k];
      p += cloud.points[i];
      if (has_n) n += cloud.normals[i];
      if (has_c) col += Vec3(cloud.colors[i][0], cloud.colors[i][1], cloud.colors[i][2]);
    }
    const double cnt = e - b;
    out.points[c] = p / cnt;
    if (has_n) {
      const double len = n.norm();
      out.normals[c] = len > 1e-12 ? Vec3(n / len) : cloud.normals[grid.items[b]];
    }
    if (has_c) {
      col /= cnt;
      out.colors[c] = {static_cast<std::uint8_t>(std::lround(col.x())), static_cast<std::uint8_t>(std::lround(col.y())),
                       static_cast<std::uint8_t>(std::lround(col.z()))};
    }
  }
  return out;
}

std::vector<int> RadiusInliers(const PointCloud& cloud, double radius_m, int min_neighbors) {
  SWEEP_THROW_UNLESS(std::isfinite(radius_m) && radius_m > 0, "outlier radius must be > 0, got {}", radius_m);
  const PointGrid grid(cloud.points, nullptr, radius_m);
  const double r2 = radius_m * radius_m;
  std::vector<char> keep(cloud.size(), 0);
  std::vector<int> nb;
  // Any two points of one octant of a cell (edge r/2, diagonal 0.87 r) are within r of each
  // other: an octant of more than min_neighbors points keeps them all without a search (most
  // of a dense scan's points).
  const double inv2 = 2.0 / radius_m;
  std::vector<unsigned char> octant;
  for (std::size_t c = 0; c < grid.num_cells(); ++c) {
    const auto& cc = grid.coords[c];
    const int first = grid.start[c], last = grid.start[c + 1];
    int in_octant[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    octant.resize(static_cast<std::size_t>(last - first));
    for (int k = first; k < last; ++k) {
      const Vec3& p = cloud.points[grid.items[k]];
      const int ox = std::clamp(static_cast<int>(std::floor(p.x() * inv2)) - 2 * cc.x, 0, 1);
      const int oy = std::clamp(static_cast<int>(std::floor(p.y() * inv2)) - 2 * cc.y, 0, 1);
      const int oz = std::clamp(static_cast<int>(std::floor(p.z() * inv2)) - 2 * cc.z, 0, 1);
      octant[k - first] = static_cast<unsigned char>(ox | oy << 1 | oz << 2);
      ++in_octant[octant[k - first]];
    }
    bool searched = false;
    for (int k = first; k < last; ++k) {
      const int i = grid.items[k];
      if (in_octant[octant[k - first]] > min_neighbors) {
        keep[i] = 1;
        continue;
      }
      if (!searched) {
        grid.Neighbors(static_cast<int>(c), &nb);
        searched = true;
      }
      const Vec3& p = cloud.points[i];
      int count = 0;
      for (int cn : nb) {
        for (int q = grid.start[cn]; q < grid.start[cn + 1] && count < min_neighbors; ++q) {
          const int j = grid.items[q];
          if (j != i && (cloud.points[j] - p).squaredNorm() <= r2) ++count;
        }
        if (count >= min_neighbors) break;
      }
      keep[i] = count >= min_neighbors;
    }
  }
  std::vector<int> out;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) out.push_back(static_cast<int>(i));
  return out;
}

PointCloud Subset(const PointCloud& cloud, const std::vector<int>& indices) {
  PointCloud out;
  out.points.reserve(indices.size());
  for (int i : indices) out.points.push_back(cloud.points[i]);
  if (!cloud.normals.empty())
    for (int i : indices) out.normals.push_back(cloud.normals[i]);
  if (!cloud.colors.empty())
    for (int i : indices) out.colors.push_back(cloud.colors[i]);
  return out;
}

void EstimateNormals(PointCloud& cloud, double radius_m, const Vec3& viewpoint_W) {
  SWEEP_THROW_UNLESS(std::isfinite(radius_m) && radius_m > 0, "normal radius must be > 0, got {}", radius_m);
  const PointGrid grid(cloud.points, nullptr, radius_m);
  const double r2 = radius_m * radius_m;
  cloud.normals.assign(cloud.size(), Vec3::UnitZ());
  std::vector<int> nb;
  for (std::size_t c = 0; c < grid.num_cells(); ++c) {
    grid.Neighbors(static_cast<int>(c), &nb);
    for (int k = grid.start[c]; k < grid.start[c + 1]; ++k) {
      const int i = grid.items[k];
      const Vec3& p = cloud.points[i];
      Vec3 mean = Vec3::Zero();
      Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
      int count = 0;
      for (int cn : nb)
        for (int q = grid.start[cn]; q < grid.start[cn + 1]; ++q) {
          const Vec3 d = cloud.points[grid.items[q]] - p;
          if (d.squaredNorm() > r2) continue;
          mean += d;
          S += d * d.transpose();
          ++count;
        }
      Vec3 n;
      const Vec3 to_view = viewpoint_W - p;
      if (count >= 3) {
        mean /= count;
        S = S / count - mean * mean.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
        es.computeDirect(S);
        n = es.eigenvectors().col(0);
      } else {
        n = to_view;
      }
      if (n.dot(to_view) < 0) n = -n;
      const double len = n.norm();
      cloud.normals[i] = len > 1e-12 ? Vec3(n / len) : Vec3::UnitZ();
    }
  }
}

double SurfaceAreaEstimate(const std::vector<Vec3>& points, const std::vector<Vec3>& normals, double cell_m) {
  SWEEP_THROW_UNLESS(std::isfinite(cell_m) && cell_m > 0, "area cell must be > 0, got {}", cell_m);
  SWEEP_THROW_UNLESS(normals.size() == points.size(), "area estimate needs one normal per point ({} for {})",
                     normals.size(), points.size());
  if (points.empty()) return 0;
  const PointGrid grid(points, nullptr, cell_m);
  double area = 0;
  for (std::size_t c = 0; c < grid.num_cells(); ++c) {
    Vec3 n = Vec3::Zero();
    for (int k = grid.start[c]; k < grid.start[c + 1]; ++k) n += normals[grid.items[k]];
    const double len = n.norm();
    const double l1 = len > 1e-12 ? n.cwiseAbs().sum() / len : std::sqrt(3.0);
    area += cell_m * cell_m / l1;
  }
  return area;
}

}  // namespace sweep::perception
