#include "sweep/geometry/polygon.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>

#include "sweep/core/check.h"

namespace sweep::geometry {
namespace {

double Cross(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

int Sign(double v, double eps) { return v > eps ? 1 : (v < -eps ? -1 : 0); }

bool OnSegment(const Vec2& a, const Vec2& b, const Vec2& p, double eps) {
  return std::abs(Cross(a, b, p)) <= eps && p.x() >= std::min(a.x(), b.x()) - eps &&
         p.x() <= std::max(a.x(), b.x()) + eps && p.y() >= std::min(a.y(), b.y()) - eps &&
         p.y() <= std::max(a.y(), b.y()) + eps;
}

bool ProperCross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double scale = std::max({(b - a).norm(), (d - c).norm(), 1e-300});
  const double eps = 1e-12 * scale * scale;
  const int o1 = Sign(Cross(a, b, c), eps), o2 = Sign(Cross(a, b, d), eps);
  const int o3 = Sign(Cross(c, d, a), eps), o4 = Sign(Cross(c, d, b), eps);
  return o1 * o2 < 0 && o3 * o4 < 0;
}

Vec2 ClosestOnSegment(const Vec2& a, const Vec2& b, const Vec2& p) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0) return a;
  const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return a + t * ab;
}

std::vector<Vec2> RingTo2(const std::vector<Vec3>& ring, const PlaneFrame& f) {
  std::vector<Vec2> out;
  out.reserve(ring.size());
  for (const auto& p : ring) out.push_back(f.To2(p));
  return out;
}

double Diameter(const std::vector<Vec2>& ring) {
  Eigen::AlignedBox2d box;
  for (const auto& p : ring) box.extend(p);
  return box.isEmpty() ? 0.0 : box.diagonal().norm();
}

}  // namespace

PlaneFrame FitPlane(const std::vector<Vec3>& points, bool ring) {
  SWEEP_THROW_UNLESS(points.size() >= 3, "plane fit needs >= 3 points, got {}", points.size());
  Vec3 c = Vec3::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  Mat3 cov = Mat3::Zero();
  for (const auto& p : points) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
  Vec3 n = es.eigenvectors().col(0);
  if (ring) {
    Vec3 newell = Vec3::Zero();
    for (std::size_t i = 0; i < points.size(); ++i) {
      newell += points[i].cross(points[(i + 1) % points.size()]);
    }
    if (newell.dot(n) < 0) n = -n;
  }
  PlaneFrame f;
  f.origin = c;
  f.n = n.normalized();
  f.u = es.eigenvectors().col(2).normalized();
  f.u = (f.u - f.u.dot(f.n) * f.n).normalized();
  f.v = f.n.cross(f.u);
  return f;
}

Polygon3 Polygon3FromJson(const nlohmann::json& j, const std::string& where) {
  SWEEP_THROW_UNLESS(j.is_object(), "{}: polygon JSON must be an object", where);
  SWEEP_THROW_UNLESS(j.contains("polygon"), "{}: missing field 'polygon'", where);
  auto ring = [&](const nlohmann::json& r, const std::string& field) {
    SWEEP_THROW_UNLESS(r.is_array(), "{}: '{}' must be an array of [x,y,z]", where, field);
    std::vector<Vec3> out;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const auto& p = r[i];
      SWEEP_THROW_UNLESS(p.is_array() && p.size() == 3 && p[0].is_number() && p[1].is_number() && p[2].is_number(),
                         "{}: '{}[{}]' must be [x, y, z] numbers", where, field, i);
      Vec3 v(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
      SWEEP_THROW_UNLESS(v.allFinite(), "{}: '{}[{}]' is not finite", where, field, i);
      out.push_back(v);
    }
    return out;
  };
  Polygon3 poly;
  poly.outer = ring(j.at("polygon"), "polygon");
  if (j.contains("holes")) {
    const auto& h = j.at("holes");
    SWEEP_THROW_UNLESS(h.is_array(), "{}: 'holes' must be an array of rings", where);
    for (std::size_t i = 0; i < h.size(); ++i) poly.holes.push_back(ring(h[i], fmt::format("holes[{}]", i)));
  }
  return poly;
}

