// Geodesic-offset coverage of a chart: lanes are level lines of the geodesic distance from a
// part of the chart's boundary (see coverage.h, PlanGeodesicSweep).

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <utility>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/coverage/coverage.h"
#include "sweep/geometry/distance.h"  // ClosestPointOnTriangle
#include "sweep_internal.h"

namespace sweep::coverage {
namespace {

using geometry::SurfaceMap;
using geometry::TriangleMesh;
using internal::Built;
using internal::PathStation;
using internal::Router;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr double kLaneMargin = 0.02;
constexpr int kRaggedSides = 6;  // an outline with more sides (35-degree corners, all loops) is ragged
constexpr int kMaxSpursPerRound = 200;  // the rest are left to the next round (or uncovered)

// How the distance at C is found from A and B across triangle (A, B, C), the triangle laid flat
// with C on the far side of AB from the front:
// - kPlane: the front is a straight line through A and B's values (Kimmel and Sethian,
//   "Computing geodesic paths on manifolds", PNAS 1998), exact for a distance from a line, as
//   from a boundary side or a rim. A point source seen through one edge would need a curved
//   front; the plane front slightly overestimates it.
// - kPoint: the front is a circle round a virtual source at distance dA from A and dB from B,
//   exact for a distance from a point (a slit's tip). From a line it underestimates, most where
//   AB is long beside the distances (dA = dB = h gives cy + sqrt(h^2 - c^2/4), not cy + h):
//   lanes from a side then drift up to 30 % of a spacing too far on a steep dome's stretched
//   triangles.
// A front that does not cross AB on its way to C gives the edge updates instead.
enum class Front { kPlane, kPoint };

double FrontUpdate(Front front, const Vec3& A, const Vec3& B, const Vec3& C, double dA, double dB) {
  const double edge = std::min(dA + (C - A).norm(), dB + (C - B).norm());
  const Vec3 ab = B - A, ac = C - A;
  const double c = ab.norm();
  if (c < 1e-15) return edge;
  const double cx = ac.dot(ab) / c;  // C in the frame A = (0, 0), B = (c, 0)
  const double cy2 = ac.squaredNorm() - cx * cx;
  if (cy2 <= 0) return edge;
  const double cy = std::sqrt(cy2);
  if (front == Front::kPlane) {
    // d(P) = dA + g . (P - A), |g| = 1, g . (B - A) = dB - dA; the ray from C back along -g
    // must cross AB between A and B.
    const double gx = (dB - dA) / c;
    if (std::abs(gx) >= 1) return edge;
    const double gy = std::sqrt(1 - gx * gx);
    const double x0 = cx - gx * cy / gy;
    if (x0 < 0 || x0 > c) return edge;
    return std::min(edge, dA + gx * cx + gy * cy);
  }
  const double sx = (dA * dA - dB * dB + c * c) / (2 * c);
  const double sy2 = dA * dA - sx * sx;
  if (sy2 < 0) return edge;
  const double sy = -std::sqrt(sy2);
  const double t = -sy / (cy - sy);
  const double x0 = sx + t * (cx - sx);
  if (x0 < 0 || x0 > c) return edge;
  return std::min(edge, std::hypot(cx - sx, cy - sy));
}

// Fast marching of the geodesic distance from `sources` (distance 0) over the mesh.
std::vector<double> GeodesicDistance(const TriangleMesh& m, const std::vector<std::vector<int>>& vertex_faces,
                                     const std::vector<int>& sources, Front front) {
  const int n = static_cast<int>(m.vertices.size());
  std::vector<double> d(n, kInf);
  std::vector<char> alive(n, 0);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (int s : sources) {
    d[s] = 0;
    heap.push({0, s});
  }
  while (!heap.empty()) {
    const auto [dv, v] = heap.top();
    heap.pop();
    if (alive[v] || dv > d[v]) continue;
    alive[v] = 1;
    for (int f : vertex_faces[v]) {
      const auto& F = m.faces[f];
      int o[2], k = 0;
      for (int i = 0; i < 3; ++i)
        if (F[i] != v) o[k++] = F[i];
      if (k != 2) continue;
      for (int r = 0; r < 2; ++r) {
        const int x = o[r], y = o[1 - r];
        if (alive[x]) continue;
        const double cand = alive[y] ? FrontUpdate(front, m.vertices[v], m.vertices[y], m.vertices[x], d[v], d[y])
                                     : d[v] + (m.vertices[x] - m.vertices[v]).norm();
        if (cand < d[x]) {
          d[x] = cand;
          heap.push({cand, x});
        }
      }
    }
  }
  return d;
}

// One connected level line: its points in the plane and on the surface, closed or ending on
// the boundary at both ends.
struct Piece {
  std::vector<Vec2> uv;
  std::vector<Vec3> p;
  bool closed = false;
  int level = 0;
  std::pair<int, int> front_edge{-1, -1}, back_edge{-1, -1};  // mesh edges of the ends (open pieces)
};

// Walks along the boundary loops between two points on boundary edges.
class BoundaryWalk {
 public:
  BoundaryWalk(const SurfaceMap& map, const std::vector<std::vector<int>>& loops) : map_(map), loops_(loops) {
    for (int l = 0; l < static_cast<int>(loops.size()); ++l) {
      const auto& L = loops[l];
      for (int i = 0; i < static_cast<int>(L.size()); ++i) {
        const int a = L[i], b = L[(i + 1) % L.size()];
        where_[{std::min(a, b), std::max(a, b)}] = {l, i};
      }
    }
  }
  /// The stations from `a` (on edge ea) to `b` (on edge eb) along the boundary, the shorter way
  /// round in the plane (both points excluded); false when the edges are not on one loop.
  bool Walk(std::pair<int, int> ea, const Vec2& a, std::pair<int, int> eb, const Vec2& b,
            std::vector<Vec2>* out, double* length) const {
    const auto ia = where_.find(ea), ib = where_.find(eb);
    if (ia == where_.end() || ib == where_.end() || ia->second.first != ib->second.first) return false;
    const auto& L = loops_[ia->second.first];
    const int n = static_cast<int>(L.size()), i = ia->second.second, j = ib->second.second;
    const auto& uv = map_.uv();
    std::vector<Vec2> fwd, bwd;
    for (int k = (i + 1) % n; i != j; k = (k + 1) % n) {  // a -> L[i+1] ... L[j] -> b
      fwd.push_back(uv[L[k]]);
      if (k == j) break;
    }
    for (int k = i; i != j; k = (k - 1 + n) % n) {  // a -> L[i] ... L[j+1] -> b
      bwd.push_back(uv[L[k]]);
      if (k == (j + 1) % n) break;
    }
    auto len = [&](const std::vector<Vec2>& v) {
      Vec2 p = a;
      double l = 0;
      for (const Vec2& q : v) {
        l += (q - p).norm();
        p = q;
      }
      return l + (b - p).norm();
    };
    const double lf = len(fwd), lb = len(bwd);
    *out = lf <= lb ? fwd : bwd;
    *length = std::min(lf, lb);
    return true;
  }

