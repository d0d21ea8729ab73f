#pragma once
// A surface flattened to the plane with its back-reference: the type the surface module
// produces and the coverage module consumes (neither includes the other; docs/design.md#layers).

#include <Eigen/Core>

#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::geometry {

/// Metric distortion of one triangle of the map: singular values of the Jacobian d p3 / d uv
/// (3D length per unit 2D length), and the 2D direction of the largest stretch.
struct TriangleStretch {
  double sigma_max = 1;
  double sigma_min = 1;
  Vec2 dir_max = Vec2::UnitX();
};

/// A point of the surface found from a 2D point.
struct SurfacePoint {
  int face = -1;           ///< triangle index into mesh().faces
  Vec3 bary = Vec3::Zero();  ///< barycentric coordinates in that triangle (sum 1, >= 0)
  Vec3 p = Vec3::Zero();   ///< 3D point on the surface (world frame, m)
  Vec3 n = Vec3::UnitZ();  ///< unit surface normal, out of the material
  bool inside = false;     ///< false: the 2D point was outside the map, p is the closest surface point
};

/// A triangle mesh that is a topological disk (possibly with holes), with one 2D point per
/// vertex (metres in the flattened plane), the 2D boundary (outer counter-clockwise, holes
/// clockwise) and a spatial index for back-projection. Immutable once built.
class SurfaceMap {
 public:
  SurfaceMap() = default;
  /// `mesh` in world frame; `uv` one per vertex; `method` names the flattening. Faces must be
  /// counter-clockwise in uv (the constructor flips u globally if most of the area is not).
  /// Throws sweep::Error if sizes differ or the mesh is empty.
  SurfaceMap(TriangleMesh mesh, std::vector<Vec2> uv, std::string method);

  const TriangleMesh& mesh() const { return mesh_; }
  const std::vector<Vec2>& uv() const { return uv_; }
  const Polygon2& boundary() const { return boundary_; }
  const std::string& method() const { return method_; }
  const std::vector<TriangleStretch>& stretch() const { return stretch_; }
  /// Jacobian d p3 / d uv of triangle f (3x2, constant per triangle).
  const Eigen::Matrix<double, 3, 2>& Jacobian(int f) const { return jac_[f]; }
  /// 3D distance between the level lines {uv . d = c} and {uv . d = c + 1} per unit, on face f,
  /// for a unit 2D direction d: 1 / |grad_S (uv . d)|.
  double CrossStretch(int f, const Vec2& d) const;
  double area3() const { return area3_; }
  double area2() const { return area2_; }

  /// The surface point of a 2D point; outside the map the closest triangle's closest point.
  SurfacePoint Locate(const Vec2& q) const;
  /// The surface point at face f with barycentric coordinates `bary`.
  SurfacePoint At(int f, const Vec3& bary) const;
  /// Face normal (unit) of triangle f.
  Vec3 FaceNormal(int f) const;

 private:
  void BuildIndex();
  void BuildBoundary();
  TriangleMesh mesh_;
  std::vector<Vec2> uv_;
  std::string method_;
  Polygon2 boundary_;
  std::vector<TriangleStretch> stretch_;
  std::vector<Eigen::Matrix<double, 3, 2>> jac_;
  double area3_ = 0, area2_ = 0;
  // uniform grid over the uv bounding box: cell -> faces overlapping it
  Vec2 grid_min_ = Vec2::Zero();
  double cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> cells_;
};

/// Extracts boundary loops of a mesh (edges used by one face), each as vertex indices in the
/// faces' orientation; `non_manifold_edges` (optional) counts edges used by > 2 faces.
std::vector<std::vector<int>> BoundaryLoops(const TriangleMesh& mesh, int* non_manifold_edges = nullptr);

/// Area-weighted vertex normals (unit) from the faces' orientation.
std::vector<Vec3> ComputeVertexNormals(const TriangleMesh& mesh);
/// Total 3D area of a mesh.
double MeshArea(const TriangleMesh& mesh);
/// Per vertex, the sum of its faces' corner angles (2 pi inside a flat region; the angle
/// defect 2 pi - sum is the discrete Gaussian curvature).
std::vector<double> VertexAngleSums(const TriangleMesh& mesh);

}  // namespace sweep::geometry
