// Boustrophedon coverage of a flattened polygon with holes (see coverage.h for references).

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <queue>

#include "sweep/core/check.h"
#include "sweep/core/graph.h"
#include "sweep/core/log.h"
#include "sweep/coverage/coverage.h"
#include "sweep/geometry/polygon.h"
#include "sweep_internal.h"

namespace sweep::coverage {

namespace internal {

// Douglas-Peucker on a closed ring.
std::vector<Vec2> Simplify(const std::vector<Vec2>& ring, double tol) {
  if (ring.size() <= 8) return ring;
  std::vector<char> keep(ring.size() + 1, 0);
  std::vector<Vec2> r = ring;
  r.push_back(ring.front());
  std::vector<std::pair<int, int>> stack{{0, static_cast<int>(r.size()) - 1}};
  keep[0] = keep[r.size() - 1] = 1;
  // also keep the point farthest from the first to split the closed ring
  int far = 0;
  for (int i = 1; i + 1 < static_cast<int>(r.size()); ++i) {
    if ((r[i] - r[0]).squaredNorm() > (r[far] - r[0]).squaredNorm()) far = i;
  }
  keep[far] = 1;
  stack = {{0, far}, {far, static_cast<int>(r.size()) - 1}};
  while (!stack.empty()) {
    auto [a, b] = stack.back();
    stack.pop_back();
    double best = -1;
    int idx = -1;
    const Vec2 ab = r[b] - r[a];
    for (int i = a + 1; i < b; ++i) {
      const Vec2 ap = r[i] - r[a];
      const double d = ab.norm() > 0 ? std::abs(ab.x() * ap.y() - ab.y() * ap.x()) / ab.norm() : ap.norm();
      if (d > best) {
        best = d;
        idx = i;
      }
    }
    if (idx >= 0 && best > tol) {
      keep[idx] = 1;
      stack.push_back({a, idx});
      stack.push_back({idx, b});
    }
  }
  std::vector<Vec2> out;
  for (std::size_t i = 0; i + 1 < r.size(); ++i) {
    if (keep[i]) out.push_back(r[i]);
  }
  return out.size() >= 3 ? out : ring;
}

}  // namespace internal

namespace {

using internal::PathStation;
using internal::Router;

constexpr double kPi = 3.14159265358979323846;
using geometry::Polygon2;
using geometry::SurfaceMap;

Vec2 Rot(const Vec2& p, double c, double s) { return {c * p.x() + s * p.y(), -s * p.x() + c * p.y()}; }     // into sweep frame
Vec2 Unrot(const Vec2& p, double c, double s) { return {c * p.x() - s * p.y(), s * p.x() + c * p.y()}; }   // back


// Intervals of the horizontal line y = y0 inside the (rotated) polygon, sorted.
std::vector<std::pair<double, double>> LineIntervals(const Polygon2& p, double y0) {
  std::vector<double> xs;
  auto scan = [&](const std::vector<Vec2>& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      const Vec2& a = r[i];
      const Vec2& b = r[(i + 1) % r.size()];
      if ((a.y() <= y0) != (b.y() <= y0)) xs.push_back(a.x() + (y0 - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    }
  };
  scan(p.outer);
  for (const auto& h : p.holes) scan(h);
  std::sort(xs.begin(), xs.end());
  // A line through a hole's vertex that only touches the hole crosses it twice at one x: the
  // intervals on either side are one (apart, the touch would be a cell of zero width).
  const double eps = xs.empty() ? 0 : 1e-9 * std::max(1.0, xs.back() - xs.front());
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i + 1 < xs.size(); i += 2) {
    if (!(xs[i + 1] > xs[i])) continue;
    if (!out.empty() && xs[i] - out.back().second <= eps) {
      out.back().second = xs[i + 1];
    } else {
      out.push_back({xs[i], xs[i + 1]});
    }
  }
  return out;
}

struct Interval {
  double xa, xb;  // on the lane's centre line
  double ea, eb;  // extended to the boundary within the lane's band
  int cell = -1;
  double detour = 0;         // bridged holes: the routes around them minus the straight gaps
  std::vector<double> gaps;  // bridged holes: where the centre line leaves and meets the polygon again
};

struct Cell {
  std::vector<std::pair<int, int>> lanes;  // (lane index, interval index), bottom to top
};

// One cell traversal variant: v & 1 -> top to bottom, v & 2 -> first lane right to left.
struct CellVariant {
  Vec2 start, end;  // sweep frame
  double length = 0;
};

struct Candidate {
  double direction = 0;
  std::vector<std::pair<int, int>> order;  // (cell, variant)
  double cost = 0;
};

struct DirectionPlan {
  double theta = 0, c = 1, s = 0;
  Polygon2 rot;  // polygon in the sweep frame
  std::vector<double> lane_y;
  std::vector<std::vector<Interval>> lanes;
  std::vector<Cell> cells;
  std::vector<std::array<CellVariant, 4>> variants;
  bool round_holes = false;  // lanes go round small holes (BridgeHoles)
};

// Lane positions along the sweep frame's y so that neighbouring lanes are at most `s3` apart
// on the surface: y -> t(y) = integral of the band-wise max cross stretch.
std::vector<double> PlaceLanes(const SurfaceMap& map, const DirectionPlan& d, double s3, double ymin, double ymax,
                               bool correct) {
  const double H = ymax - ymin;
  const int nb = std::clamp(static_cast<int>(std::ceil(H / (s3 / 8))), 16, 20000);
  const double hb = H / nb;
  std::vector<double> smax(nb, 0.0);
  const Vec2 dperp_uv = Unrot(Vec2(0, 1), d.c, d.s);
  const auto& faces = map.mesh().faces;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int v : faces[f]) {
      const double y = Rot(map.uv()[v], d.c, d.s).y();
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    const double st = correct ? map.CrossStretch(f, dperp_uv) : 1.0;
    if (!std::isfinite(st)) continue;  // degenerate in the plane: carries no area
    const int b0 = std::clamp(static_cast<int>((lo - ymin) / hb), 0, nb - 1);
    const int b1 = std::clamp(static_cast<int>((hi - ymin) / hb), 0, nb - 1);
    for (int b = b0; b <= b1; ++b) smax[b] = std::max(smax[b], st);
  }
  for (auto& v : smax) {
    if (v <= 0) v = 1;
  }
  std::vector<double> t(nb + 1, 0.0);
  for (int b = 0; b < nb; ++b) t[b + 1] = t[b] + smax[b] * hb;
  const double T = t[nb];
  const int n = std::max(1, static_cast<int>(std::ceil(T / s3 - 1e-6)));
  std::vector<double> ys;
  for (int k = 0; k < n; ++k) {
    const double tk = T * (k + 0.5) / n;
    const int b = std::clamp(static_cast<int>(std::upper_bound(t.begin(), t.end(), tk) - t.begin()) - 1, 0, nb - 1);
    ys.push_back(ymin + hb * b + (tk - t[b]) / smax[b]);
  }
  return ys;
}

// A lane interrupted by a small hole can go round it instead of ending there: the cells on
// either side of the hole become one, which saves the transit between them (with an even
// number of lanes beside the hole, a boustrophedon of each cell ends on the side it began).
// A gap is bridged when it lies in a hole, is at most kBridgeGap lane spacings wide (in the
// plane, where the lanes are placed) and the way round adds at most as much again (or one
// spacing, for a tooth of a jagged hole); the detour counts in the cell's length. Returns the
// number of gaps bridged.
constexpr double kBridgeGap = 4;
constexpr int kMaxBridgeRoutes = 256;

int BridgeHoles(DirectionPlan& d, const Polygon2& poly, const Router& router) {
  int routes = 0, bridges = 0;
  const std::size_t nl = d.lanes.size();
  for (std::size_t k = 0; k < nl; ++k) {
    auto& ivs = d.lanes[k];
    const double y = d.lane_y[k];
    // the lanes' spacing here, in the plane
    const double sp = nl < 2 ? std::numeric_limits<double>::infinity()
                             : (k + 1 < nl ? d.lane_y[k + 1] - y : y - d.lane_y[k - 1]);
    for (std::size_t j = 0; j + 1 < ivs.size();) {
      const double gap = ivs[j + 1].xa - ivs[j].xb;
      bool bridged = false;
      if (gap > 0 && gap <= kBridgeGap * sp && routes < kMaxBridgeRoutes) {
        const Vec2 mid = Unrot(Vec2(0.5 * (ivs[j].xb + ivs[j + 1].xa), y), d.c, d.s);
        const bool in_hole = std::any_of(poly.holes.begin(), poly.holes.end(),
                                         [&](const std::vector<Vec2>& h) { return geometry::InsideRing(h, mid); });
        if (in_hole) {
          ++routes;
          const Vec2 a = Unrot(Vec2(ivs[j].xb, y), d.c, d.s), b = Unrot(Vec2(ivs[j + 1].xa, y), d.c, d.s);
          // A notch narrower than the boundary's tolerance is crossed straight.
          const bool straight = geometry::SegmentInside(poly, a, b);
          const auto route = straight ? std::vector<Vec2>{a, b} : router.Route(a, b);
          double len = 0;
          for (std::size_t i = 1; i < route.size(); ++i) len += (route[i] - route[i - 1]).norm();
          if ((straight || route.size() > 2) && len - gap <= std::max(gap, sp)) {
            ivs[j].gaps.insert(ivs[j].gaps.end(), {ivs[j].xb, ivs[j + 1].xa});
            ivs[j].gaps.insert(ivs[j].gaps.end(), ivs[j + 1].gaps.begin(), ivs[j + 1].gaps.end());
            ivs[j].xb = ivs[j + 1].xb;
            ivs[j].eb = ivs[j + 1].eb;
            ivs[j].detour += ivs[j + 1].detour + (len - gap);
            ivs.erase(ivs.begin() + static_cast<std::ptrdiff_t>(j) + 1);
            bridged = true;
            ++bridges;
          }
        }
      }
      if (!bridged) ++j;
    }
  }
  return bridges;
}

// The lanes of one sweep direction: their positions and intervals, each extended to the
// polygon's extent within its band (no cells yet).
DirectionPlan BuildLanes(const SurfaceMap& map, const Polygon2& poly, double theta, double s3, bool correct) {
  DirectionPlan d;
  d.theta = theta;
  d.c = std::cos(theta);
  d.s = std::sin(theta);
  for (const auto& p : poly.outer) d.rot.outer.push_back(Rot(p, d.c, d.s));
  for (const auto& h : poly.holes) {
    d.rot.holes.emplace_back();
    for (const auto& p : h) d.rot.holes.back().push_back(Rot(p, d.c, d.s));
  }
  double ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
  for (const auto& p : d.rot.outer) {
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  d.lane_y = PlaceLanes(map, d, s3, ymin, ymax, correct);
  const int nl = static_cast<int>(d.lane_y.size());
  d.lanes.resize(nl);
  for (int k = 0; k < nl; ++k) {
    const double y = d.lane_y[k];
    const double below = k > 0 ? 0.5 * (y - d.lane_y[k - 1]) : y - ymin;
    const double above = k + 1 < nl ? 0.5 * (d.lane_y[k + 1] - y) : ymax - y;
    const double reach = 2 * std::max(below, above);
    for (auto [xa, xb] : LineIntervals(d.rot, y)) d.lanes[k].push_back({xa, xb, xa, xb, -1});
    // Extend each interval to the polygon's extent within the lane's band (sub-lines).
    for (double f : {-1.0, -0.75, -0.5, -0.25, 0.25, 0.5, 0.75, 1.0}) {
      const double ys = f < 0 ? y + f * below * 0.999 : y + f * above * 0.999;
      for (auto [sa, sb] : LineIntervals(d.rot, ys)) {
        for (auto& iv : d.lanes[k]) {
          if (sb < iv.xa || sa > iv.xb) continue;
          iv.ea = std::min(iv.ea, std::max(sa, iv.xa - reach));
          iv.eb = std::max(iv.eb, std::min(sb, iv.xb + reach));
        }
      }
    }
  }
  return d;
}

// Cells of the lanes (an interval continues its neighbour's cell when they overlap one to
// one) and each cell's four traversals.
void FormCells(DirectionPlan& d) {
  const int nl = static_cast<int>(d.lanes.size());
  auto overlaps = [](const Interval& a, const Interval& b) { return a.xa <= b.xb && b.xa <= a.xb; };
  for (int k = 0; k < nl; ++k) {
    for (int j = 0; j < static_cast<int>(d.lanes[k].size()); ++j) {
      Interval& iv = d.lanes[k][j];
      int prev = -1, nprev = 0;
      if (k > 0) {
        for (int i = 0; i < static_cast<int>(d.lanes[k - 1].size()); ++i) {
          if (overlaps(d.lanes[k - 1][i], iv)) {
            prev = i;
            ++nprev;
          }
        }
      }
      bool cont = false;
      if (nprev == 1) {
        int nnext = 0;
        for (const auto& other : d.lanes[k]) nnext += overlaps(d.lanes[k - 1][prev], other) ? 1 : 0;
        cont = nnext == 1;
      }
      if (cont) {
        iv.cell = d.lanes[k - 1][prev].cell;
      } else {
        iv.cell = static_cast<int>(d.cells.size());
        d.cells.emplace_back();
      }
      d.cells[iv.cell].lanes.push_back({k, j});
    }
  }
  // Cell variants.
  d.variants.resize(d.cells.size());
  for (std::size_t ci = 0; ci < d.cells.size(); ++ci) {
    const auto& cl = d.cells[ci].lanes;
    for (int v = 0; v < 4; ++v) {
      const bool down = v & 1;
      bool rtl = v & 2;
      CellVariant cv;
      Vec2 last;
      for (std::size_t m = 0; m < cl.size(); ++m) {
        const auto [k, j] = cl[down ? cl.size() - 1 - m : m];
        const Interval& iv = d.lanes[k][j];
        const Vec2 a(rtl ? iv.eb : iv.ea, d.lane_y[k]), b(rtl ? iv.ea : iv.eb, d.lane_y[k]);
        if (m == 0) {
          cv.start = a;
        } else {
          cv.length += (a - last).norm();
        }
        cv.length += (b - a).norm() + iv.detour;
        last = b;
        rtl = !rtl;
      }
      cv.end = last;
      d.variants[ci][v] = cv;
    }
  }
}

// GTSP over cells (one of 4 variants each): exact (Held-Karp) for up to 12 cells.
// `fixed_start` >= 0 forces the first (cell * 4 + variant).
Candidate OrderCells(const DirectionPlan& d, int fixed_start) {
  const int C = static_cast<int>(d.cells.size());
  const int S = 4 * C;
  auto dist = [&](int a, int b) { return (d.variants[a / 4][a % 4].end - d.variants[b / 4][b % 4].start).norm(); };
  auto inner = [&](int a) { return d.variants[a / 4][a % 4].length; };
  Candidate cand;
  cand.direction = d.theta;
  if (C <= 12) {
    std::vector<int> cluster_of(S);
    for (int a = 0; a < S; ++a) cluster_of[a] = a / 4;
    const graph::ClusterPath path = graph::HeldKarpClusterPath(
        C, cluster_of,
        [&](int a) { return fixed_start < 0 || a == fixed_start ? inner(a) : std::numeric_limits<double>::infinity(); },
        [&](int a, int b) { return dist(a, b) + inner(b); }, [] { return false; });
    SWEEP_CHECK(!path.nodes.empty());
    cand.cost = path.cost;
    for (const int a : path.nodes) cand.order.push_back({a / 4, a % 4});
    return cand;
  }
  // Greedy nearest neighbour for many cells.
  std::vector<char> used(C, 0);
  int cur = fixed_start >= 0 ? fixed_start : 0;
  used[cur / 4] = 1;
  cand.order.push_back({cur / 4, cur % 4});
  cand.cost = inner(cur);
  for (int step = 1; step < C; ++step) {
    int best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (int b = 0; b < S; ++b) {
      if (used[b / 4]) continue;
      const double c = dist(cur, b);
      if (c < bd) {
        bd = c;
        best = b;
      }
    }
    used[best / 4] = 1;
    cand.cost += bd + inner(best);
    cand.order.push_back({best / 4, best % 4});
    cur = best;
  }
  return cand;
}

std::vector<double> CandidateDirections(const Polygon2& poly, int max_dirs) {
  std::map<int, double> weight;  // 1-degree bins modulo 180
  std::map<int, Vec2> doubled;   // per bin: the edges' doubled-angle unit vectors weighted by length
  auto add = [&](const std::vector<Vec2>& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      const Vec2 e = r[(i + 1) % r.size()] - r[i];
      double a = std::atan2(e.y(), e.x());
      if (a < 0) a += kPi;
      const int bin = static_cast<int>(std::lround(a * 180 / kPi)) % 180;
      weight[bin] += e.norm();
      doubled.try_emplace(bin, Vec2::Zero()).first->second += e.norm() * Vec2(std::cos(2 * a), std::sin(2 * a));
    }
  };
  add(poly.outer);
  for (const auto& h : poly.holes) add(h);
  // principal axis of the outer ring
  Vec2 c = Vec2::Zero();
  for (const auto& p : poly.outer) c += p;
  c /= static_cast<double>(poly.outer.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : poly.outer) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const Vec2 ax = es.eigenvectors().col(1);
  std::vector<std::pair<double, int>> ranked;
  for (auto [deg, w] : weight) ranked.push_back({-w, deg});
  std::sort(ranked.begin(), ranked.end());
  std::vector<double> dirs;
  auto push = [&](double a) {
    a = std::fmod(a + 2 * kPi, kPi);
    for (double b : dirs) {
      const double diff = std::abs(a - b);
      if (std::min(diff, kPi - diff) < 2 * kPi / 180) return;
    }
    dirs.push_back(a);
  };
  // A bin whose edges are parallel (their doubled-angle vectors' resultant at least
  // cos(0.2 degrees) of their length: a developed rectangle, a cut panel) is swept along them,
  // not at the whole degree: half a degree off adds a lane over a long chart (a 0.6 m band
  // tilted by 0.4 degrees spans 0.604 m, 13 lanes of 0.05 m instead of 12). Bins of a scan's
  // ragged boundary keep the whole degree (their mean is pulled about by noise, and the voxel
  // grid of TSDF meshes lies at whole degrees).
  const double parallel = std::cos(2 * 0.1 * kPi / 180);
  for (const auto& [neg_length, deg] : ranked) {
    if (static_cast<int>(dirs.size()) >= std::max(1, max_dirs - 2)) break;
    const Vec2 m = doubled[deg];
    push(m.norm() >= parallel * -neg_length ? 0.5 * std::atan2(m.y(), m.x()) : deg * kPi / 180);
  }
  const double pa = std::atan2(ax.y(), ax.x());
  push(pa);
  push(pa + kPi / 2);
  return dirs;
}

const char* CornerName(const DirectionPlan& d, const Vec2& start) {
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto& p : d.rot.outer) {
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const bool left = start.x() < 0.5 * (xmin + xmax);
  const bool bottom = start.y() < 0.5 * (ymin + ymax);
  return bottom ? (left ? "bl" : "br") : (left ? "tl" : "tr");
}

using internal::Built;

// The 2D polyline of a candidate (sweep frame -> plane), then 3D with resampling.
Built Assemble(const SurfaceMap& map, const Polygon2& poly, const Router& router, const DirectionPlan& d,
               const Candidate& cand, const SweepOptions& o, double sigma_max) {
  std::vector<PathStation> pts;
  const double nudge = 1e-6 * std::sqrt(std::max(map.area2(), 1e-12));
  auto clamp_in = [&](const Vec2& uv) {
    if (geometry::Inside(poly, uv)) return uv;
    const Vec2 q = geometry::ClosestBoundaryPoint(poly, uv);
    // step slightly inside
    for (double f : {1.0, 10.0, 100.0}) {
      for (const Vec2& dir : {Vec2(1, 0), Vec2(-1, 0), Vec2(0, 1), Vec2(0, -1)}) {
        const Vec2 r = q + f * nudge * dir;
        if (geometry::Inside(poly, r)) return r;
      }
    }
    return q;
  };
  auto go_to = [&](const Vec2& target) {
    if (pts.empty()) {
      pts.push_back({target, -1, true});
      return;
    }
    const auto route = router.Route(pts.back().uv, target);
    for (std::size_t i = 1; i < route.size(); ++i) pts.push_back({route[i], -1, true});
  };
  Built out;
  int lane_id = 0;
  const double ext_step = o.width_m / 8 / std::max(sigma_max, 1e-9);
  for (std::size_t ci = 0; ci < cand.order.size(); ++ci) {
    const auto [cell, v] = cand.order[ci];
    const auto& cl = d.cells[cell].lanes;
    const bool down = v & 1;
    bool rtl = v & 2;
    int first_lane_of_cell = lane_id;
    for (std::size_t m = 0; m < cl.size(); ++m) {
      const auto [k, j] = cl[down ? cl.size() - 1 - m : m];
      const Interval& iv = d.lanes[k][j];
      const double y = d.lane_y[k];
      // lane stations in the sweep frame: extension, centre part, extension
      std::vector<double> xs;
      auto add_range = [&](double x0, double x1, bool dense) {
        const int n = dense ? std::max(1, static_cast<int>(std::ceil(std::abs(x1 - x0) / ext_step))) : 1;
        for (int i = 0; i <= n; ++i) xs.push_back(x0 + (x1 - x0) * i / n);
      };
      add_range(iv.ea, iv.xa, true);
      xs.insert(xs.end(), iv.gaps.begin(), iv.gaps.end());  // each gap's ends: routed round its hole below
      xs.push_back(iv.xb);
      add_range(iv.xb, iv.eb, true);
      if (rtl) std::reverse(xs.begin(), xs.end());
      std::vector<Vec2> lane_pts;
      std::vector<char> bend;  // a corner of a way round a hole: kept by the 3D resampling
      for (double x : xs) {
        const Vec2 uv = clamp_in(Unrot(Vec2(x, y), d.c, d.s));
        if (!lane_pts.empty() && (uv - lane_pts.back()).norm() < 1e-12) continue;
        // Stations clamped onto the boundary may cut a corner of a hole, and a lane round
        // small holes crosses them (BridgeHoles): go around.
        if (!lane_pts.empty() && !geometry::SegmentInside(poly, lane_pts.back(), uv)) {
          const auto route = router.Route(lane_pts.back(), uv);
          for (std::size_t i = 1; i + 1 < route.size(); ++i) {
            lane_pts.push_back(route[i]);
            bend.push_back(1);
          }
        }
        lane_pts.push_back(uv);
        bend.push_back(0);
      }
      go_to(lane_pts.front());
      for (std::size_t i = 1; i < lane_pts.size(); ++i) {
        pts.push_back({lane_pts[i], lane_id, i + 1 == lane_pts.size() || bend[i] != 0});
      }
      if (pts.size() >= lane_pts.size()) pts[pts.size() - lane_pts.size()].lane = lane_id;
      out.lanes2d.push_back(lane_pts);
      if (lane_id > first_lane_of_cell) out.adjacent.push_back({lane_id - 1, lane_id});
      ++lane_id;
      rtl = !rtl;
    }
  }
  out = internal::FinishPath(map, pts, std::move(out.lanes2d), std::move(out.adjacent), o, sigma_max);
  SweepVariant& var = out.variant;
  var.direction_rad = d.theta;
  const Vec2 start_sweep = Rot(pts.front().uv, d.c, d.s);
  var.name = fmt::format("dir{:.0f}deg-{}{}", d.theta * 180 / kPi, CornerName(d, start_sweep),
                         d.round_holes ? "-round-holes" : "");
  return out;
}

}  // namespace

