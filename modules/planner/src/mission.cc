// Mission planning: surfaces -> exact weighted set distances / coverage variants -> the
// solver-neutral sequencing model (sweep/mission) -> a re-checked plan.
#include "sweep/planner/mission.h"

#include <chrono>
#include <cmath>
#include <memory>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/geometry/distance.h"
#include "sweep/geometry/polygon.h"
#include "sweep/mission/paper_milp.h"
#include "sweep/mission/solve.h"
#include "sweep/planner/coverage.h"

namespace sweep::planner {

using geometry::Vec3;

namespace {

double WDist(const Vec3& p, const Vec3& q, const Vec3& w) {
  const Vec3 d = p - q;
  return std::sqrt(d.cwiseProduct(d).dot(w));
}

std::vector<std::unique_ptr<geometry::MeshDistanceTree>> BuildTrees(const MissionInstance& in) {
  std::vector<std::unique_ptr<geometry::MeshDistanceTree>> trees;
  for (std::size_t i = 0; i < in.surfaces.size(); ++i) {
    const MissionSurface& s = in.surfaces[i];
    const geometry::TriangleMesh mesh =
        s.is_mesh ? s.mesh : geometry::TriangulatePolygon3(s.polygon, fmt::format("surfaces[{}].polygon", i));
    trees.push_back(std::make_unique<geometry::MeshDistanceTree>(mesh, in.weights));
  }
  return trees;
}

// The final re-check of docs/formats.md#mission-result: every surface once, entry/exit on their
// surfaces, cost = objective recomputed from the sequence.
std::string RecheckResult(const MissionInstance& in, const std::vector<std::unique_ptr<geometry::MeshDistanceTree>>& trees,
                          MissionResult& r) {
  std::vector<int> seen(in.surfaces.size(), 0);
  if (r.sequence.size() != in.surfaces.size())
    return fmt::format("plan has {} steps for {} surfaces", r.sequence.size(), in.surfaces.size());
  double cost = 0;
  Vec3 prev = in.start;
  const double tol = 1e-6 * std::sqrt(std::max(1.0, in.weights.maxCoeff()));
  for (std::size_t k = 0; k < r.sequence.size(); ++k) {
    const MissionStep& st = r.sequence[k];
    int idx = -1;
    for (std::size_t i = 0; i < in.surfaces.size(); ++i)
      if (in.surfaces[i].id == st.surface) idx = static_cast<int>(i);
    if (idx < 0) return fmt::format("step {} names unknown surface '{}'", k, st.surface);
    if (seen[idx]++) return fmt::format("surface '{}' visited twice", st.surface);
    for (const Vec3* p : {&st.entry, &st.exit}) {
      const double d = trees[idx]->Distance(*p).distance;
      if (d > tol) return fmt::format("step {}: a point is {:.3g} m off surface '{}'", k, d, st.surface);
    }
    cost += WDist(prev, st.entry, in.weights) + st.path_length;
    prev = st.exit;
  }
  if (std::abs(cost - r.cost) > 1e-6 * std::max(1.0, std::abs(cost)))
    return fmt::format("reported cost {} differs from the recomputed {}", r.cost, cost);
  r.cost = cost;
  return "";
}

void Finalise(MissionResult& r) {
  r.lower_bound = std::max(0.0, std::min(r.lower_bound, r.cost));
  r.gap = r.cost != 0 ? std::abs(r.cost - r.lower_bound) / std::abs(r.cost) : 0.0;
  r.status = r.gap <= 1e-6 ? "optimal" : "feasible";
}

// The transit objective (paper eq. 1): with no in-surface cost, entry and exit of a surface are
// coupled to nothing but their neighbours, so each transition costs exactly the weighted set
// distance between the two surfaces (from the start for the first one) and is attained by the
// set distance's closest points. The problem is then an open-path TSP over those distances.
Expected<MissionResult> PlanExactTransit(const MissionInstance& in, const MissionOptions& opt,
                                         const StopCondition& stop, const MissionProgressFn& progress,
                                         const std::vector<std::unique_ptr<geometry::MeshDistanceTree>>& trees,
                                         MissionResult r) {
  const int N = static_cast<int>(in.surfaces.size());
  const auto at = [N](int s, int t) { return static_cast<std::size_t>(s) * N + t; };
  std::vector<double> st(N), dist(static_cast<std::size_t>(N) * N, 0.0);
  std::vector<Vec3> start_pt(N);                                          // on s, closest to start
  std::vector<Vec3> pair_pt(static_cast<std::size_t>(N) * N, Vec3::Zero());  // [s,t]: on s, closest to t
  for (int s = 0; s < N; ++s) {
    const geometry::ClosestPoints c = trees[s]->Distance(in.start);
    st[s] = c.distance;
    start_pt[s] = c.a;
  }
  for (int s = 0; s < N; ++s) {
    if (stop.should_stop())
      return Expected<MissionResult>(stop.reason(),
                                     "stopped while computing the set distances between surfaces");
    for (int t = s + 1; t < N; ++t) {
      const geometry::ClosestPoints c = trees[s]->Distance(*trees[t]);
      dist[at(s, t)] = dist[at(t, s)] = c.distance;
      pair_pt[at(s, t)] = c.a;
      pair_pt[at(t, s)] = c.b;
    }
  }
  const mission::MissionModel model = mission::MissionModel::Transit(std::move(st), std::move(dist));
  mission::SolveOptions so;
  so.time_limit_s = std::max(1e-3, std::min(opt.time_limit_s, stop.deadline.remaining_s()));
  so.seed = opt.seed;
  auto res = mission::Solve(model, so, stop, [&](const mission::SolveProgress& p) {
    if (progress) progress({p.incumbent, p.lower_bound, p.gap, p.elapsed_s});
  });
  if (!res.ok()) return Expected<MissionResult>(res.failure());
  const mission::Plan& plan = res->plan;  // one variant per site: variant index == site index
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const int s = model.variant(plan[k]).site;
    const int prev = k == 0 ? -1 : model.variant(plan[k - 1]).site;
    const int next = k + 1 < plan.size() ? model.variant(plan[k + 1]).site : -1;
    MissionStep step;
    step.surface = in.surfaces[s].id;
    step.entry = prev < 0 ? start_pt[s] : pair_pt[at(s, prev)];
    step.exit = next < 0 ? step.entry : pair_pt[at(s, next)];
    r.sequence.push_back(step);
  }
  r.cost = res->cost;
  r.lower_bound = res->lower_bound;
  r.method = res->method;
  r.bound_method = res->bound_method;
  return r;
}

// The `total` objective: transit plus each surface's coverage path length, entry and exit at
// the ends of one of the surface's path variants (direction x start corner, from the coverage
// stage, each also flown reversed). A generalised TSP: one cluster per surface, one node per
// (variant, orientation). The bound is proven for that set of variants.
Expected<MissionResult> PlanExactTotal(const MissionInstance& in, const MissionOptions& opt, const StopCondition& stop,
                                       const MissionProgressFn& progress,
                                       const std::vector<std::unique_ptr<geometry::MeshDistanceTree>>& trees,
                                       MissionResult r) {
  const int N = static_cast<int>(in.surfaces.size());
  CoverageOptions co;
  co.width = in.sensor_width;
  co.floor_clearance = in.floor_clearance;
  co.measure = false;
  mission::ModelData data;
  data.num_sites = N;
  struct Node {
    Vec3 entry, exit;
    double length;
    int variant;
    bool reversed;
    std::string name;
  };
  std::vector<Node> nodes;
  for (int s = 0; s < N; ++s) {
    if (stop.should_stop())
      return Expected<MissionResult>(stop.reason(),
                                     "stopped while planning the surfaces' coverage path variants");
    const MissionSurface& surf = in.surfaces[s];
    std::vector<PathVariant> vs;
    try {
      vs = surf.is_mesh ? CoverageVariants(surf.mesh, co) : CoverageVariants(surf.polygon, co);
    } catch (const Error& e) {
      throw Error(e.status(), fmt::format("surfaces[{}] (\"{}\"): coverage path variants: {}", s, surf.id, e.what()));
    }
    SWEEP_THROW_UNLESS(!vs.empty(), "surfaces[{}] (\"{}\"): the coverage stage returned no path variant", s, surf.id);
    for (std::size_t k = 0; k < vs.size(); ++k) {
      // The variant's ends lie on the surface; snap them onto the surface model used for the
      // re-check (the coverage stage may clean or re-triangulate it).
      const Vec3 a = trees[s]->Distance(vs[k].start).a, b = trees[s]->Distance(vs[k].end).a;
      SWEEP_CHECK_MSG(std::isfinite(vs[k].length) && vs[k].length >= 0, "coverage variant length not finite");
      const int v = static_cast<int>(nodes.size());
      nodes.push_back({a, b, vs[k].length, static_cast<int>(k), false, vs[k].name});
      nodes.push_back({b, a, vs[k].length, static_cast<int>(k), true, vs[k].name});
      data.variants.push_back({s, v + 1, WDist(in.start, a, in.weights), vs[k].length});
      data.variants.push_back({s, v, WDist(in.start, b, in.weights), vs[k].length});
    }
  }
  const std::size_t V = nodes.size();
  data.transit.assign(V * V, 0.0);
  for (std::size_t a = 0; a < V; ++a)
    for (std::size_t b = 0; b < V; ++b)
      if (data.variants[a].site != data.variants[b].site)
        data.transit[a * V + b] = WDist(nodes[a].exit, nodes[b].entry, in.weights);
  const mission::MissionModel model = mission::MissionModel::Create(std::move(data));
  mission::SolveOptions so;
  so.time_limit_s = std::max(1e-3, std::min(opt.time_limit_s, stop.deadline.remaining_s()));
  so.seed = opt.seed;
  auto res = mission::Solve(model, so, stop, [&](const mission::SolveProgress& p) {
    if (progress) progress({p.incumbent, p.lower_bound, p.gap, p.elapsed_s});
  });
  if (!res.ok()) return Expected<MissionResult>(res.failure());
  for (const int v : res->plan) {
    const Node& n = nodes[v];
    MissionStep step;
    step.surface = in.surfaces[model.variant(v).site].id;
    step.entry = n.entry;
    step.exit = n.exit;
    step.path_length = n.length;
    step.variant = n.variant;
    step.variant_name = n.name;
    step.reversed = n.reversed;
    r.sequence.push_back(step);
  }
  r.cost = res->cost;
  r.lower_bound = res->lower_bound;
  r.method = res->method;
  r.bound_method = res->bound_method;
  return r;
}

Expected<MissionResult> PlanPaperMilp(const MissionInstance& in, const MissionOptions& opt, const StopCondition& stop,
                                      const std::vector<std::unique_ptr<geometry::MeshDistanceTree>>& trees,
                                      MissionResult r) {
  SWEEP_THROW_UNLESS(in.objective == Objective::kTransit,
                     "solver \"paper-milp\" implements the paper's transit objective (eq. 1) only; got objective \"{}\"",
                     ToString(in.objective));
  const Vec3 sw = in.weights.cwiseSqrt();
  std::vector<mission::ConvexSite> sites;
  for (std::size_t i = 0; i < in.surfaces.size(); ++i) {
    SWEEP_THROW_UNLESS(!in.surfaces[i].is_mesh,
                       "surfaces[{}]: solver \"paper-milp\" supports polygon surfaces only (B_j = convex hull)", i);
    mission::ConvexSite c;
    for (const Vec3& p : in.surfaces[i].polygon.outer) {
      const Vec3 q = p.cwiseProduct(sw);
      c.vertices.push_back({q.x(), q.y(), q.z()});
    }
    sites.push_back(std::move(c));
  }
  const Vec3 s0 = in.start.cwiseProduct(sw);
  mission::PaperMilpOptions po;
  po.time_limit_s = std::max(1e-3, std::min(opt.time_limit_s, stop.deadline.remaining_s()));
  po.plane_tolerance = 1e-3;
  auto res = mission::SolvePaperMilp({s0.x(), s0.y(), s0.z()}, sites, po, stop);
  if (!res.ok()) {
    if (res.status() == Status::kInvalidArgument) throw Error(Status::kInvalidArgument, res.message());
    return Expected<MissionResult>(res.failure());
  }
  const Vec3 inv = sw.cwiseInverse();
  double cost = 0;
  Vec3 prev = in.start;
  for (std::size_t i = 0; i < res->order.size(); ++i) {
    const int j = res->order[i];
    MissionStep st;
    st.surface = in.surfaces[j].id;
    // The MILP's points lie in B_j (the convex hull, up to CBC's tolerances): report the
    // closest points of the real surface and charge their true weighted distances.
    const auto& e = res->entry[i];
    const auto& x = res->exit[i];
    st.entry = trees[j]->Distance(Vec3(e[0], e[1], e[2]).cwiseProduct(inv)).a;
    st.exit = trees[j]->Distance(Vec3(x[0], x[1], x[2]).cwiseProduct(inv)).a;
    cost += WDist(prev, st.entry, in.weights);
    prev = st.exit;
    r.sequence.push_back(st);
  }
  r.cost = cost;
  r.lower_bound = res->milp_bound;
  r.milp_proven = res->proven;
  r.milp_objective = res->milp_objective;
  r.method = "cbc";
  r.bound_method = "cbc-best-bound";
  return r;
}

}  // namespace