 private:
  const SurfaceMap& map_;
  const std::vector<std::vector<int>>& loops_;
  std::map<std::pair<int, int>, std::pair<int, int>> where_;
};

// The level lines {d = t} of a per-vertex field, by marching triangles, chained through the
// edges they cross.
std::vector<Piece> LevelLines(const SurfaceMap& map, const std::vector<double>& d, double t, int level) {
  const TriangleMesh& m = map.mesh();
  const auto& uv = map.uv();
  auto key = [](int a, int b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  std::map<std::pair<int, int>, std::vector<std::pair<int, std::pair<int, int>>>> links;  // edge -> (face, other edge)
  std::map<std::pair<int, int>, std::pair<Vec2, Vec3>> point;
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    const auto& F = m.faces[f];
    if (!std::isfinite(d[F[0]]) || !std::isfinite(d[F[1]]) || !std::isfinite(d[F[2]])) continue;
    std::pair<int, int> cut[2];
    int k = 0;
    for (int i = 0; i < 3; ++i) {
      const int a = F[i], b = F[(i + 1) % 3];
      if ((d[a] >= t) == (d[b] >= t)) continue;
      if (k < 2) cut[k] = key(a, b);
      ++k;
      const auto e = key(a, b);
      if (!point.count(e)) {
        const double s = (t - d[e.first]) / (d[e.second] - d[e.first]);
        point[e] = {uv[e.first] + s * (uv[e.second] - uv[e.first]),
                    m.vertices[e.first] + s * (m.vertices[e.second] - m.vertices[e.first])};
      }
    }
    if (k != 2) continue;
    links[cut[0]].push_back({f, cut[1]});
    links[cut[1]].push_back({f, cut[0]});
  }
  std::vector<Piece> out;
  std::map<std::pair<int, int>, char> used;
  auto walk = [&](std::pair<int, int> start) {
    Piece pc;
    pc.level = level;
    std::pair<int, int> e = start;
    int from_face = -1;
    for (;;) {
      used[e] = 1;
      pc.uv.push_back(point[e].first);
      pc.p.push_back(point[e].second);
      const auto& l = links[e];
      std::pair<int, int> next{-1, -1};
      int face = -1;
      for (const auto& [f, o] : l) {
        if (f == from_face) continue;
        next = o;
        face = f;
        break;
      }
      if (face < 0) break;
      if (next == start) {
        pc.closed = true;
        break;
      }
      if (used.count(next)) break;  // a non-manifold crossing: end the piece here
      from_face = face;
      e = next;
    }
    if (!pc.closed) {
      pc.front_edge = start;
      pc.back_edge = e;
    }
    if (pc.uv.size() >= 2) out.push_back(std::move(pc));
  };
  for (const auto& [e, l] : links)
    if (l.size() == 1 && !used.count(e)) walk(e);
  for (const auto& [e, l] : links)
    if (!used.count(e)) walk(e);
  return out;
}

// Boundary "sides": the boundary loops split at corners (turning by more than 35 degrees in
// the plane over a window of about w/2 either side); a loop without corners is one side.
std::vector<std::vector<int>> BoundarySides(const SurfaceMap& map, const std::vector<std::vector<int>>& loops,
                                            double window) {
  const auto& uv = map.uv();
  std::vector<std::vector<int>> sides;
  for (const auto& loop : loops) {
    const int n = static_cast<int>(loop.size());
    if (n < 3) continue;
    std::vector<double> s(n + 1, 0);
    for (int i = 0; i < n; ++i) s[i + 1] = s[i] + (uv[loop[(i + 1) % n]] - uv[loop[i]]).norm();
    const double total = s[n];
    if (total <= 0) continue;
    const double h = std::min(window, total / 8);
    auto at = [&](double arc) {  // point at arc length `arc` (mod total)
      arc = std::fmod(std::fmod(arc, total) + total, total);
      const int i = static_cast<int>(std::upper_bound(s.begin(), s.end(), arc) - s.begin()) - 1;
      const int j = std::min(i, n - 1);
      const double len = s[j + 1] - s[j];
      const double f = len > 0 ? (arc - s[j]) / len : 0;
      return Vec2(uv[loop[j]] + f * (uv[loop[(j + 1) % n]] - uv[loop[j]]));
    };
    std::vector<double> turn(n, 0);
    for (int i = 0; i < n; ++i) {
      const Vec2 a = uv[loop[i]] - at(s[i] - h), b = at(s[i] + h) - uv[loop[i]];
      if (a.norm() < 1e-15 || b.norm() < 1e-15) continue;
      turn[i] = std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b)));
    }
    std::vector<int> corners;
    for (int i = 0; i < n; ++i) {
      if (turn[i] < 35 * kPi / 180) continue;
      bool peak = true;  // the largest turn within the window
      for (int j = 1; j < n && peak; ++j) {
        const int q = (i + j) % n, r = (i - j + n) % n;
        const bool in_q = std::fmod(s[q] - s[i] + total, total) <= h, in_r = std::fmod(s[i] - s[r] + total, total) <= h;
        if (!in_q && !in_r) break;
        if ((in_q && (turn[q] > turn[i] || (turn[q] == turn[i] && q < i))) ||
            (in_r && (turn[r] > turn[i] || (turn[r] == turn[i] && r < i))))
          peak = false;
      }
      if (peak) corners.push_back(i);
    }
    if (corners.size() < 2) {
      sides.push_back(loop);
      continue;
    }
    for (std::size_t c = 0; c < corners.size(); ++c) {
      std::vector<int> side;
      const int a = corners[c], b = corners[(c + 1) % corners.size()];
      for (int i = a;; i = (i + 1) % n) {
        side.push_back(loop[i]);
        if (i == b) break;
      }
      sides.push_back(std::move(side));
    }
  }
  return sides;
}

