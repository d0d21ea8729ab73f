#include "sweep/planner/coverage.h"

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/geometry/distance.h"
#include "sweep/core/graph.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/geometry/polygon.h"
#include "sweep/mission/model.h"
#include "sweep/mission/solve.h"
#include "sweep/surface/surface.h"

namespace sweep::planner {
namespace {

using Clock = std::chrono::steady_clock;

void CheckOptions(const CoverageOptions& o) {
  const auto problems = o.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "coverage options: {}", fmt::join(problems, "; "));
}

// The size of the work, estimated before it is done (issue 13): a path over area A with lanes
// w (1 - overlap) apart and waypoints about max_step_fraction w apart has about
// A / (w (1 - overlap)) / (0.45 w) waypoints. Refused above the bound with the figures that
// explain it (the usual cause: a mesh in millimetres read as metres).
}  // namespace

double EstimateCoverageWaypoints(double area, const CoverageOptions& o) {
  const double lanes_m = area / (o.width * (1.0 - o.overlap));
  return lanes_m / (coverage::SweepOptions{}.max_step_fraction * o.width);
}

namespace {

void CheckWorkSize(const geometry::TriangleMesh& m, const CoverageOptions& o, const std::string& name) {
  Eigen::AlignedBox3d box;
  for (const auto& v : m.vertices) box.extend(v);
  const double diag = box.diagonal().norm();
  SWEEP_THROW_UNLESS(o.width <= diag, "{}: sensor width {} m is larger than the surface (extent {:.4g} m)", name,
                     o.width, diag);
  const double area = geometry::MeshArea(m);
  const double lanes_m = area / (o.width * (1.0 - o.overlap));
  const double waypoints = EstimateCoverageWaypoints(area, o);
  if (!(waypoints <= static_cast<double>(o.max_waypoints))) {
    const bool mm = diag > 50.0;
    SWEEP_THROW(Status::kInvalidArgument,
                "{}: the coverage path would need about {:.3g} waypoints ({:.4g} m^2 at width {} m, {:.3g} m of "
                "lanes), more than max_waypoints {}{}", name, waypoints, area, o.width, lanes_m, o.max_waypoints,
                mm ? fmt::format("; the surface spans {:.4g} m: is the mesh in millimetres? (scale it by 0.001)", diag)
                   : "; use a wider sensor width or raise max_waypoints");
  }
}

// Shortest path along the edges of the true surface between two surface points (Dijkstra
// from the vertex nearest to a to the vertex nearest to b): transitions between charts stay on
// the surface instead of cutting through the material.
class SurfaceRouter {
 public:
  explicit SurfaceRouter(const geometry::TriangleMesh& m) : m_(m), adj_(m.vertices.size()) {
    for (const auto& f : m.faces) {
      for (int k = 0; k < 3; ++k) {
        adj_[f[k]].push_back(f[(k + 1) % 3]);
        adj_[f[(k + 1) % 3]].push_back(f[k]);
      }
    }
    normals_ = m.vertex_normals.size() == m.vertices.size() ? m.vertex_normals : geometry::ComputeVertexNormals(m);
  }
  int Nearest(const geometry::Vec3& p) const {
    int best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (int i = 0; i < static_cast<int>(m_.vertices.size()); ++i) {
      const double d = (m_.vertices[i] - p).squaredNorm();
      if (d < bd) {
        bd = d;
        best = i;
      }
    }
    return best;
  }
  // Interior points of the route from a to b (vertex positions and normals).
  std::vector<coverage::PathPoint> Route(const geometry::Vec3& a, const geometry::Vec3& b) const {
    const int s = Nearest(a), t = Nearest(b);
    std::vector<coverage::PathPoint> out;
    if (s == t) return out;
    const auto sp = graph::Dijkstra(
        m_.vertices.size(), {s},
        [&](int v, auto&& relax) {
          for (int w : adj_[v]) relax(w, (m_.vertices[v] - m_.vertices[w]).norm());
        },
        [&](int v, double) { return v == t; });
    // Not connected (separate pieces are joined by lifts, never routed): straight.
    const std::vector<int> verts = sp.PathTo(sp.reached);
    if (verts.size() < 2) return out;
    for (int v : verts) {
      coverage::PathPoint pp;
      pp.p = m_.vertices[v];
      pp.n = normals_[v];
      out.push_back(pp);
    }
    return out;
  }