namespace internal {

Built FinishPath(const SurfaceMap& map, const std::vector<PathStation>& pts, std::vector<std::vector<Vec2>> lanes2d,
                 std::vector<std::pair<int, int>> adjacent, const SweepOptions& o, double sigma_max) {
  Built out;
  out.lanes2d = std::move(lanes2d);
  out.adjacent = std::move(adjacent);
  // Densify in the plane so consecutive back-projected points are <= w/8 apart, map to 3D.
  const double step2 = o.width_m / 8 / std::max(sigma_max, 1e-9);
  struct P3 {
    geometry::SurfacePoint sp;
    Vec2 uv;
    int lane;
    bool corner;
  };
  std::vector<P3> dense;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0) {
      const Vec2 a = pts[i - 1].uv, b = pts[i].uv;
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step2)));
      const int lane = pts[i - 1].lane == pts[i].lane ? pts[i].lane : -1;
      for (int k = 1; k < n; ++k) {
        const Vec2 q = a + (b - a) * (static_cast<double>(k) / n);
        dense.push_back({map.Locate(q), q, lane, false});
      }
    }
    dense.push_back({map.Locate(pts[i].uv), pts[i].uv, pts[i].lane, pts[i].corner || i == 0});
  }
  // Resample in 3D: keep corners; elsewhere keep a point when the next one would be farther
  // than max_step from the last kept.
  const double max_step = o.max_step_fraction * o.width_m;
  std::vector<int> kept;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    if (kept.empty() || dense[i].corner || i + 1 == dense.size()) {
      kept.push_back(static_cast<int>(i));
      continue;
    }
    if ((dense[i + 1].sp.p - dense[kept.back()].sp.p).norm() > max_step ||
        dense[i + 1].lane != dense[i].lane) {
      kept.push_back(static_cast<int>(i));
    }
  }
  out.lanes3d.assign(out.lanes2d.size(), {});
  for (std::size_t i = 0; i < dense.size(); ++i) {
    if (dense[i].lane >= 0) out.lanes3d[dense[i].lane].push_back(dense[i].sp.p);
  }
  SweepVariant& var = out.variant;
  for (int i : kept) {
    PathPoint pp;
    pp.p = dense[i].sp.p;
    pp.n = dense[i].sp.n;
    pp.uv = dense[i].uv;
    pp.lane = dense[i].lane;
    if (!var.points.empty() && (pp.p - var.points.back().p).norm() < 1e-12) continue;
    var.points.push_back(pp);
  }
  var.length_m = PathLength(var.points);
  return out;
}

}  // namespace internal