double SideLength(const TriangleMesh& m, const std::vector<int>& side) {
  double l = 0;
  for (std::size_t i = 1; i < side.size(); ++i) l += (m.vertices[side[i]] - m.vertices[side[i - 1]]).norm();
  return l;
}

// Lanes at the levels of `d` spaced at most `s3` apart (the first s3/2 from the source, the last
// s3/2 below the largest distance), ordered greedily (nearest end next), joined inside the
// plane's boundary and mapped to the surface.
Built PlanFromField(const SurfaceMap& map, const Router& router, const BoundaryWalk& walk,
                    const std::vector<double>& d, double s3, const SweepOptions& o, double sigma_max) {
  double dmax = 0;
  for (double x : d)
    if (std::isfinite(x)) dmax = std::max(dmax, x);
  // The field is first-order accurate (fast marching over the mesh's triangles; exact from a
  // line only on flat triangles) and the lanes are chords of the true level lines: a margin of
  // kLaneMargin keeps the points midway between two lanes and along the source and the far rim
  // within w/2. (4 % while a side's distance was marched with the point front, which drifted;
  // what the margin misses, FillGaps finds and the measure judges.)
  const double s = s3 * (1 - kLaneMargin), e = s / 2;
  std::vector<double> levels;
  if (dmax <= 2 * e) {
    levels.push_back(dmax / 2);
  } else {
    const int n = static_cast<int>(std::ceil((dmax - 2 * e) / s - 1e-9)) + 1;
    for (int k = 0; k < n; ++k) levels.push_back(e + (n > 1 ? (dmax - 2 * e) * k / (n - 1) : 0.0));
  }
  std::vector<Piece> pieces;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    auto l = LevelLines(map, d, levels[k], static_cast<int>(k));
    for (auto& pc : l) pieces.push_back(std::move(pc));
  }
  Built out;
  if (pieces.empty()) return out;
  // Order: greedy (from the current point to the nearest end, or the nearest point of a closed
  // piece), then 2-opt on the sequence (a reversed stretch runs each of its pieces backwards);
  // distances in the plane, where the routes run.
  struct Visit {
    std::size_t piece;
    bool rev;
    int at;  // closed pieces: the point entered and left at
  };
  auto entry_of = [&](const Visit& v) {
    const Piece& pc = pieces[v.piece];
    return pc.closed ? pc.uv[v.at] : v.rev ? pc.uv.back() : pc.uv.front();
  };
  auto exit_of = [&](const Visit& v) {
    const Piece& pc = pieces[v.piece];
    return pc.closed ? pc.uv[v.at] : v.rev ? pc.uv.front() : pc.uv.back();
  };
  std::vector<Visit> order;
  {
    std::vector<char> done(pieces.size(), 0);
    std::size_t first = 0;  // the first level's longest piece
    double best_len = -1;
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      if (pieces[i].level != 0) continue;
      double l = 0;
      for (std::size_t k = 1; k < pieces[i].p.size(); ++k) l += (pieces[i].p[k] - pieces[i].p[k - 1]).norm();
      if (l > best_len) {
        best_len = l;
        first = i;
      }
    }
    Vec2 here = pieces[first].uv.front();
    for (std::size_t step = 0; step < pieces.size(); ++step) {
      double bd = kInf;
      Visit best{0, false, 0};
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        if (done[i] || (step == 0 && i != first)) continue;
        const Piece& pc = pieces[i];
        if (pc.closed) {
          for (std::size_t k = 0; k < pc.uv.size(); ++k) {
            const double dd = (pc.uv[k] - here).squaredNorm();
            if (dd < bd) {
              bd = dd;
              best = {i, false, static_cast<int>(k)};
            }
          }
        } else {
          for (bool rev : {false, true}) {
            const double dd = ((rev ? pc.uv.back() : pc.uv.front()) - here).squaredNorm();
            if (dd < bd) {
              bd = dd;
              best = {i, rev, 0};
            }
          }
        }
      }
      done[best.piece] = 1;
      order.push_back(best);
      here = exit_of(best);
    }
    const int n = static_cast<int>(order.size());
    for (int pass = 0; pass < 50; ++pass) {
      bool improved = false;
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
          // reverse order[i..j]: the joins (i-1, i) and (j, j+1) change
          double before = 0, after = 0;
          if (i > 0) {
            before += (entry_of(order[i]) - exit_of(order[i - 1])).norm();
            after += (exit_of(order[j]) - exit_of(order[i - 1])).norm();
          }
          if (j + 1 < n) {
            before += (entry_of(order[j + 1]) - exit_of(order[j])).norm();
            after += (entry_of(order[j + 1]) - entry_of(order[i])).norm();
          }
          if (after < before - 1e-9) {
            std::reverse(order.begin() + i, order.begin() + j + 1);
            for (int k = i; k <= j; ++k) order[k].rev = !order[k].rev;
            improved = true;
          }
        }
      }
      if (!improved) break;
    }
  }
  std::vector<PathStation> pts;
  int prev_level = -10;
  std::pair<int, int> here_edge{-1, -1};  // the boundary edge the path is on, if any
  for (const Visit& visit : order) {
    const std::size_t bi = visit.piece;
    const bool brev = visit.rev;
    const int bk = visit.at;
    const Piece& pc = pieces[bi];
    std::vector<Vec2> lane;
    if (pc.closed) {
      const int n = static_cast<int>(pc.uv.size());
      for (int k = 0; k <= n; ++k)  // backwards after a 2-opt reversal
        lane.push_back(pc.uv[brev ? ((bk - k) % n + n) % n : (bk + k) % n]);
    } else {
      lane = pc.uv;
      if (brev) std::reverse(lane.begin(), lane.end());
      // Ends lie on the boundary: a hair inside so that the routes can start there.
      const double nudge = 1e-4 * o.width_m / std::max(sigma_max, 1e-9);
      for (int e : {0, static_cast<int>(lane.size()) - 1}) {
        const int nb = e == 0 ? 1 : e - 1;
        const Vec2 dir = lane[nb] - lane[e];
        if (dir.norm() > 2 * nudge) lane[e] += nudge * dir.normalized();
      }
    }
    const int lane_id = static_cast<int>(out.lanes2d.size());
    const std::pair<int, int> entry = pc.closed ? std::make_pair(-1, -1) : brev ? pc.back_edge : pc.front_edge;
    if (pts.empty()) {
      pts.push_back({lane.front(), lane_id, true});
    } else {
      // Straight when it stays inside; between two lane ends on one boundary loop along the
      // boundary (a chord of a concave boundary leaves the polygon by a hair, and the router's
      // simplified boundary would go round a corner); else the router.
      const Vec2 a = pts.back().uv, b = lane.front();
      std::vector<Vec2> along;
      double along_len = 0;
      if (!geometry::SegmentInside(map.boundary(), a, b) && here_edge.first >= 0 && entry.first >= 0 &&
          walk.Walk(here_edge, a, entry, b, &along, &along_len) && along_len <= 3 * (b - a).norm() + 1e-12) {
        for (const Vec2& q : along) pts.push_back({q, -1, true});
        pts.push_back({b, lane_id, true});
      } else {
        const auto route = router.Route(a, b);
        for (std::size_t i = 1; i < route.size(); ++i) pts.push_back({route[i], -1, true});
        pts.back().lane = lane_id;
      }
    }
    for (std::size_t i = 1; i < lane.size(); ++i) pts.push_back({lane[i], lane_id, i + 1 == lane.size()});
    if (lane_id > 0 && std::abs(pc.level - prev_level) == 1) out.adjacent.push_back({lane_id - 1, lane_id});
    prev_level = pc.level;
    here_edge = pc.closed ? std::make_pair(-1, -1) : brev ? pc.front_edge : pc.back_edge;
    out.lanes2d.push_back(std::move(lane));
  }
  {
    double lane_len = 0;
    for (const auto& l : out.lanes2d)
      for (std::size_t i = 1; i < l.size(); ++i) lane_len += (l[i] - l[i - 1]).norm();
    log::Debug("geodesic lanes: {} levels up to {:.3f} m, {} pieces, {:.3f} m of lanes in the plane", levels.size(), dmax,
               pieces.size(), lane_len);
  }
  std::vector<std::vector<Vec2>> lanes2d = std::move(out.lanes2d);
  std::vector<std::pair<int, int>> adjacent = std::move(out.adjacent);
  return internal::FinishPath(map, pts, std::move(lanes2d), std::move(adjacent), o, sigma_max);
}

