// Held-Karp over (visited site set, last variant), one cluster of variants per site: the graph
// toolkit's HeldKarpClusterPath with the model's start and arc costs. Open path from the start.
#include <chrono>
#include <vector>

#include "sweep/core/graph.h"
#include "sweep/mission/solve.h"

namespace sweep::mission {

Expected<SolveResult> SolveHeldKarp(const MissionModel& m, const StopCondition& stop, long long max_states) {
  const auto t0 = std::chrono::steady_clock::now();
  const int N = m.num_sites();
  const int V = m.num_variants();
  if (N > 30 || (static_cast<long long>(1) << N) * V > max_states)
    return Expected<SolveResult>(Status::kInvalidArgument,
                                 fmt::format("Held-Karp: 2^{} x {} states exceed the limit {}", N, V, max_states));
  std::vector<int> cluster_of(V);
  for (int v = 0; v < V; ++v) cluster_of[v] = m.variant(v).site;
  const graph::ClusterPath path = graph::HeldKarpClusterPath(
      N, cluster_of, [&](int v) { return m.first(v); }, [&](int u, int w) { return m.arc(u, w); },
      [&] { return stop.should_stop(); });
  if (path.stopped)
    return Expected<SolveResult>(stop.reason(),
                                 "Held-Karp stopped");
  SWEEP_CHECK(!path.nodes.empty());
  SolveResult r;
  r.plan = path.nodes;
  const std::string problem = m.CheckPlan(r.plan);
  SWEEP_CHECK_MSG(problem.empty(), problem);
  r.cost = m.PlanCost(r.plan);
  r.lower_bound = std::min(r.cost, path.cost);
  r.optimal = true;
  r.method = r.bound_method = "held-karp";
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sweep::mission
