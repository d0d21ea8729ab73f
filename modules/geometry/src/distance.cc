#include "sweep/geometry/distance.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sweep/core/check.h"
#include "sweep/geometry/polygon.h"

namespace sweep::geometry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Segment p0p1 against triangle abc: intersection point if the segment crosses the triangle's
// plane inside it (Moller-Trumbore with the segment parameter in [0, 1]).
bool SegmentHitsTriangle(const Vec3& p0, const Vec3& p1, const std::array<Vec3, 3>& T, Vec3* hit) {
  const Vec3 d = p1 - p0;
  const Vec3 e1 = T[1] - T[0], e2 = T[2] - T[0];
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  const double scale = e1.norm() * e2.norm() * d.norm();
  if (std::abs(det) <= 1e-14 * scale) return false;  // parallel: edge-edge / vertex cases cover it
  const double inv = 1.0 / det;
  const Vec3 s = p0 - T[0];
  const double u = inv * s.dot(h);
  if (u < 0 || u > 1) return false;
  const Vec3 q = s.cross(e1);
  const double v = inv * d.dot(q);
  if (v < 0 || u + v > 1) return false;
  const double t = inv * e2.dot(q);
  if (t < 0 || t > 1) return false;
  *hit = p0 + t * d;
  return true;
}

double BoxDistance2(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  double s = 0;
  for (int k = 0; k < 3; ++k) {
    const double g = std::max({0.0, a.min()[k] - b.max()[k], b.min()[k] - a.max()[k]});
    s += g * g;
  }
  return s;
}

double PointBoxDistance2(const Vec3& p, const Eigen::AlignedBox3d& b) {
  double s = 0;
  for (int k = 0; k < 3; ++k) {
    const double g = std::max({0.0, b.min()[k] - p[k], p[k] - b.max()[k]});
    s += g * g;
  }
  return s;
}

}  // namespace

Vec3 ClosestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Ericson 5.1.5: Voronoi regions of the vertices, edges, then the face.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double den = d1 - d3;
    return den > 0 ? Vec3(a + (d1 / den) * ab) : a;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double den = d2 - d6;
    return den > 0 ? Vec3(a + (d2 / den) * ac) : a;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    return den > 0 ? Vec3(b + ((d4 - d3) / den) * (c - b)) : b;
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {
    // Degenerate (zero-area) triangle: closest of its three edges.
    ClosestPoints best{a, p, (a - p).norm()};
    for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const ClosestPoints q = SegmentSegment(x, y, p, p);
      if (q.distance < best.distance) best = q;
    }
    return best.a;
  }
  const double denom = 1.0 / sum;
  return a + ab * (vb * denom) + ac * (vc * denom);
}

ClosestPoints SegmentSegment(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  // Ericson 5.1.9.
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kEps = 1e-300;
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) {
    s = t = 0;
  } else if (a <= kEps) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      t = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  ClosestPoints out;
  out.a = p1 + d1 * s;
  out.b = p2 + d2 * t;
  out.distance = (out.a - out.b).norm();
  return out;
}

ClosestPoints TriangleTriangle(const std::array<Vec3, 3>& A, const std::array<Vec3, 3>& B) {
  ClosestPoints best;
  best.distance = kInf;
  // Crossing: an edge of one triangle through the other.
  Vec3 hit;
  for (int i = 0; i < 3; ++i) {
    if (SegmentHitsTriangle(A[i], A[(i + 1) % 3], B, &hit)) return {hit, hit, 0.0};
    if (SegmentHitsTriangle(B[i], B[(i + 1) % 3], A, &hit)) return {hit, hit, 0.0};
  }
  for (int i = 0; i < 3; ++i) {
    const Vec3 qa = ClosestPointOnTriangle(B[i], A[0], A[1], A[2]);
    const double da = (qa - B[i]).norm();
    if (da < best.distance) best = {qa, B[i], da};
    const Vec3 qb = ClosestPointOnTriangle(A[i], B[0], B[1], B[2]);
    const double db = (qb - A[i]).norm();
    if (db < best.distance) best = {A[i], qb, db};
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const ClosestPoints c = SegmentSegment(A[i], A[(i + 1) % 3], B[j], B[(j + 1) % 3]);
      if (c.distance < best.distance) best = c;
    }
  return best;
}

MeshDistanceTree::MeshDistanceTree(const TriangleMesh& mesh, const Vec3& weights) : w_(weights) {
  SWEEP_THROW_UNLESS(weights.allFinite() && (weights.array() > 0).all(), "distance weights must be > 0, got [{}, {}, {}]",
                     weights.x(), weights.y(), weights.z());
  SWEEP_THROW_UNLESS(!mesh.faces.empty(), "distance: mesh has no faces");
  sw_ = weights.cwiseSqrt();
  const int nv = static_cast<int>(mesh.vertices.size());
  tri_.reserve(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    std::array<Vec3, 3> t;
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.faces[f][k];
      SWEEP_THROW_UNLESS(i >= 0 && i < nv, "distance: faces[{}] index {} out of range", f, i);
      t[k] = mesh.vertices[i].cwiseProduct(sw_);
    }
    tri_.push_back(t);
  }
  nodes_.reserve(2 * tri_.size());
  Build(0, static_cast<int>(tri_.size()));
}