// Spots the lanes miss (where a level line bends round the end of its source side, or meets
// the boundary at a slant) get a short out-and-back spur from the nearest waypoint: the
// uncovered samples of the measure, farthest from the path first, each spur covering those
// within w/2 of it; measured again after each round (at most 3). Returns the final coverage.
// The chart's point closest to a 3D point: the nearest triangle's closest point, with that
// triangle's normal and its barycentric coordinates carried to the plane.
PathPoint ClosestOnChart(const SurfaceMap& map, const Vec3& q) {
  const TriangleMesh& m = map.mesh();
  double best = kInf;
  PathPoint out;
  out.lane = -1;
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    const auto& F = m.faces[f];
    const Vec3 &a = m.vertices[F[0]], &b = m.vertices[F[1]], &c = m.vertices[F[2]];
    const Vec3 p = geometry::ClosestPointOnTriangle(q, a, b, c);
    const double d = (p - q).squaredNorm();
    if (d >= best) continue;
    const Vec3 n = (b - a).cross(c - a);
    const double nn = n.squaredNorm();
    if (nn <= 0) continue;
    best = d;
    const double wa = (c - b).cross(p - b).dot(n) / nn, wb = (a - c).cross(p - c).dot(n) / nn;
    out.p = p;
    out.n = map.FaceNormal(f);
    out.uv = wa * map.uv()[F[0]] + wb * map.uv()[F[1]] + (1 - wa - wb) * map.uv()[F[2]];
  }
  return out;
}