Polygon3 LoadPolygonJson(const std::string& path) {
  std::ifstream in(path);
  SWEEP_THROW_UNLESS(in.good(), "cannot open file '{}'", path);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    SWEEP_THROW(Status::kInvalidArgument, "{}: JSON parse error: {}", path, e.what());
  }
  return Polygon3FromJson(j, path);
}

nlohmann::json ToJson(const Polygon3& polygon) {
  auto ring = [](const std::vector<Vec3>& r) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& p : r) a.push_back({p.x(), p.y(), p.z()});
    return a;
  };
  nlohmann::json j;
  j["polygon"] = ring(polygon.outer);
  j["holes"] = nlohmann::json::array();
  for (const auto& h : polygon.holes) j["holes"].push_back(ring(h));
  return j;
}

double SignedArea(const std::vector<Vec2>& ring) {
  double a = 0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& p = ring[i];
    const Vec2& q = ring[(i + 1) % ring.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

double Area(const Polygon2& polygon) {
  double a = std::abs(SignedArea(polygon.outer));
  for (const auto& h : polygon.holes) a -= std::abs(SignedArea(h));
  return a;
}

bool InsideRing(const std::vector<Vec2>& ring, const Vec2& p) {
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) in = !in;
    }
  }
  return in;
}

bool Inside(const Polygon2& polygon, const Vec2& p) {
  if (!InsideRing(polygon.outer, p)) return false;
  for (const auto& h : polygon.holes) {
    if (InsideRing(h, p)) return false;
  }
  return true;
}

Vec2 ClosestBoundaryPoint(const Polygon2& polygon, const Vec2& p, double* distance) {
  double best = std::numeric_limits<double>::infinity();
  Vec2 q = p;
  auto scan = [&](const std::vector<Vec2>& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      const Vec2 c = ClosestOnSegment(r[i], r[(i + 1) % r.size()], p);
      const double d = (c - p).squaredNorm();
      if (d < best) {
        best = d;
        q = c;
      }
    }
  };
  scan(polygon.outer);
  for (const auto& h : polygon.holes) scan(h);
  if (distance) *distance = std::sqrt(best);
  return q;
}

bool SegmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double scale = std::max({(b - a).norm(), (d - c).norm(), 1e-300});
  const double eps = 1e-12 * scale * scale;
  const int o1 = Sign(Cross(a, b, c), eps), o2 = Sign(Cross(a, b, d), eps);
  const int o3 = Sign(Cross(c, d, a), eps), o4 = Sign(Cross(c, d, b), eps);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  const double e = 1e-12 * scale;
  return OnSegment(a, b, c, e * scale) || OnSegment(a, b, d, e * scale) || OnSegment(c, d, a, e * scale) ||
         OnSegment(c, d, b, e * scale);
}

bool SegmentInside(const Polygon2& polygon, const Vec2& a, const Vec2& b) {
  auto crosses = [&](const std::vector<Vec2>& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (ProperCross(a, b, r[i], r[(i + 1) % r.size()])) return true;
    }
    return false;
  };
  if (crosses(polygon.outer)) return false;
  for (const auto& h : polygon.holes) {
    if (crosses(h)) return false;
  }
  return Inside(polygon, 0.5 * (a + b));
}

Polygon2 Normalized(const Polygon2& polygon) {
  Polygon2 p = polygon;
  if (SignedArea(p.outer) < 0) std::reverse(p.outer.begin(), p.outer.end());
  for (auto& h : p.holes) {
    if (SignedArea(h) > 0) std::reverse(h.begin(), h.end());
  }
  return p;
}