int MeshDistanceTree::Build(int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back({});
  Eigen::AlignedBox3d box;
  for (int i = begin; i < end; ++i)
    for (const Vec3& p : tri_[i]) box.extend(p);
  nodes_[id].box = box;
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  if (end - begin <= 4) return id;
  int axis;
  box.sizes().maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(tri_.begin() + begin, tri_.begin() + mid, tri_.begin() + end,
                   [axis](const auto& x, const auto& y) {
                     return x[0][axis] + x[1][axis] + x[2][axis] < y[0][axis] + y[1][axis] + y[2][axis];
                   });
  const int l = Build(begin, mid);
  const int r = Build(mid, end);
  nodes_[id].left = l;
  nodes_[id].right = r;
  return id;
}

ClosestPoints MeshDistanceTree::Distance(const MeshDistanceTree& o) const {
  SWEEP_THROW_UNLESS((w_ - o.w_).norm() == 0, "distance: trees use different weights");
  ClosestPoints best;
  best.distance = kInf;
  double best2 = kInf;
  // Depth-first dual traversal, nearer child pair first; prune by box distance.
  std::vector<std::pair<int, int>> stack{{0, 0}};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    const Node& a = nodes_[i];
    const Node& b = o.nodes_[j];
    if (BoxDistance2(a.box, b.box) >= best2) continue;
    const bool la = a.left < 0, lb = b.left < 0;
    if (la && lb) {
      for (int s = a.begin; s < a.end; ++s)
        for (int t = b.begin; t < b.end; ++t) {
          const ClosestPoints c = TriangleTriangle(tri_[s], o.tri_[t]);
          if (c.distance < best.distance) best = c, best2 = c.distance * c.distance;
        }
      if (best2 == 0) break;
      continue;
    }
    // Split the larger (or the non-leaf) node.
    std::pair<int, int> c1, c2;
    if (lb || (!la && a.box.sizes().squaredNorm() >= b.box.sizes().squaredNorm())) {
      c1 = {a.left, j}, c2 = {a.right, j};
    } else {
      c1 = {i, b.left}, c2 = {i, b.right};
    }
    const double d1 = BoxDistance2(nodes_[c1.first].box, o.nodes_[c1.second].box);
    const double d2 = BoxDistance2(nodes_[c2.first].box, o.nodes_[c2.second].box);
    if (d1 <= d2) stack.push_back(c2), stack.push_back(c1);
    else stack.push_back(c1), stack.push_back(c2);
  }
  const Vec3 inv = sw_.cwiseInverse();
  best.a = best.a.cwiseProduct(inv);
  best.b = best.b.cwiseProduct(inv);
  return best;
}

ClosestPoints MeshDistanceTree::Distance(const Vec3& p_in) const {
  const Vec3 p = p_in.cwiseProduct(sw_);
  ClosestPoints best;
  best.distance = kInf;
  double best2 = kInf;
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const int i = stack.back();
    stack.pop_back();
    const Node& n = nodes_[i];
    if (PointBoxDistance2(p, n.box) >= best2) continue;
    if (n.left < 0) {
      for (int s = n.begin; s < n.end; ++s) {
        const Vec3 q = ClosestPointOnTriangle(p, tri_[s][0], tri_[s][1], tri_[s][2]);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2) best2 = d2, best.a = q;
      }
      continue;
    }
    const double dl = PointBoxDistance2(p, nodes_[n.left].box), dr = PointBoxDistance2(p, nodes_[n.right].box);
    if (dl <= dr) stack.push_back(n.right), stack.push_back(n.left);
    else stack.push_back(n.left), stack.push_back(n.right);
  }
  best.distance = std::sqrt(best2);
  best.a = best.a.cwiseProduct(sw_.cwiseInverse());
  best.b = p_in;
  return best;
}

ClosestPoints MeshMeshDistance(const TriangleMesh& a, const TriangleMesh& b, const Vec3& weights) {
  return MeshDistanceTree(a, weights).Distance(MeshDistanceTree(b, weights));
}

ClosestPoints PointMeshDistance(const Vec3& p, const TriangleMesh& mesh, const Vec3& weights) {
  return MeshDistanceTree(mesh, weights).Distance(p);
}

ClosestPoints PolygonPolygonDistance(const Polygon3& a, const Polygon3& b, const Vec3& weights) {
  return MeshMeshDistance(TriangulatePolygon3(a, "polygon a"), TriangulatePolygon3(b, "polygon b"), weights);
}

}  // namespace sweep::geometry