double FillGaps(const SurfaceMap& map, const MeasureOptions& mo, const SweepOptions& o, SweepVariant* v) {
  const TriangleMesh& surface = map.mesh();
  MeasureOptions m = mo;
  m.keep_uncovered = 2000;
  CoverageReport rep = MeasureCoverage(surface, Positions(v->points), m);
  const double len0 = PathLength(v->points);
  const double cov0 = rep.coverage;
  const std::size_t unc0 = rep.uncovered.size();
  const double r = o.width_m / 2;
  const double step = o.max_step_fraction * o.width_m;
  for (int round = 0; round < 3 && !rep.uncovered.empty(); ++round) {
    // Per uncovered sample its nearest waypoint and distance.
    struct Gap {
      Vec3 q;
      int at;
      double dist;
    };
    std::vector<Gap> gaps;
    for (const Vec3& q : rep.uncovered) {
      int best = 0;
      double bd = kInf;
      for (int i = 0; i < static_cast<int>(v->points.size()); ++i) {
        const double d = (v->points[i].p - q).squaredNorm();
        if (d < bd) {
          bd = d;
          best = i;
        }
      }
      if (std::sqrt(bd) <= 2 * o.width_m) gaps.push_back({q, best, std::sqrt(bd)});  // a spur, not a transit
    }
    std::sort(gaps.begin(), gaps.end(), [](const Gap& a, const Gap& b) { return a.dist > b.dist; });
    std::vector<char> covered(gaps.size(), 0);
    std::map<int, std::vector<Vec3>> spurs;  // waypoint -> spur tips
    int made = 0;
    for (std::size_t g = 0; g < gaps.size() && made < kMaxSpursPerRound; ++g) {
      if (covered[g]) continue;
      ++made;
      const Vec3 a = v->points[gaps[g].at].p, tip = gaps[g].q;
      spurs[gaps[g].at].push_back(tip);
      for (std::size_t h = g; h < gaps.size(); ++h) {  // samples within r of the segment a -> tip
        const Vec3 ab = tip - a;
        const double t = std::clamp(ab.squaredNorm() > 0 ? (gaps[h].q - a).dot(ab) / ab.squaredNorm() : 0.0, 0.0, 1.0);
        if ((a + t * ab - gaps[h].q).norm() <= r) covered[h] = 1;
      }
    }
    if (spurs.empty()) break;
    std::vector<PathPoint> out;
    out.reserve(v->points.size() + 16 * spurs.size());
    for (int i = 0; i < static_cast<int>(v->points.size()); ++i) {
      out.push_back(v->points[i]);
      const auto it = spurs.find(i);
      if (it == spurs.end()) continue;
      const PathPoint base = v->points[i];
      for (const Vec3& tip : it->second) {
        // Out and back on the surface: the chord (<= 2 w long) at steps, each point moved to
        // its closest point of the chart (the plane map can fold on noisy charts; the chart
        // cannot).
        // A spur whose points jump (the chord crosses a slot or a fold of the chart and snaps to
        // its other side) is not made.
        const int n = std::max(1, static_cast<int>(std::ceil((tip - base.p).norm() / (0.5 * step))));
        std::vector<PathPoint> spur;
        bool jumps = false;
        for (int k = 1; k <= n && !jumps; ++k) {
          const double t = static_cast<double>(k) / n;
          const Vec3 on_chord = base.p + t * (tip - base.p);
          spur.push_back(ClosestOnChart(map, on_chord));
          if (spur.back().n.dot(base.n) < 0) spur.back().n = -spur.back().n;  // a face seen from behind
          const Vec3& prev = k == 1 ? base.p : spur[spur.size() - 2].p;
          jumps = (spur.back().p - prev).norm() > step || (spur.back().p - on_chord).norm() > r;
        }
        if (jumps) continue;
        for (const PathPoint& p : spur) out.push_back(p);
        for (std::size_t k = spur.size() - 1; k-- > 0;) out.push_back(spur[k]);
        out.push_back(base);
      }
    }
    v->points = std::move(out);
    rep = MeasureCoverage(surface, Positions(v->points), m);
  }
  v->length_m = PathLength(v->points);
  log::Debug("fill gaps: {:.3f} m at {:.4f} % ({} uncovered samples) -> {:.3f} m at {:.4f} %", len0, 100 * cov0, unc0, v->length_m, 100 * rep.coverage);
  return rep.coverage;
}

}  // namespace

