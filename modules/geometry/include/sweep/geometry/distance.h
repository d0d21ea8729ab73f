#pragma once
// Exact closest points between geometric primitives and sets: point-triangle, segment-segment,
// triangle-triangle, mesh-mesh (AABB tree, dual traversal) and planar polygon to polygon
// (triangulated, holes and non-convex allowed), under a diagonal weighted metric
// d(p, q) = sqrt(sum_k w_k (p_k - q_k)^2), computed by scaling coordinates by sqrt(w).
// Formulas: C. Ericson, "Real-Time Collision Detection", 2005, sections 5.1.5 and 5.1.9.

#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::geometry {

/// Two attaining points (on the first and on the second set) and their (weighted) distance.
struct ClosestPoints {
  Vec3 a = Vec3::Zero();
  Vec3 b = Vec3::Zero();
  double distance = 0;
};

/// Closest point of triangle abc to p (unweighted).
Vec3 ClosestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);
/// Closest points of segments p0p1 and q0q1 (unweighted; degenerate segments allowed).
ClosestPoints SegmentSegment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);
/// Closest points of two triangles (unweighted); distance 0 with a common point when they touch
/// or intersect (including coplanar overlap).
ClosestPoints TriangleTriangle(const std::array<Vec3, 3>& A, const std::array<Vec3, 3>& B);

/// An AABB tree over a mesh's triangles in scaled coordinates, built once and queried many
/// times (the model/workspace split of docs/design.md#solvers).
class MeshDistanceTree {
 public:
  /// `weights` (> 0 each) define the metric; the mesh must have at least one face.
  /// Throws sweep::Error for a mesh without faces, an out-of-range index or bad weights.
  MeshDistanceTree(const TriangleMesh& mesh, const Vec3& weights = Vec3::Ones());
  /// Weighted closest points between the two meshes (a on this, b on other). Both trees must
  /// use the same weights.
  ClosestPoints Distance(const MeshDistanceTree& other) const;
  /// Weighted closest point of this mesh to p (a = on mesh, b = p).
  ClosestPoints Distance(const Vec3& p) const;
  const Vec3& weights() const { return w_; }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int begin = 0, end = 0;     // triangle range (leaves)
  };
  int Build(int begin, int end);
  Vec3 w_, sw_;
  std::vector<std::array<Vec3, 3>> tri_;  // scaled
  std::vector<Node> nodes_;
  friend struct TreePair;
};

/// Weighted set distance between two meshes with the attaining points (unscaled coordinates).
ClosestPoints MeshMeshDistance(const TriangleMesh& a, const TriangleMesh& b, const Vec3& weights = Vec3::Ones());
/// Weighted distance of p to a mesh (a = closest point on the mesh, b = p).
ClosestPoints PointMeshDistance(const Vec3& p, const TriangleMesh& mesh, const Vec3& weights = Vec3::Ones());
/// Weighted set distance between two planar polygons with holes (validated and triangulated
/// by TriangulatePolygon3; throws sweep::Error for an invalid polygon).
ClosestPoints PolygonPolygonDistance(const Polygon3& a, const Polygon3& b, const Vec3& weights = Vec3::Ones());

}  // namespace sweep::geometry
