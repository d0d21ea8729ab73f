#pragma once
// Plain geometric value types shared by the algorithm modules. Frames: world W unless named.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace sweep::geometry {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Iso3 = Eigen::Isometry3d;
using Quat = Eigen::Quaterniond;
using Rgb = std::array<std::uint8_t, 3>;

/// A triangle mesh; faces index into vertices, counter-clockwise seen from the outside
/// (the normal points out of the material, towards the tool).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> faces;
  std::vector<Vec3> vertex_normals;  ///< empty or one per vertex
};

/// A point cloud; normals and colors are empty or one per point.
struct PointCloud {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;
  std::vector<Rgb> colors;
  std::size_t size() const { return points.size(); }
};

/// A planar polygon in 3D with holes: vertices in order, not repeated at the end.
struct Polygon3 {
  std::vector<Vec3> outer;
  std::vector<std::vector<Vec3>> holes;
};

/// A polygon in the plane with holes.
struct Polygon2 {
  std::vector<Vec2> outer;
  std::vector<std::vector<Vec2>> holes;
};

}  // namespace sweep::geometry