MeasureOptions ChartCheckOptions(double width_m) {
  MeasureOptions mo;
  mo.width_m = width_m;
  mo.samples_per_m2 = 1e5;
  mo.min_samples = 4000;
  mo.max_samples = 200000;
  mo.keep_uncovered = 0;
  return mo;
}

std::vector<Vec3> Positions(const std::vector<PathPoint>& points) {
  std::vector<Vec3> p;
  p.reserve(points.size());
  for (const auto& q : points) p.push_back(q.p);
  return p;
}

double PathLength(const std::vector<PathPoint>& points) {
  double l = 0;
  for (std::size_t i = 1; i < points.size(); ++i) l += (points[i].p - points[i - 1].p).norm();
  return l;
}

double ChartCoverage(const SurfaceMap& map, const SweepVariant& v, double width_m) {
  return MeasureCoverage(map.mesh(), Positions(v.points), ChartCheckOptions(width_m)).coverage;
}

SweepPlan PlanGeodesicSweep(const SurfaceMap& map, const SweepOptions& o, double min_coverage) {
  return *PlanGeodesicSweepIfShorter(map, o, std::numeric_limits<double>::infinity(),
                                     [min_coverage] { return min_coverage; });
}

std::optional<SweepPlan> PlanGeodesicSweepIfShorter(const SurfaceMap& map, const SweepOptions& o,
                                                    double max_length_m,
                                                    const std::function<double()>& min_coverage_fn) {
  const auto problems = o.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "coverage options: {}", fmt::join(problems, "; "));
  const TriangleMesh& m = map.mesh();
  SWEEP_THROW_UNLESS(!m.faces.empty() && map.boundary().outer.size() >= 3,
                     "coverage: the flattened surface has no boundary polygon");
  double sigma_max = 0;
  for (const auto& s : map.stretch())
    if (std::isfinite(s.sigma_max)) sigma_max = std::max(sigma_max, s.sigma_max);
  sigma_max = std::min(sigma_max, 20.0);
  const double s3 = o.width_m * (1 - o.overlap) * (1 - o.spacing_safety);
  const Router router(map.boundary(), o.width_m / 20 / std::max(sigma_max, 1e-9), 1e-4 * o.width_m);

  std::vector<std::vector<int>> vertex_faces(m.vertices.size());
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f)
    for (int v : m.faces[f]) vertex_faces[v].push_back(f);
  const auto loops = geometry::BoundaryLoops(m);
  const BoundaryWalk walk(map, loops);
  // Sources: the longest boundary sides (lanes parallel to a side, bending around holes) and
  // the whole boundary (lanes parallel to the rim, inwards).
  auto sides = BoundarySides(map, loops, o.width_m / 2);
  std::stable_sort(sides.begin(), sides.end(), [&](const auto& a, const auto& b) {
    return SideLength(m, a) > SideLength(m, b);
  });
  struct Source {
    std::string name;
    std::vector<int> vertices;
    Front front = Front::kPlane;  // a side or the rim is a line; a tip is a point
  };
  std::vector<Source> sources;
  for (std::size_t i = 0; i < sides.size() && sources.size() < 3; ++i) {
    if (SideLength(m, sides[i]) < 2 * o.width_m) break;
    sources.push_back({fmt::format("geodesic-side{}", i), sides[i]});
  }
  {
    Source all{"geodesic-rim", {}};
    for (const auto& l : loops) all.vertices.insert(all.vertices.end(), l.begin(), l.end());
    if (!all.vertices.empty()) sources.push_back(std::move(all));
  }
  // The ends of a slit (a closed surface cut open along a seam): boundary vertices whose faces
  // go (almost) all the way round them. From such a point the level lines are rings round it,
  // each from one side of the seam to the other (a capsule is covered ring by ring, cap to cap).
  if (o.rings) {
    const std::vector<double> angle = geometry::VertexAngleSums(m);
    std::vector<std::pair<double, int>> tips;
    for (const auto& l : loops)
      for (int v : l)
        if (angle[v] > 1.75 * kPi) tips.push_back({angle[v], v});
    std::sort(tips.begin(), tips.end(), std::greater<>());
    for (std::size_t i = 0; i < tips.size() && i < 2; ++i)
      sources.push_back({fmt::format("geodesic-tip{}", i), {tips[i].second}, Front::kPoint});
  }
  // On a ragged outline (more than kRaggedSides sides over all its loops: a scanned chart's
  // boundary, or a chart with holes) a side or the rim is marched with the point front too. The plane front is the right model for a smooth
  // side (6 % shorter on a steep dome, where the point front's drift needs spurs); on a ragged
  // outline each notch is a point the front bends round, and the point front's lanes are often
  // the shorter (TUM fr1_rpy objects: 2-5 % shorter paths). The measure below judges.
  const bool ragged = static_cast<int>(sides.size()) > kRaggedSides;
  for (std::size_t i = 0, n = ragged ? sources.size() : 0; i < n; ++i) {
    if (sources[i].front != Front::kPlane) continue;
    Source twin = sources[i];
    twin.name += "-point-front";
    twin.front = Front::kPoint;
    sources.push_back(std::move(twin));
  }
  // Each source's lanes; when even the shortest is no shorter than max_length_m, no plan (the
  // gaps filled below only lengthen a path, so none could be kept) and nothing is measured.
  std::vector<Built> lanes;
  double shortest = std::numeric_limits<double>::infinity();
  for (const Source& src : sources) {
    const std::vector<double> d = GeodesicDistance(m, vertex_faces, src.vertices, src.front);
    Built b = PlanFromField(map, router, walk, d, s3, o, sigma_max);
    if (b.variant.points.size() < 2) continue;
    b.variant.name = src.name;
    shortest = std::min(shortest, b.variant.length_m);
    lanes.push_back(std::move(b));
  }
  if (!lanes.empty() && shortest >= max_length_m) {
    log::Debug("geodesic sweep: the shortest lanes ({:.3f} m) are no shorter than {:.3f} m", shortest, max_length_m);
    return std::nullopt;
  }
  // Each source's plan, measured on the chart (~3 mm samples); those below min_coverage dropped.
  const double min_coverage = min_coverage_fn();
  const MeasureOptions mo = ChartCheckOptions(o.width_m);
  // Shortest lanes first. Filling gaps only lengthens a plan, so once max_variants plans are
  // kept, lanes no shorter than the longest of the best max_variants cannot be among them and
  // are not measured (the plan is the one measuring all of them would give).
  std::stable_sort(lanes.begin(), lanes.end(),
                   [](const Built& a, const Built& b) { return a.variant.length_m < b.variant.length_m; });
  std::vector<Built> built;
  std::vector<double> kept_lengths;  // sorted
  std::string refused;
  for (Built& b : lanes) {
    if (static_cast<int>(kept_lengths.size()) >= o.max_variants &&
        b.variant.length_m >= kept_lengths[o.max_variants - 1]) {
      log::Debug("geodesic sweep candidate {}: lanes alone {:.3f} m, not measured", b.variant.name, b.variant.length_m);
      continue;
    }
    const double c = FillGaps(map, mo, o, &b.variant);
    log::Debug("geodesic sweep candidate {}: {} lanes, length {:.3f} m, coverage {:.3f} %", b.variant.name,
               b.lanes2d.size(), b.variant.length_m, 100 * c);
    if (c < min_coverage) {
      refused += fmt::format("{}{} covers {:.2f} %", refused.empty() ? "" : ", ", b.variant.name, 100 * c);
      continue;
    }
    kept_lengths.insert(std::upper_bound(kept_lengths.begin(), kept_lengths.end(), b.variant.length_m),
                        b.variant.length_m);
    built.push_back(std::move(b));
  }
  SWEEP_THROW_UNLESS(!built.empty(), "coverage: no geodesic lanes cover {:.2f} % of the chart ({})", 100 * min_coverage,
                     refused.empty() ? "no lanes" : refused);
  std::stable_sort(built.begin(), built.end(),
                   [](const Built& a, const Built& b) { return a.variant.length_m < b.variant.length_m; });
  SweepPlan plan;
  for (const Built& b : built) {
    if (static_cast<int>(plan.variants.size()) >= o.max_variants) break;
    plan.variants.push_back(b.variant);
  }
  plan.lanes3d = built[0].lanes3d;
  plan.lanes2d = built[0].lanes2d;
  plan.adjacent_lanes = built[0].adjacent;
  plan.cells = 1;
  plan.lanes = static_cast<int>(built[0].lanes2d.size());
  plan.lane_spacing_3d_m = s3;
  return plan;
}

}  // namespace sweep::coverage