void ValidatePolygon2(const Polygon2& polygon, const std::string& what) {
  std::vector<const std::vector<Vec2>*> rings{&polygon.outer};
  for (const auto& h : polygon.holes) rings.push_back(&h);
  auto ring_name = [](std::size_t r) { return r == 0 ? std::string("outer boundary") : fmt::format("hole {}", r - 1); };
  const double diam = Diameter(polygon.outer);
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const auto& ring = *rings[r];
    SWEEP_THROW_UNLESS(ring.size() >= 3, "{}: {} has {} vertices (need >= 3)", what, ring_name(r), ring.size());
    for (std::size_t i = 0; i < ring.size(); ++i) {
      SWEEP_THROW_UNLESS(ring[i].allFinite(), "{}: {} vertex {} is not finite", what, ring_name(r), i);
      SWEEP_THROW_UNLESS((ring[i] - ring[(i + 1) % ring.size()]).norm() > 1e-12 * std::max(diam, 1e-300),
                         "{}: {} vertices {} and {} coincide (a ring lists each vertex once, not repeated at the end)",
                         what, ring_name(r), i, (i + 1) % ring.size());
    }
    // Degenerate: all vertices (nearly) on one line.
    double spread = 0;
    const double ring_diam = Diameter(ring);
    for (std::size_t i = 1; i < ring.size(); ++i) {
      for (std::size_t j = i + 1; j < ring.size(); ++j) spread = std::max(spread, std::abs(Cross(ring[0], ring[i], ring[j])));
    }
    SWEEP_THROW_UNLESS(ring_diam > 0 && spread > 1e-9 * ring_diam * ring_diam, "{}: {} is degenerate (all vertices on a line, area {:.3g} m^2)",
                       what, ring_name(r), std::abs(SignedArea(ring)));
  }
  // Self-intersection within and between rings: every pair of edges except neighbours.
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const auto& A = *rings[r];
    for (std::size_t i = 0; i < A.size(); ++i) {
      const Vec2& a0 = A[i];
      const Vec2& a1 = A[(i + 1) % A.size()];
      for (std::size_t s = r; s < rings.size(); ++s) {
        const auto& B = *rings[s];
        for (std::size_t j = (s == r ? i + 1 : 0); j < B.size(); ++j) {
          if (s == r && (j == i + 1 || (i == 0 && j + 1 == A.size()))) continue;  // adjacent edges
          if (SegmentsIntersect(a0, a1, B[j], B[(j + 1) % B.size()])) {
            if (s == r) {
              SWEEP_THROW(Status::kInvalidArgument, "{}: {} is self-intersecting (edge {} crosses edge {})", what,
                          ring_name(r), i, j);
            }
            SWEEP_THROW(Status::kInvalidArgument, "{}: {} edge {} intersects {} edge {}", what, ring_name(r), i,
                        ring_name(s), j);
          }
        }
      }
    }
  }
  for (std::size_t h = 0; h < polygon.holes.size(); ++h) {
    SWEEP_THROW_UNLESS(InsideRing(polygon.outer, polygon.holes[h][0]), "{}: hole {} is not inside the outer boundary",
                       what, h);
    for (std::size_t k = 0; k < polygon.holes.size(); ++k) {
      SWEEP_THROW_UNLESS(k == h || !InsideRing(polygon.holes[k], polygon.holes[h][0]),
                         "{}: hole {} lies inside hole {}", what, h, k);
    }
  }
  const double net = Area(polygon);
  SWEEP_THROW_UNLESS(net > 1e-9 * diam * diam, "{}: net area {:.3g} m^2 is not positive", what, net);
}