 private:
  const geometry::TriangleMesh& m_;
  std::vector<std::vector<int>> adj_;
  std::vector<geometry::Vec3> normals_;
};

// Appends `pts` to `path`, inserting points so that consecutive ones are at most max_step apart.
void AppendResampled(std::vector<coverage::PathPoint>& path, const std::vector<coverage::PathPoint>& pts,
                     double max_step) {
  for (const auto& q : pts) {
    if (!path.empty() && !q.lift) {  // no points in the air across a lift
      const coverage::PathPoint last = path.back();  // a copy: the push_backs below reallocate
      const double d = (q.p - last.p).norm();
      if (d < 1e-12) continue;
      const int k = static_cast<int>(std::ceil(d / max_step - 1e-9));
      for (int i = 1; i < k; ++i) {
        const double t = static_cast<double>(i) / k;
        coverage::PathPoint m;
        m.p = last.p + t * (q.p - last.p);
        const geometry::Vec3 n = (1 - t) * last.n + t * q.n;
        m.n = n.norm() > 1e-12 ? geometry::Vec3(n.normalized()) : q.n;
        m.lane = -1;
        path.push_back(m);
      }
    }
    path.push_back(q);
  }
}

struct Combined {
  std::string name;
  std::vector<coverage::PathPoint> points;
  double length = 0;
  std::vector<std::vector<geometry::Vec3>> lanes3d;
  std::vector<std::pair<int, int>> adjacent;
};

// The indices of the lifted points.
std::vector<std::size_t> Lifts(const std::vector<coverage::PathPoint>& pts) {
  std::vector<std::size_t> out;
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (pts[i].lift) out.push_back(i);
  return out;
}

}  // namespace

std::vector<ChartStep> OrderCharts(const std::vector<coverage::SweepPlan>& plans, int first,
                                   const std::vector<int>& pieces) {
  SWEEP_THROW_UNLESS(!plans.empty() && first >= 0 && first < static_cast<int>(plans[0].variants.size()),
                     "chart order: chart 0 has no variant {}", first);
  SWEEP_THROW_UNLESS(pieces.empty() || pieces.size() == plans.size(), "chart order: {} pieces given for {} charts",
                     pieces.size(), plans.size());
  auto lift = [&](std::size_t a, std::size_t b) { return pieces.empty() || pieces[a] == pieces[b] ? 0.0 : kLiftPenalty; };
  for (std::size_t ci = 0; ci < plans.size(); ++ci) {
    SWEEP_THROW_UNLESS(!plans[ci].variants.empty(), "chart order: chart {} has no sweep variant", ci);
    for (const auto& v : plans[ci].variants)
      SWEEP_THROW_UNLESS(!v.points.empty(), "chart order: chart {}'s variant '{}' has no points", ci, v.name);
  }
  std::vector<ChartStep> order{{0, first, false}};
  if (plans.size() < 2) return order;
  auto ends = [&](const ChartStep& c) {
    const auto& pts = plans[c.chart].variants[c.variant].points;
    return c.reversed ? std::make_pair(pts.back().p, pts.front().p) : std::make_pair(pts.front().p, pts.back().p);
  };
  if (plans.size() >= 3 && plans.size() <= kExactChartOrder) {  // (two: the nearest is the best)
    // A generalised TSP over charts 1..n-1 (site ci - 1), starting from chart 0's exit.
    const geometry::Vec3 start = ends(order.front()).second;
    std::vector<ChartStep> node;
    mission::ModelData data;
    data.num_sites = static_cast<int>(plans.size()) - 1;
    for (std::size_t ci = 1; ci < plans.size(); ++ci)
      for (int v = 0; v < static_cast<int>(plans[ci].variants.size()); ++v)
        for (bool rev : {false, true}) {
          const int k = static_cast<int>(node.size());
          node.push_back({ci, v, rev});
          data.variants.push_back({static_cast<int>(ci) - 1, rev ? k - 1 : k + 1,
                                   (start - ends(node.back()).first).norm() + lift(0, ci), 0.0});
        }
    const std::size_t V = node.size();
    data.transit.assign(V * V, 0.0);
    for (std::size_t x = 0; x < V; ++x)
      for (std::size_t y = 0; y < V; ++y)
        if (node[x].chart != node[y].chart)
          data.transit[x * V + y] =
              (ends(node[x]).second - ends(node[y]).first).norm() + lift(node[x].chart, node[y].chart);
    const auto hk = mission::SolveHeldKarp(mission::MissionModel::Create(std::move(data)), StopCondition{}, 1LL << 22);
    if (hk.ok()) {
      for (const int v : hk->plan) order.push_back(node[v]);
      return order;
    }
    log::Debug("coverage: exact chart order unavailable ({}); nearest chart first", hk.message());
  }
  std::vector<char> used(plans.size(), 0);
  used[0] = 1;
  for (std::size_t step = 1; step < plans.size(); ++step) {
    const geometry::Vec3 at = ends(order.back()).second;
    double bd = std::numeric_limits<double>::infinity();
    ChartStep best{0, 0, false};
    for (std::size_t ci = 0; ci < plans.size(); ++ci) {
      if (used[ci]) continue;
      for (int v = 0; v < static_cast<int>(plans[ci].variants.size()); ++v)
        for (bool rev : {false, true}) {
          const double d = (at - ends({ci, v, rev}).first).norm() + lift(order.back().chart, ci);
          if (d < bd) bd = d, best = {ci, v, rev};
        }
    }
    used[best.chart] = 1;
    order.push_back(best);
  }
  return order;
}

