#include <chrono>
#include <cmath>

#include "sweep/core/log.h"
#include "sweep/mission/solve.h"

namespace sweep::mission {

double SolveResult::gap() const {
  if (cost == 0) return lower_bound >= -1e-12 ? 0.0 : 1.0;
  return std::abs(cost - lower_bound) / std::abs(cost);
}

Status ValidateOptions(const SolveOptions& o, std::string* problems) {
  std::string p;
  if (!(o.time_limit_s > 0) || !std::isfinite(o.time_limit_s))
    p += fmt::format("time_limit_s must be > 0 and finite, got {}; ", o.time_limit_s);
  if (o.held_karp_max_sites < 1 || o.held_karp_max_sites > 25)
    p += fmt::format("held_karp_max_sites must be in [1, 25], got {}; ", o.held_karp_max_sites);
  if (!(o.local_search_fraction >= 0 && o.local_search_fraction <= 1))
    p += fmt::format("local_search_fraction must be in [0, 1], got {}; ", o.local_search_fraction);
  if (!(o.relative_gap >= 0)) p += fmt::format("relative_gap must be >= 0, got {}; ", o.relative_gap);
  if (problems) *problems = p;
  return p.empty() ? Status::kOk : Status::kInvalidArgument;
}

Expected<SolveResult> Solve(const MissionModel& m, const SolveOptions& o, const StopCondition& outer,
                            const ProgressFn& progress) {
  std::string problems;
  if (ValidateOptions(o, &problems) != Status::kOk)
    return Expected<SolveResult>(Status::kInvalidArgument, "mission solve options: " + problems);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  StopCondition stop = outer;
  const Deadline own = Deadline::In(o.time_limit_s);
  if (own.at() < stop.deadline.at()) stop.deadline = own;

  SolveResult r;
  auto report = [&] {
    if (!progress) return;
    SolveProgress p{r.cost, r.lower_bound, r.gap(), elapsed()};
    progress(p);
  };
  // 1) Incumbent within milliseconds.
  r.plan = NearestNeighbour(m);
  r.cost = m.PlanCost(r.plan);
  r.method = "nearest-neighbour";
  r.lower_bound = 0;
  r.bound_method = "none";
  report();
  const int N = m.num_sites();
  const bool hk_ok = o.use_held_karp && N <= o.held_karp_max_sites &&
                     (static_cast<long long>(1) << N) * m.num_variants() <= o.hk_max_states;
  long long arcs = 2LL * m.num_variants();
  for (int v = 0; v < m.num_variants(); ++v)
    arcs += m.num_variants() - static_cast<long long>(m.site_variants(m.variant(v).site).size());
  const bool bc_ok = o.use_branch_cut && arcs <= o.bc_max_arcs;
  {
    // With an exact phase to follow the local search gets its fraction of the time; without
    // one it may use most of it.
    // Before Held-Karp or the branch-and-cut the incumbent only seeds the cutoff: a short
    // search (the exact phase finds the optimum itself) keeps small proofs in milliseconds.
    const double frac = (hk_ok || bc_ok) ? o.local_search_fraction : 0.6;
    const double cap = hk_ok ? 0.05 : bc_ok ? 0.02 + 0.0005 * N : 1e9;
    const double budget = std::min(frac * o.time_limit_s, cap);
    Plan ls = FastIlsApplies(m) ? FastIls(m, r.plan, o.seed, budget, stop) : LocalSearch(m, r.plan, o.seed, budget, stop);
    if (m.PlanCost(ls) < r.cost) r.plan = ls, r.cost = m.PlanCost(ls), r.method = "local-search";
    report();
  }
  auto finish = [&]() -> Expected<SolveResult> {
    const std::string why = m.CheckPlan(r.plan);
    SWEEP_CHECK_MSG(why.empty(), why);
    r.cost = m.PlanCost(r.plan);
    r.lower_bound = std::min(r.lower_bound, r.cost);
    r.optimal = r.gap() <= std::max(o.relative_gap, 1e-9);
    r.seconds = elapsed();
    report();
    return r;
  };
  if (stop.should_stop()) return finish();
  // 2) Exact phase.
  if (hk_ok) {
    auto hk = SolveHeldKarp(m, stop, o.hk_max_states);
    if (hk.ok()) {
      if (hk->cost <= r.cost) r.plan = hk->plan, r.cost = hk->cost, r.method = "held-karp";
      r.lower_bound = hk->lower_bound;
      r.bound_method = "held-karp";
      return finish();
    }
  }
  // A cheap valid bound first (it also covers a branch-and-cut stopped before its root LP).
  {
    const double budget = bc_ok ? std::min(0.05 * o.time_limit_s, 0.2) : 0.5 * stop.deadline.remaining_s();
    const double lb = OneTreeBound(m, r.cost, stop, budget);
    if (lb > r.lower_bound) r.lower_bound = std::min(lb, r.cost), r.bound_method = "1-tree";
    report();
  }
  if (bc_ok && r.gap() > o.relative_gap && !stop.should_stop()) {
    auto bc = SolveBranchAndCut(m, r.plan, stop, [&](const SolveProgress& p) {
      if (!progress) return;
      SolveProgress q = p;
      q.incumbent = std::min(p.incumbent, r.cost);
      q.lower_bound = std::max(p.lower_bound, r.lower_bound);
      q.gap = q.incumbent != 0 ? std::abs(q.incumbent - q.lower_bound) / std::abs(q.incumbent) : 0;
      q.elapsed_s = elapsed();
      progress(q);
    });
    if (bc.ok()) {
      if (bc->cost < r.cost - 1e-12 * (1 + r.cost)) r.plan = bc->plan, r.cost = bc->cost, r.method = "branch-and-cut";
      if (bc->lower_bound > r.lower_bound) r.lower_bound = bc->lower_bound, r.bound_method = "branch-and-cut";
      r.bc_nodes = bc->bc_nodes;
      r.bc_cuts = bc->bc_cuts;
    } else {
      log::Warn("mission: branch-and-cut failed: {}", bc.message());
    }
  } else if (!bc_ok && !stop.should_stop() && r.gap() > o.relative_gap) {
    // Too large for the dense LP: spend what is left improving the incumbent.
    const double budget = 0.8 * stop.deadline.remaining_s();
    Plan ls = FastIlsApplies(m) ? FastIls(m, r.plan, o.seed + 1, budget, stop)
                                : LocalSearch(m, r.plan, o.seed + 1, budget, stop);
    if (m.PlanCost(ls) < r.cost) r.plan = ls, r.cost = m.PlanCost(ls), r.method = "local-search";
  }
  return finish();
}

}  // namespace sweep::mission