PlaneFrame ValidatePolygon3(const Polygon3& polygon, const std::string& what, double planarity_tolerance_m) {
  SWEEP_THROW_UNLESS(polygon.outer.size() >= 3, "{}: outer boundary has {} vertices (need >= 3)", what,
                     polygon.outer.size());
  for (std::size_t i = 0; i < polygon.outer.size(); ++i) {
    SWEEP_THROW_UNLESS(polygon.outer[i].allFinite(), "{}: outer boundary vertex {} is not finite", what, i);
  }
  for (std::size_t h = 0; h < polygon.holes.size(); ++h) {
    SWEEP_THROW_UNLESS(polygon.holes[h].size() >= 3, "{}: hole {} has {} vertices (need >= 3)", what, h,
                       polygon.holes[h].size());
  }
  const PlaneFrame f = FitPlane(polygon.outer, true);
  Eigen::AlignedBox3d box;
  for (const auto& p : polygon.outer) box.extend(p);
  const double diam = box.diagonal().norm();
  SWEEP_THROW_UNLESS(diam > 0, "{}: all outer vertices coincide", what);
  const double tol = planarity_tolerance_m > 0 ? planarity_tolerance_m : 1e-3 * diam;
  auto check_planar = [&](const std::vector<Vec3>& ring, const std::string& name) {
    for (std::size_t i = 0; i < ring.size(); ++i) {
      SWEEP_THROW_UNLESS(ring[i].allFinite(), "{}: {} vertex {} is not finite", what, name, i);
      const double d = std::abs((ring[i] - f.origin).dot(f.n));
      SWEEP_THROW_UNLESS(d <= tol, "{}: {} vertex {} is {:.3g} m off the polygon's plane (tolerance {:.3g} m): not planar",
                         what, name, i, d, tol);
    }
  };
  check_planar(polygon.outer, "outer boundary");
  for (std::size_t h = 0; h < polygon.holes.size(); ++h) check_planar(polygon.holes[h], fmt::format("hole {}", h));
  Polygon2 p2;
  p2.outer = RingTo2(polygon.outer, f);
  for (const auto& h : polygon.holes) p2.holes.push_back(RingTo2(h, f));
  ValidatePolygon2(p2, what);
  return f;
}