namespace {

// The whole path: the charts in OrderCharts' order, joined by routes on the true surface.
// Between charts of different pieces the tool lifts off (no route on the surface joins them).
constexpr double kJumpSteps = 2;  // consecutive points of a chart's path farther apart than this x max_step

// A chart's path jumps where its flattening is not one to one (a stretched chart of a scan: two
// far parts of the surface side by side in the plane); resampled straight, the jump would cut
// through the air (34 mm off a mug's handle). It goes along the surface instead.
void RouteJumps(coverage::SweepVariant& v, const SurfaceRouter& router, double max_step, std::size_t chart) {
  std::vector<coverage::PathPoint> joined;
  const auto& pts = v.points;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0 && !pts[i].lift && (pts[i].p - pts[i - 1].p).norm() > kJumpSteps * max_step) {
      log::Debug("coverage: a jump of {:.3f} m in chart {}'s path routed along the surface",
                 (pts[i].p - pts[i - 1].p).norm(), chart);
      for (auto& q : router.Route(pts[i - 1].p, pts[i].p)) joined.push_back(q);
    }
    joined.push_back(pts[i]);
  }
  v.points = std::move(joined);
}

Combined Combine(const std::vector<coverage::SweepPlan>& plans, const std::vector<int>& pieces, int first,
                 const SurfaceRouter& router, double max_step) {
  Combined c;
  c.name = plans[0].variants[first].name;
  std::size_t prev = 0;
  for (const ChartStep& st : OrderCharts(plans, first, pieces)) {
    std::vector<coverage::PathPoint> pts = plans[st.chart].variants[st.variant].points;
    if (st.reversed) std::reverse(pts.begin(), pts.end());
    for (auto& p : pts) p.lane = -1;  // lane ids are per chart
    const bool lift = !c.points.empty() && pieces[prev] != pieces[st.chart];
    prev = st.chart;
    if (lift) pts.front().lift = true;
    if (!c.points.empty() && !lift) AppendResampled(c.points, router.Route(c.points.back().p, pts.front().p), max_step);
    AppendResampled(c.points, pts, max_step);
    // the paper measure's lanes and neighbours (those of the chart's best variant)
    const int off = static_cast<int>(c.lanes3d.size());
    for (const auto& l : plans[st.chart].lanes3d) c.lanes3d.push_back(l);
    for (const auto& [x, y] : plans[st.chart].adjacent_lanes) c.adjacent.push_back({x + off, y + off});
  }
  c.length = coverage::PathLength(c.points);
  return c;
}

// The chart's geodesic-lane plan when it is shorter than its straight-lane plan and covers the
// chart as well (both measured on the chart at ~3 mm; within 0.05 percentage points).
std::optional<coverage::SweepPlan> GeodesicIfShorter(const geometry::SurfaceMap& map,
                                                     const coverage::SweepOptions& so,
                                                     const coverage::SweepPlan& straight) {
  if (!so.correct_distortion) return std::nullopt;  // the paper's pipeline: its own lanes
  // The straight plan's coverage of the chart (~3 mm) is measured only when some geodesic
  // lanes are shorter than it (else nothing could be kept).
  double cs = -1;
  auto straight_coverage = [&] {
    cs = coverage::ChartCoverage(map, straight.variants[0], so.width_m);
    return cs - 5e-4;
  };
  try {
    std::optional<coverage::SweepPlan> geo =
        coverage::PlanGeodesicSweepIfShorter(map, so, straight.variants[0].length_m, straight_coverage);
    if (!geo) return std::nullopt;
    log::Debug("chart: straight lanes {:.3f} m ({:.3f} %), geodesic {} {:.3f} m", straight.variants[0].length_m,
               100 * cs, geo->variants[0].name, geo->variants[0].length_m);
    if (geo->variants[0].length_m < straight.variants[0].length_m) return geo;
  } catch (const Error& e) {
    log::Debug("chart: straight lanes {:.3f} m ({:.3f} %); {}", straight.variants[0].length_m, 100 * cs, e.what());
  }
  return std::nullopt;
}

