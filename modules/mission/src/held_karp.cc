// Held-Karp dynamic programming over (visited site set, last variant), generalised to one
// cluster of variants per site (R. Bellman, "Dynamic programming treatment of the travelling
// salesman problem", J. ACM 1962; M. Held, R. Karp, J. SIAM 1962). Open path from the start.
#include <chrono>
#include <cmath>
#include <limits>

#include "sweep/mission/solve.h"

namespace sweep::mission {

Expected<SolveResult> SolveHeldKarp(const MissionModel& m, const StopCondition& stop, long long max_states) {
  const auto t0 = std::chrono::steady_clock::now();
  const int N = m.num_sites();
  const int V = m.num_variants();
  if (N > 30 || (static_cast<long long>(1) << N) * V > max_states)
    return Expected<SolveResult>(Status::kInvalidArgument,
                                 fmt::format("Held-Karp: 2^{} x {} states exceed the limit {}", N, V, max_states));
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::size_t num_masks = std::size_t{1} << N;
  std::vector<double> dp(num_masks * V, kInf);
  auto at = [&](std::size_t mask, int v) -> double& { return dp[mask * V + v]; };
  for (int v = 0; v < V; ++v) at(std::size_t{1} << m.variant(v).site, v) = m.first(v);
  for (std::size_t mask = 1; mask < num_masks; ++mask) {
    if ((mask & 1023) == 0 && stop.should_stop())
      return Expected<SolveResult>(stop.cancel.cancelled() ? Status::kCancelled : Status::kTimeLimit,
                                   "Held-Karp stopped");
    for (int u = 0; u < V; ++u) {
      const double cu = at(mask, u);
      if (cu == kInf) continue;
      for (int t = 0; t < N; ++t) {
        if (mask & (std::size_t{1} << t)) continue;
        const std::size_t next = mask | (std::size_t{1} << t);
        for (int w : m.site_variants(t)) {
          const double c = cu + m.arc(u, w);
          double& e = at(next, w);
          if (c < e) e = c;
        }
      }
    }
  }
  const std::size_t full = num_masks - 1;
  int best = -1;
  for (int v = 0; v < V; ++v)
    if (best < 0 || at(full, v) < at(full, best)) best = v;
  // Backtrack by recomputation (no parent table: half the memory).
  Plan rev{best};
  std::size_t mask = full;
  int v = best;
  while (mask != (std::size_t{1} << m.variant(v).site)) {
    const std::size_t prev = mask ^ (std::size_t{1} << m.variant(v).site);
    int arg = -1;
    double err = kInf;
    for (int u = 0; u < V; ++u) {
      const double cu = at(prev, u);
      if (cu == kInf) continue;
      const double e = std::abs(cu + m.arc(u, v) - at(mask, v));
      if (e < err) err = e, arg = u;
    }
    SWEEP_CHECK(arg >= 0);
    rev.push_back(arg);
    mask = prev;
    v = arg;
  }
  SolveResult r;
  r.plan.assign(rev.rbegin(), rev.rend());
  const std::string problem = m.CheckPlan(r.plan);
  SWEEP_CHECK_MSG(problem.empty(), problem);
  r.cost = m.PlanCost(r.plan);
  r.lower_bound = std::min(r.cost, at(full, best));
  r.optimal = true;
  r.method = r.bound_method = "held-karp";
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sweep::mission