std::vector<std::array<int, 3>> TriangulatePolygon2(const Polygon2& input) {
  // Global vertex array: outer, then holes, in the caller's order.
  std::vector<Vec2> pts = input.outer;
  std::vector<int> ring(input.outer.size());
  std::iota(ring.begin(), ring.end(), 0);
  if (SignedArea(input.outer) < 0) std::reverse(ring.begin(), ring.end());
  struct Hole {
    std::vector<int> idx;
    double max_x;
  };
  std::vector<Hole> holes;
  for (const auto& h : input.holes) {
    Hole hole;
    double mx = -std::numeric_limits<double>::infinity();
    for (const auto& p : h) {
      hole.idx.push_back(static_cast<int>(pts.size()));
      pts.push_back(p);
      mx = std::max(mx, p.x());
    }
    if (SignedArea(h) > 0) std::reverse(hole.idx.begin(), hole.idx.end());  // holes clockwise
    hole.max_x = mx;
    holes.push_back(std::move(hole));
  }
  std::sort(holes.begin(), holes.end(), [](const Hole& a, const Hole& b) { return a.max_x > b.max_x; });

  // Bridge each hole to the current ring (Eberly 2008, sec. 3, with a visibility check by brute force).
  for (std::size_t hi = 0; hi < holes.size(); ++hi) {
    const auto& h = holes[hi].idx;
    int m_pos = 0;
    for (int k = 1; k < static_cast<int>(h.size()); ++k) {
      if (pts[h[k]].x() > pts[h[m_pos]].x()) m_pos = k;
    }
    const int m = h[m_pos];
    const Vec2 M = pts[m];
    std::vector<int> order(ring.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return (pts[ring[a]] - M).squaredNorm() < (pts[ring[b]] - M).squaredNorm(); });
    int chosen = -1;
    auto blocked_by = [&](const std::vector<int>& r, int p_idx) {
      for (std::size_t e = 0; e < r.size(); ++e) {
        const int a = r[e], b = r[(e + 1) % r.size()];
        if (a == m || b == m || a == p_idx || b == p_idx) continue;
        if (SegmentsIntersect(M, pts[p_idx], pts[a], pts[b])) return true;
      }
      return false;
    };
    for (int pos : order) {
      const int p_idx = ring[pos];
      const Vec2& P = pts[p_idx];
      const Vec2& A = pts[ring[(pos + ring.size() - 1) % ring.size()]];
      const Vec2& B = pts[ring[(pos + 1) % ring.size()]];
      const bool convex = Cross(A, P, B) > 0;
      const bool l1 = Cross(A, P, M) > 0, l2 = Cross(P, B, M) > 0;
      if (convex ? !(l1 && l2) : !(l1 || l2)) continue;  // M not in P's interior wedge
      if (blocked_by(ring, p_idx)) continue;
      bool blocked = false;
      for (std::size_t hj = hi; hj < holes.size() && !blocked; ++hj) blocked = blocked_by(holes[hj].idx, p_idx);
      if (blocked) continue;
      chosen = pos;
      break;
    }
    SWEEP_CHECK_MSG(chosen >= 0, "no bridge found for a hole (invalid polygon?)");
    std::vector<int> merged(ring.begin(), ring.begin() + chosen + 1);
    for (std::size_t k = 0; k <= h.size(); ++k) merged.push_back(h[(m_pos + k) % h.size()]);
    merged.push_back(ring[chosen]);
    merged.insert(merged.end(), ring.begin() + chosen + 1, ring.end());
    ring = std::move(merged);
  }

  // Ear clipping.
  std::vector<std::array<int, 3>> tris;
  double diam = Diameter(input.outer);
  const double eps = 1e-14 * diam * diam;
  auto point_in_tri = [&](const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
    return Cross(a, b, p) >= -eps && Cross(b, c, p) >= -eps && Cross(c, a, p) >= -eps;
  };
  std::size_t guard = 0;
  std::size_t i = 0;
  while (ring.size() > 3) {
    const std::size_t n = ring.size();
    const int ia = ring[(i + n - 1) % n], ib = ring[i % n], ic = ring[(i + 1) % n];
    const Vec2 &a = pts[ia], &b = pts[ib], &c = pts[ic];
    bool ear = Cross(a, b, c) > eps;
    if (ear) {
      for (std::size_t k = 0; k < n && ear; ++k) {
        const int v = ring[k];
        if (v == ia || v == ib || v == ic) continue;
        const Vec2& p = pts[v];
        if (p == a || p == b || p == c) continue;
        if (point_in_tri(p, a, b, c)) ear = false;
      }
    }
    if (ear || guard > 2 * n) {
      // guard: no ear found in a full pass (numerically degenerate input): clip anyway.
      if (Cross(a, b, c) > 0) tris.push_back({ia, ib, ic});
      ring.erase(ring.begin() + static_cast<long>(i % n));
      guard = 0;
      if (i > 0) --i;
    } else {
      ++guard;
      i = (i + 1) % n;
    }
  }
  if (ring.size() == 3 && Cross(pts[ring[0]], pts[ring[1]], pts[ring[2]]) > 0) {
    tris.push_back({ring[0], ring[1], ring[2]});
  }
  return tris;
}

TriangleMesh TriangulatePolygon3(const Polygon3& polygon, const std::string& what) {
  const PlaneFrame f = ValidatePolygon3(polygon, what);
  Polygon2 p2;
  p2.outer = RingTo2(polygon.outer, f);
  for (const auto& h : polygon.holes) p2.holes.push_back(RingTo2(h, f));
  TriangleMesh m;
  m.vertices = polygon.outer;
  for (const auto& h : polygon.holes) m.vertices.insert(m.vertices.end(), h.begin(), h.end());
  // Project onto the plane so the mesh is exactly planar.
  for (auto& v : m.vertices) v = f.To3(f.To2(v));
  m.faces = TriangulatePolygon2(p2);
  m.vertex_normals.assign(m.vertices.size(), f.n);
  return m;
}

}  // namespace sweep::geometry