// Path, measures and JSON fields from the flattened charts of a surface.
// Waypoints on steep parts of the surface lower than `h` above the floor (z = 0) move up along
// the surface (its tangent of steepest ascent) to z = h; points that then coincide with the one
// before are dropped (a spur along the floor becomes a stretch at h, or nothing). Returns how
// many moved.
int KeepOffTheFloor(std::vector<coverage::PathPoint>& pts, double h) {
  if (!(h > 0)) return 0;
  int moved = 0;
  std::vector<coverage::PathPoint> out;
  out.reserve(pts.size());
  bool lift = false;  // of a dropped point, carried to the next one kept
  for (coverage::PathPoint q : pts) {
    if (q.p.z() < h) {
      const geometry::Vec3 up(0, 0, 1);
      geometry::Vec3 t = up - q.n.dot(up) * q.n;  // steepest ascent on the tangent plane
      const double tn = t.norm();
      // Only steep surfaces: a tool pointing down at a floor-level patch does not meet the floor.
      if (tn > 0.5) {
        t /= tn;
        q.p += ((h - q.p.z()) / t.z()) * t;
        q.lane = -1;
        ++moved;
      }
    }
    if (!out.empty() && (q.p - out.back().p).norm() < 1e-4) {
      lift |= q.lift;
      continue;
    }
    q.lift |= lift && !out.empty();
    lift = false;
    out.push_back(q);
  }
  pts = std::move(out);
  return moved;
}

// `rings`: the one chart is a closed surface cut open along one seam (lanes round its ends too).
CoveragePath Finish(const std::vector<const geometry::SurfaceMap*>& maps, const std::vector<int>& pieces,
                    const geometry::TriangleMesh& truth,
                    const std::string& name, const std::string& kind, const std::string& flattening,
                    const CoverageOptions& o, Clock::time_point t0, CoverageDiagnostics* diag, bool rings = false) {
  coverage::SweepOptions so;
  so.width_m = o.width;
  so.overlap = o.overlap;
  so.rings = rings;
  // The paper's pipeline spaces lanes by w in its flattened plane (no distortion correction).
  so.correct_distortion = o.flattening != "paper";
  // Per chart the straight-lane plan and, where shorter at the same coverage, the geodesic one;
  // charts joined both ways (all straight, or each chart's shorter) and the shorter whole kept,
  // since a chart's shorter path can have ends that join worse.
  std::vector<coverage::SweepPlan> straight, plans;
  bool any_geodesic = false;
  for (const auto* m : maps) {
    straight.push_back(coverage::PlanSweep(*m, so));
    std::optional<coverage::SweepPlan> geo = GeodesicIfShorter(*m, so, straight.back());
    any_geodesic |= geo.has_value();
    plans.push_back(geo ? std::move(*geo) : straight.back());
  }
  const double max_step = so.max_step_fraction * o.width;
  const SurfaceRouter router(truth);  // joins between charts, and jumps inside a chart's path
  for (auto* ps : {&straight, &plans})
    for (std::size_t i = 0; i < ps->size(); ++i)
      for (auto& v : (*ps)[i].variants) RouteJumps(v, router, max_step, i);
  auto combine_all = [&](const std::vector<coverage::SweepPlan>& ps) {
    std::vector<Combined> cs;
    for (int v = 0; v < static_cast<int>(ps[0].variants.size()); ++v) {
      cs.push_back(Combine(ps, pieces, v, router, max_step));
    }
    std::stable_sort(cs.begin(), cs.end(), [](const Combined& a, const Combined& b) { return a.length < b.length; });
    return cs;
  };
  std::vector<Combined> combos = combine_all(plans);
  if (any_geodesic && maps.size() > 1) {
    std::vector<Combined> alt = combine_all(straight);
    if (alt.front().length < combos.front().length) {
      combos = std::move(alt);
      plans = std::move(straight);
    }
  }
  for (auto& c : combos) {
    if (KeepOffTheFloor(c.points, o.floor_clearance) == 0) continue;
    std::vector<coverage::PathPoint> spaced;  // the moved points keep the waypoint spacing
    AppendResampled(spaced, c.points, max_step);
    c.points = std::move(spaced);
    c.length = coverage::PathLength(c.points);
  }
  std::stable_sort(combos.begin(), combos.end(), [](const Combined& a, const Combined& b) { return a.length < b.length; });
  const int kept = std::min(static_cast<int>(combos.size()), so.max_variants);
  SWEEP_THROW_UNLESS(o.variant < kept, "{}: path variant {} asked for, the surface has {} (0..{})", name, o.variant,
                     kept, kept - 1);
  const Combined& best = combos[o.variant];  // the path flown: the shortest unless another was chosen

  CoveragePath out;
  out.surface = name;
  out.sensor_width = o.width;
  out.standoff = o.standoff;
  out.overlap = o.overlap;
  out.length = best.length;
  out.area = geometry::MeshArea(truth);
  out.length_ratio = out.length / (out.area / o.width);
  out.coverage_paper = coverage::PaperCoverage(best.lanes3d, best.adjacent, o.width);
  coverage::CoverageReport rep;
  if (o.measure) {
    const std::vector<geometry::Vec3> poly = coverage::Positions(best.points);
    coverage::MeasureOptions mo;
    mo.width_m = o.width;
    mo.seed = o.seed;
    mo.samples_per_m2 = o.samples_per_m2;
    mo.max_samples = o.max_samples;
    mo.min_samples = std::min(mo.min_samples, o.max_samples);
    mo.lifts = Lifts(best.points);
    rep = coverage::MeasureCoverage(truth, poly, mo);
    out.coverage = rep.coverage;
    out.max_gap = rep.max_gap_m;
    out.mean_passes = rep.mean_passes;
    out.multi_pass_fraction = rep.multi_pass_fraction;
    out.samples = rep.samples;
  }
  out.flattening = flattening;
  out.surface_kind = kind;
  out.charts = static_cast<int>(plans.size());
  out.pieces = 1 + *std::max_element(pieces.begin(), pieces.end());
  out.min_stretch = std::numeric_limits<double>::infinity();
  out.max_stretch = 0;
  for (const auto* m : maps) {
    for (const auto& s : m->stretch()) {
      if (!std::isfinite(s.sigma_max)) continue;
      out.min_stretch = std::min(out.min_stretch, s.sigma_min);
      out.max_stretch = std::max(out.max_stretch, s.sigma_max);
    }
  }
  for (const auto& p : plans) {
    out.cells += p.cells;
    out.lanes += p.lanes;
  }
  for (const auto& p : best.points) out.waypoints.push_back({p.p, p.n, p.lift});
  for (const auto& c : combos) {
    if (static_cast<int>(out.variants.size()) >= kept) break;
    out.variants.push_back({c.name, c.length, c.points.front().p, c.points.back().p});
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (diag) {
    diag->maps.clear();
    for (const auto* m : maps) diag->maps.push_back(*m);
    diag->surface = truth;
    diag->path = best.points;
    diag->plans = std::move(plans);
    diag->report = std::move(rep);
  }
  return out;
}

}  // namespace