Expected<MissionResult> PlanMission(const MissionInstance& in, const MissionOptions& opt, const StopCondition& outer,
                                    const MissionProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  opt.Validate();
  ValidateMissionInstance(in);
  StopCondition stop = outer;
  const Deadline own = Deadline::In(opt.time_limit_s);
  if (own.at() < stop.deadline.at()) stop.deadline = own;
  const auto trees = BuildTrees(in);
  MissionResult r;
  r.solver = opt.solver;
  r.objective = ToString(in.objective);
  r.start = in.start;
  r.weights = in.weights;
  Expected<MissionResult> out = Expected<MissionResult>(Status::kInternal, "no solver ran");
  if (opt.solver == "paper-milp") {
    out = PlanPaperMilp(in, opt, stop, trees, r);
  } else if (in.objective == Objective::kTotal) {
    out = PlanExactTotal(in, opt, stop, progress, trees, r);
  } else {
    out = PlanExactTransit(in, opt, stop, progress, trees, r);
  }
  if (!out.ok()) return out;
  MissionResult res = std::move(out).value();
  const std::string why = RecheckResult(in, trees, res);
  if (!why.empty()) return Expected<MissionResult>(Status::kInternal, "mission plan failed its re-check: " + why);
  Finalise(res);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (progress) progress({res.cost, res.lower_bound, res.gap, res.seconds});
  return res;
}

}  // namespace sweep::planner