std::vector<std::string> SweepOptions::Validate() const {
  std::vector<std::string> e;
  if (!(width_m > 0 && std::isfinite(width_m))) e.push_back(fmt::format("sensor width must be > 0, got {}", width_m));
  if (!(overlap >= 0 && overlap < 1)) e.push_back(fmt::format("overlap must be in [0, 1), got {}", overlap));
  if (!(spacing_safety >= 0 && spacing_safety < 0.5)) {
    e.push_back(fmt::format("spacing_safety must be in [0, 0.5), got {}", spacing_safety));
  }
  if (!(max_step_fraction > 0 && max_step_fraction <= 0.5)) {
    e.push_back(fmt::format("max_step_fraction must be in (0, 0.5], got {}", max_step_fraction));
  }
  if (max_directions < 1) e.push_back(fmt::format("max_directions must be >= 1, got {}", max_directions));
  if (max_variants < 1) e.push_back(fmt::format("max_variants must be >= 1, got {}", max_variants));
  return e;
}

SweepPlan PlanSweep(const SurfaceMap& map, const SweepOptions& o) {
  const auto problems = o.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "coverage options: {}", fmt::join(problems, "; "));
  const Polygon2& poly = map.boundary();
  SWEEP_THROW_UNLESS(poly.outer.size() >= 3, "coverage: the flattened surface has no boundary polygon");
  double sigma_max = 0;
  for (const auto& s : map.stretch()) {
    if (std::isfinite(s.sigma_max)) sigma_max = std::max(sigma_max, s.sigma_max);
  }
  // The stretch sets the resolution of lane extraction and routing (w / 8 and w / 20 in 3D);
  // a sliver of a noisy scan chart can be stretched 1e4 times, which would make both
  // unbounded: capped at 20 (the final path is resampled to its step in 3D anyway).
  sigma_max = std::min(sigma_max, 20.0);
  const double s3 = o.width_m * (1 - o.overlap) * (1 - o.spacing_safety);
  const Router router(poly, o.width_m / 20 / std::max(sigma_max, 1e-9), 1e-4 * o.width_m);

  // Candidates: per direction the best order for every start (cell, variant) when cheap.
  struct Scored {
    double cost;
    int dir;
    Candidate cand;
    std::string corner;
  };
  std::vector<DirectionPlan> dirs;
  std::vector<Scored> scored;
  for (double theta : CandidateDirections(poly, o.max_directions)) {
    // The lanes split at holes and, when some hole is small enough, the same lanes round it.
    const std::size_t first = dirs.size();
    dirs.push_back(BuildLanes(map, poly, theta, s3, o.correct_distortion));
    if (!poly.holes.empty()) {
      DirectionPlan round = dirs.back();
      if (BridgeHoles(round, poly, router) > 0) {
        round.round_holes = true;
        dirs.push_back(std::move(round));
      }
    }
    for (std::size_t di = first; di < dirs.size(); ++di) {
      DirectionPlan& d = dirs[di];
      FormCells(d);
      const int C = static_cast<int>(d.cells.size());
      std::map<std::string, Candidate> best_per_corner;
      auto consider = [&](Candidate c) {
        const Vec2 start = d.variants[c.order.front().first][c.order.front().second].start;
        const std::string corner = CornerName(d, start);
        auto it = best_per_corner.find(corner);
        if (it == best_per_corner.end() || c.cost < it->second.cost) best_per_corner[corner] = std::move(c);
      };
      if (C <= 6) {
        for (int a = 0; a < 4 * C; ++a) consider(OrderCells(d, a));
      } else {
        consider(OrderCells(d, -1));
        for (int v = 0; v < 4; ++v) consider(OrderCells(d, v));  // cell 0 (the lowest) in each variant
      }
      for (auto& [corner, c] : best_per_corner) {
        log::Debug("sweep candidate: direction {:.1f} deg{}, corner {}, {} cells, {} lanes, plane length {:.4f}",
                   theta * 180 / kPi, d.round_holes ? " round holes" : "", corner, C, d.lane_y.size(), c.cost);
        scored.push_back({c.cost, static_cast<int>(di), c, corner});
      }
    }
  }
  std::sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.cost < b.cost; });
  // Build the best few in 3D and rank by their 3D length.
  const int build = std::min<int>(static_cast<int>(scored.size()), std::max(o.max_variants, 4));
  std::vector<Built> built;
  std::vector<int> built_dir;
  for (int i = 0; i < build; ++i) {
    built.push_back(Assemble(map, poly, router, dirs[scored[i].dir], scored[i].cand, o, sigma_max));
    built_dir.push_back(scored[i].dir);
  }
  // The plane length is an estimate (distortion, clamped stations, ways round holes): the best
  // of a direction plan within 5 % of the best but not among them is built too.
  for (int i = build; i < static_cast<int>(scored.size()); ++i) {
    if (scored[i].cost > 1.05 * scored[0].cost) break;
    if (std::find(built_dir.begin(), built_dir.end(), scored[i].dir) != built_dir.end()) continue;
    built.push_back(Assemble(map, poly, router, dirs[scored[i].dir], scored[i].cand, o, sigma_max));
    built_dir.push_back(scored[i].dir);
  }
  // Lanes round holes are checked against the best split plan (below): that one is built too.
  auto split = [&](int dir) { return !dirs[dir].round_holes; };
  if (std::none_of(built_dir.begin(), built_dir.end(), split)) {
    const auto it = std::find_if(scored.begin(), scored.end(), [&](const Scored& c) { return split(c.dir); });
    if (it != scored.end()) {
      built.push_back(Assemble(map, poly, router, dirs[it->dir], it->cand, o, sigma_max));
      built_dir.push_back(it->dir);
    }
  }
  std::vector<int> idx(built.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return built[a].variant.length_m < built[b].variant.length_m; });
  SWEEP_THROW_UNLESS(!idx.empty(), "coverage: the flattened surface gave no sweep (no lane crosses it)");
  // Round a hole the band's ends beside it are not extended: on a jagged hole the taut way
  // round can leave some of them out. Every variant with lanes round holes that would be
  // offered is kept only when it covers as much of the chart (~3 mm samples, to 0.05 % of its
  // area: a few samples beside the hole) as the shortest split plan.
  auto round = [&](int i) { return dirs[built_dir[i]].round_holes; };
  const auto split_best = std::find_if(idx.begin(), idx.end(), [&](int i) { return !round(i); });
  std::vector<int> offered;
  std::optional<double> c_split;
  auto covered = [&](int i) { return ChartCoverage(map, built[i].variant, o.width_m); };
  for (const int i : idx) {
    if (static_cast<int>(offered.size()) >= o.max_variants) break;
    if (round(i) && split_best != idx.end()) {
      if (!c_split) c_split = covered(*split_best);
      const double c = covered(i);
      log::Debug("sweep: {} {:.3f} m covers {:.3f} %, the split {} {:.3f} m {:.3f} %", built[i].variant.name,
                 built[i].variant.length_m, 100 * c, built[*split_best].variant.name,
                 built[*split_best].variant.length_m, 100 * *c_split);
      if (c < *c_split - 5e-4) continue;
    }
    offered.push_back(i);
  }
  SweepPlan plan;
  for (const int i : offered) plan.variants.push_back(built[i].variant);
  const Built& best = built[offered[0]];
  plan.lanes3d = best.lanes3d;
  plan.lanes2d = best.lanes2d;
  plan.adjacent_lanes = best.adjacent;
  plan.cells = static_cast<int>(dirs[built_dir[offered[0]]].cells.size());
  plan.lanes = static_cast<int>(best.lanes2d.size());
  plan.lane_spacing_3d_m = s3;
  return plan;
}

}  // namespace sweep::coverage