std::vector<std::string> CoverageOptions::Validate() const {
  std::vector<std::string> e;
  if (!(width > 0 && std::isfinite(width))) e.push_back(fmt::format("sensor width must be > 0, got {}", width));
  if (!(overlap >= 0 && overlap < 1)) e.push_back(fmt::format("overlap must be in [0, 1), got {}", overlap));
  if (!(standoff >= 0 && std::isfinite(standoff))) e.push_back(fmt::format("standoff must be >= 0, got {}", standoff));
  if (flattening != "default" && flattening != "paper") {
    e.push_back(fmt::format("flattening must be 'default' or 'paper', got '{}'", flattening));
  }
  if (!(samples_per_m2 > 0)) e.push_back(fmt::format("samples_per_m2 must be > 0, got {}", samples_per_m2));
  if (max_samples < 100) e.push_back(fmt::format("max_samples must be >= 100, got {}", max_samples));
  if (max_waypoints < 1) e.push_back(fmt::format("max_waypoints must be >= 1, got {}", max_waypoints));
  if (viewpoint && !viewpoint->allFinite()) e.push_back("viewpoint must be finite");
  if (!(floor_clearance >= 0 && floor_clearance <= 1))
    e.push_back(fmt::format("floor_clearance must be in [0, 1] m, got {}", floor_clearance));
  if (variant < 0) e.push_back(fmt::format("variant must be >= 0, got {}", variant));
  return e;
}

CoveragePath PlanCoverage(const geometry::TriangleMesh& mesh, const std::string& name, const CoverageOptions& o,
                          CoverageDiagnostics* diag) {
  const auto t0 = Clock::now();
  CheckOptions(o);
  geometry::ValidateMesh(mesh, name);
  CheckWorkSize(mesh, o, name);
  surface::SurfaceOptions so;
  so.flatten.method = o.flattening;
  so.orient.viewpoint = o.viewpoint;
  // A hole at most w/2 across is charted closed: the footprint spans it, and lanes cross it
  // instead of splitting round it. Coverage is still judged on the true surface (holes kept).
  // The paper's pipeline, the baseline, is left as it was.
  constexpr double kFillHolesFraction = 0.5;
  if (o.flattening != "paper") so.fill_holes_m = kFillHolesFraction * o.width;
  const surface::PreparedSurface s = surface::PrepareSurface(mesh, so);
  if (s.filled_holes > 0) log::Info("{}: {} holes at most {:.3f} m across charted closed", name, s.filled_holes, so.fill_holes_m);
  std::vector<const geometry::SurfaceMap*> maps;
  std::vector<int> pieces;
  std::string methods;
  for (const auto& c : s.charts) {
    maps.push_back(&c.map);
    pieces.push_back(c.piece);
    if (methods.find(c.flatten.method) == std::string::npos) methods += (methods.empty() ? "" : "+") + c.flatten.method;
  }
  std::string kind = s.pieces > 1 ? fmt::format("{} pieces", s.pieces) : s.topology.kind;
  if (s.split) kind += " (split)";
  if (!s.whole) return Finish(maps, pieces, s.surface, name, kind, methods, o, t0, diag);
  // A closed surface that was split and whose split charts' path is long (over kWholeAbove x
  // A/w: the joins between charts cost) is planned whole as well (one chart cut along its seam,
  // covered in rings round the seam's end where that is shorter) and the shorter plan of the
  // two kept when it covers as much. Decided on the shortest variants and the chart-check
  // measure whatever o.variant and o.measure, so every caller gets the same choice.
  constexpr double kWholeAbove = 1.15;
  CoverageOptions o0 = o;
  o0.variant = 0;
  o0.measure = o.measure && o.variant == 0;  // else the kept plan is planned again, measured
  CoverageDiagnostics split_diag, whole_diag;
  CoveragePath split = Finish(maps, pieces, s.surface, name, kind, methods, o0, t0, diag ? &split_diag : nullptr);
  if (split.length_ratio <= kWholeAbove) {
    if (o.variant == 0) {
      if (diag) *diag = std::move(split_diag);
      return split;
    }
    return Finish(maps, pieces, s.surface, name, kind, methods, o, t0, diag);
  }
  const std::vector<const geometry::SurfaceMap*> whole_maps{&s.whole->map};
  std::optional<CoveragePath> whole;
  try {
    whole = Finish(whole_maps, {0}, s.surface, name, s.topology.kind, s.whole->flatten.method, o0, t0,
                   diag ? &whole_diag : nullptr, true);
  } catch (const Error& e) {
    log::Debug("{}: not planned whole ({})", name, e.what());
  }
  auto check = [&](const CoveragePath& p) {
    std::vector<geometry::Vec3> poly;
    poly.reserve(p.waypoints.size());
    for (const auto& w : p.waypoints) poly.push_back(w.p);
    return coverage::MeasureCoverage(s.surface, poly, coverage::ChartCheckOptions(o.width)).coverage;
  };
  bool use_whole = false;
  if (whole && whole->length < split.length) {
    const double cs = check(split), cw = check(*whole);
    use_whole = cw >= cs - 5e-4;
    log::Debug("{}: whole {:.3f} m ({:.3f} %), split {:.3f} m ({:.3f} %): {} kept", name, whole->length, 100 * cw,
               split.length, 100 * cs, use_whole ? "whole" : "split");
  }
  if (o.variant != 0) {
    return use_whole ? Finish(whole_maps, {0}, s.surface, name, s.topology.kind, s.whole->flatten.method, o, t0, diag, true)
                     : Finish(maps, pieces, s.surface, name, kind, methods, o, t0, diag);
  }
  if (diag) *diag = std::move(use_whole ? whole_diag : split_diag);
  CoveragePath& kept = use_whole ? *whole : split;
  kept.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return std::move(kept);
}

CoveragePath PlanCoverage(const geometry::Polygon3& polygon, const std::string& name, const CoverageOptions& o,
                          CoverageDiagnostics* diag) {
  const auto t0 = Clock::now();
  CheckOptions(o);
  const geometry::PlaneFrame f = geometry::ValidatePolygon3(polygon, name);
  geometry::TriangleMesh mesh = geometry::TriangulatePolygon3(polygon, name);
  CheckWorkSize(mesh, o, name);
  // A plane polygon is its own flattening: the plane frame is an isometry (the paper's
  // projection method gives the same map on a plane, so both options use it).
  std::vector<geometry::Vec2> uv;
  for (const auto& v : mesh.vertices) uv.push_back(f.To2(v));
  const geometry::SurfaceMap map(mesh, std::move(uv), "plane");
  return Finish({&map}, {0}, mesh, name, "polygon", "plane", o, t0, diag);
}

CoveragePath PlanCoverageFromCloud(const geometry::PointCloud& cloud, const std::string& name,
                                   const CoverageOptions& o, CoverageDiagnostics* diag) {
  CheckOptions(o);
  const geometry::TriangleMesh mesh = surface::MeshPointCloud(cloud, surface::MeshingOptions{});
  return PlanCoverageOfPoints(mesh, cloud, name, o, diag);
}

CoveragePath PlanCoverageOfPoints(const geometry::TriangleMesh& mesh, const geometry::PointCloud& points,
                                  const std::string& name, const CoverageOptions& o, CoverageDiagnostics* diag) {
  const auto t0 = Clock::now();
  SWEEP_THROW_UNLESS(points.size() >= 3, "{}: coverage judged on the input points needs at least 3, got {}", name,
                     points.size());
  CoverageDiagnostics local;
  CoverageDiagnostics* dg = diag ? diag : &local;
  CoveragePath out = PlanCoverage(mesh, name, o, dg);
  if (!o.measure) return out;
  std::vector<geometry::Vec3> poly;
  poly.reserve(dg->path.size());
  for (const auto& p : dg->path) poly.push_back(p.p);
  coverage::MeasureOptions mo;
  mo.width_m = o.width;
  mo.lifts = Lifts(dg->path);
  const auto rep = coverage::MeasurePointCoverage(points.points, poly, mo);
  out.mesh_coverage = out.coverage;
  out.coverage = rep.coverage;
  out.max_gap = rep.max_gap_m;
  out.input_points = rep.points;
  out.uncovered_points = rep.uncovered_points;
  // How much of the selection the planner's mesh (cleaned, its pieces above the area fraction) stands for.
  const geometry::MeshDistanceTree tree(dg->surface);
  const double r = 0.25 * o.width;
  std::size_t near = 0;
  for (const auto& p : points.points) near += tree.Distance(p).distance <= r;
  out.model_fraction = static_cast<double>(near) / static_cast<double>(points.size());
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (out.model_fraction < 0.9) {
    log::Warn("{}: the planner's mesh stands for only {:.1f} % of the {} selected points (within w/4); coverage "
              "{:.1f} % is judged on all of them",
              name, 100 * out.model_fraction, points.size(), 100 * out.coverage);
  }
  return out;
}

CoveragePath PlanCoverageFile(const std::string& path, const CoverageOptions& o, CoverageDiagnostics* diag) {
  std::string stem = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
  std::string ext;
  if (const auto dot = stem.find_last_of('.'); dot != std::string::npos) {
    ext = stem.substr(dot + 1);
    stem = stem.substr(0, dot);
  }
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (ext == "obj" || ext == "stl") return PlanCoverage(geometry::LoadMesh(path), stem, o, diag);
  if (ext == "ply") {
    if (geometry::PlyHasFaces(path)) return PlanCoverage(geometry::LoadMesh(path), stem, o, diag);
    return PlanCoverageFromCloud(geometry::LoadPointCloud(path), stem, o, diag);
  }
  if (ext == "pcd") return PlanCoverageFromCloud(geometry::LoadPointCloud(path), stem, o, diag);
  if (ext == "json") return PlanCoverage(geometry::LoadPolygonJson(path), stem, o, diag);
  SWEEP_THROW(Status::kInvalidArgument, "{}: unknown surface file type '{}' (obj, stl, ply, pcd, json)", path, ext);
}

std::vector<PathVariant> CoverageVariants(const geometry::TriangleMesh& mesh, const CoverageOptions& options) {
  CoverageOptions o = options;
  o.measure = false;
  o.variant = 0;
  return PlanCoverage(mesh, "variants", o).variants;
}

std::vector<PathVariant> CoverageVariants(const geometry::Polygon3& polygon, const CoverageOptions& options) {
  CoverageOptions o = options;
  o.measure = false;
  o.variant = 0;
  return PlanCoverage(polygon, "variants", o).variants;
}

Json ToJson(const CoveragePath& p) {
  Json j;
  j["format"] = "sweep.path.v1";
  j["surface"] = p.surface;
  j["sensor_width"] = p.sensor_width;
  j["standoff"] = p.standoff;
  j["length"] = p.length;
  j["area"] = p.area;
  j["coverage"] = p.coverage;
  j["max_gap"] = p.max_gap;
  j["seconds"] = p.seconds;
  j["coverage_paper"] = p.coverage_paper;
  j["overlap"] = p.overlap;
  j["length_ratio"] = p.length_ratio;
  j["mean_passes"] = p.mean_passes;
  j["multi_pass_fraction"] = p.multi_pass_fraction;
  j["flattening"] = p.flattening;
  j["surface_kind"] = p.surface_kind;
  j["stretch"] = {p.min_stretch, p.max_stretch};
  j["cells"] = p.cells;
  j["lanes"] = p.lanes;
  j["samples"] = p.samples;
  j["charts"] = p.charts;
  j["pieces"] = p.pieces;
  Json lifts = Json::array();
  for (std::size_t i = 0; i < p.waypoints.size(); ++i)
    if (p.waypoints[i].lift) lifts.push_back(i);
  j["lifts"] = lifts;
  if (p.model_fraction >= 0) {
    j["model_fraction"] = p.model_fraction;
    j["mesh_coverage"] = p.mesh_coverage;
    j["input_points"] = p.input_points;
    j["uncovered_points"] = p.uncovered_points;
  }
  Json vars = Json::array();
  for (const auto& v : p.variants) {
    vars.push_back({{"name", v.name}, {"length", v.length}, {"start", ToJson(v.start)}, {"end", ToJson(v.end)}});
  }
  j["variants"] = vars;
  Json wps = Json::array();
  for (const auto& w : p.waypoints) wps.push_back({{"p", ToJson(w.p)}, {"n", ToJson(w.n)}});
  j["waypoints"] = wps;
  return j;
}

CoveragePath CoveragePathFromJson(const Json& j) {
  const std::string where = "sweep.path.v1";
  SWEEP_THROW_UNLESS(j.is_object(), "{}: must be a JSON object", where);
  SWEEP_THROW_UNLESS(StringField(j, "format", where) == "sweep.path.v1", "{}: format must be 'sweep.path.v1', got '{}'",
                     where, StringField(j, "format", where));
  CoveragePath p;
  p.surface = StringField(j, "surface", where);
  p.sensor_width = NumberField(j, "sensor_width", where);
  p.standoff = NumberField(j, "standoff", where);
  p.length = NumberField(j, "length", where);
  p.area = NumberField(j, "area", where);
  p.coverage = NumberField(j, "coverage", where);
  p.max_gap = NumberField(j, "max_gap", where);
  p.seconds = NumberField(j, "seconds", where);
  p.coverage_paper = NumberField(j, "coverage_paper", where, 0.0);
  p.overlap = NumberField(j, "overlap", where, 0.0);
  p.length_ratio = NumberField(j, "length_ratio", where, 0.0);
  p.mean_passes = NumberField(j, "mean_passes", where, 0.0);
  p.multi_pass_fraction = NumberField(j, "multi_pass_fraction", where, 0.0);
  if (j.contains("flattening")) p.flattening = StringField(j, "flattening", where);
  if (j.contains("surface_kind")) p.surface_kind = StringField(j, "surface_kind", where);
  if (j.contains("stretch") && j["stretch"].is_array() && j["stretch"].size() == 2) {
    p.min_stretch = j["stretch"][0].get<double>();
    p.max_stretch = j["stretch"][1].get<double>();
  }
  p.cells = static_cast<int>(IntField(j, "cells", where, 0, 2147483647, 0));
  p.lanes = static_cast<int>(IntField(j, "lanes", where, 0, 2147483647, 0));
  p.samples = static_cast<int>(IntField(j, "samples", where, 0, 2147483647, 0));
  p.charts = static_cast<int>(IntField(j, "charts", where, 0, 2147483647, 1));
  p.model_fraction = NumberField(j, "model_fraction", where, -1.0);
  p.mesh_coverage = NumberField(j, "mesh_coverage", where, -1.0);
  p.input_points = static_cast<int>(IntField(j, "input_points", where, 0, 2147483647, 0));
  p.uncovered_points = static_cast<int>(IntField(j, "uncovered_points", where, 0, 2147483647, 0));
  SWEEP_THROW_UNLESS(j.contains("waypoints") && j["waypoints"].is_array(), "{}: missing array 'waypoints'", where);
  for (std::size_t i = 0; i < j["waypoints"].size(); ++i) {
    const auto& w = j["waypoints"][i];
    const std::string f = fmt::format("waypoints[{}]", i);
    SWEEP_THROW_UNLESS(w.is_object() && w.contains("p") && w.contains("n"), "{}: {} needs 'p' and 'n'", where, f);
    p.waypoints.push_back({Vec3FromJson(w["p"], f + ".p"), Vec3FromJson(w["n"], f + ".n")});
  }
  p.pieces = static_cast<int>(IntField(j, "pieces", where, 1, 2147483647, 1));
  for (const std::size_t i : LiftsFromJson(j, p.waypoints.size(), where)) p.waypoints[i].lift = true;
  if (j.contains("variants")) {
    SWEEP_THROW_UNLESS(j["variants"].is_array(), "{}: 'variants' must be an array", where);
    for (std::size_t i = 0; i < j["variants"].size(); ++i) {
      const auto& v = j["variants"][i];
      const std::string f = fmt::format("variants[{}]", i);
      PathVariant pv;
      pv.name = StringField(v, "name", f);
      pv.length = NumberField(v, "length", f);
      pv.start = Vec3FromJson(v.at("start"), f + ".start");
      pv.end = Vec3FromJson(v.at("end"), f + ".end");
      p.variants.push_back(pv);
    }
  }
  return p;
}

}  // namespace sweep::planner
