#pragma once
// Solvers for the sequencing model (model.h): Held-Karp dynamic programming, branch-and-cut
// with lazily separated subtour cuts over CBC, a local search for the incumbent, and a
// Held-Karp 1-tree (Lagrangian) lower bound for instances too large for the dense LP.

#include <functional>
#include <string>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"
#include "sweep/mission/model.h"

namespace sweep::mission {

/// What `Solve` may do. Limits in seconds.
struct SolveOptions {
  double time_limit_s = 10.0;      ///< wall-clock limit for the whole call (> 0)
  std::uint64_t seed = 1;          ///< local search randomisation (deterministic for a seed)
  /// Largest N for Held-Karp (state count 2^N x variants must also stay <= hk_max_states).
  int held_karp_max_sites = 16;
  long long hk_max_states = 1LL << 22;
  /// Largest number of arc columns for the dense branch-and-cut LP (about 240 sites for one
  /// variant per site, 30 sites of 8 path variants for the `total` objective); above it the
  /// bound comes from the 1-tree relaxation. (45000 until 2026-12-24: a `total` mission of 30
  /// surfaces then stopped at a 2-3 % gap; at 60000 the bench's room of 30 is proven.)
  long long bc_max_arcs = 60000;
  /// Fraction of the time limit given to the local search before the exact phase.
  double local_search_fraction = 0.1;
  bool use_held_karp = true;
  bool use_branch_cut = true;
  /// Stop when (cost - bound) / cost <= this (proof to within rounding by default).
  double relative_gap = 1e-9;
};

Status ValidateOptions(const SolveOptions& o, std::string* problems);

/// Progress of a running solve: best plan cost so far, best proven lower bound, the relative
/// gap |cost - bound| / |cost| and seconds since the call started.
struct SolveProgress {
  double incumbent = 0, lower_bound = 0, gap = 0, elapsed_s = 0;
};
using ProgressFn = std::function<void(const SolveProgress&)>;

/// The result of a solve. `plan` has passed MissionModel::CheckPlan and `cost` is
/// MissionModel::PlanCost(plan) recomputed; `lower_bound` <= the optimum.
struct SolveResult {
  Plan plan;
  double cost = 0;
  double lower_bound = 0;
  bool optimal = false;     ///< gap <= relative_gap (proved)
  std::string method;       ///< which method produced the plan / the bound, e.g. "held-karp"
  std::string bound_method; ///< "held-karp", "branch-and-cut", "1-tree", "lp", ...
  double seconds = 0;
  long long bc_nodes = 0;   ///< branch-and-cut nodes (0 if not run)
  int bc_cuts = 0;          ///< subtour cuts separated
  double gap() const;
};

/// The project's exact method: local search incumbent (milliseconds), then Held-Karp
/// (N <= held_karp_max_sites) or branch-and-cut over CBC to a proof or the time limit, or for
/// very large instances the 1-tree Lagrangian bound. Never exceeds the time limit by more than
/// the granularity of one LP solve; honours `stop` (deadline and cancel).
/// Returns kCancelled / kTimeLimit only if no plan exists at all (never in practice: the
/// construction heuristic runs first), kInvalidArgument for bad options.
Expected<SolveResult> Solve(const MissionModel& model, const SolveOptions& options,
                            const StopCondition& stop, const ProgressFn& progress = {});

// ---- The building blocks (exposed for tests and benchmarks). ----

/// Exact Held-Karp DP (Bellman 1962; Held & Karp 1962) over (set of sites, last variant).
/// Returns kInvalidArgument if the state space exceeds `max_states`, kCancelled/kTimeLimit
/// if stopped.
Expected<SolveResult> SolveHeldKarp(const MissionModel& model, const StopCondition& stop,
                                    long long max_states = 1LL << 22);

/// Nearest-neighbour construction (greedy by arc cost from the current exit).
Plan NearestNeighbour(const MissionModel& model);
/// Local search from `initial` (2-opt with segment reversal through reverse variants, Or-opt
/// moves of 1-3 sites, optimal variant re-choice by DP over the fixed order), then iterated
/// with double-bridge kicks (seeded) until `stop` or `max_seconds`. Never returns a plan worse
/// than `initial`.
Plan LocalSearch(const MissionModel& model, const Plan& initial, std::uint64_t seed,
                 double max_seconds, const StopCondition& stop);
/// True when FastIls applies: one variant per site, symmetric transit, no in-site cost, N >= 8.
bool FastIlsApplies(const MissionModel& model);
/// Iterated 2-opt + Or-opt with 10 nearest-neighbour candidate lists and don't-look bits,
/// kicked by segment-local double bridges (Bentley, ORSA J. Computing 1992; Martin, Otto,
/// Felten 1991): the incumbent for large transit instances. Requires FastIlsApplies(model).
/// Deterministic for a seed up to the time limit; never returns a plan worse than `initial`.
Plan FastIls(const MissionModel& model, const Plan& initial, std::uint64_t seed, double max_seconds,
             const StopCondition& stop);
/// Given the site order of `plan`, chooses the cost-minimal variant of every site (layered DP).
Plan OptimalVariants(const MissionModel& model, const Plan& plan);

/// Held-Karp 1-tree lower bound (Held & Karp, "The traveling-salesman problem and minimum
/// spanning trees", Oper. Res. 1970) with subgradient ascent, on the site-level relaxation
/// (site_transit_lb symmetric; open path modelled with a zero-cost terminal node tied to the
/// start): returns a valid lower bound on the optimum of the model. `upper` is a known plan
/// cost for the step size rule.
double OneTreeBound(const MissionModel& model, double upper, const StopCondition& stop,
                    double max_seconds);

/// Branch-and-cut on the directed GTSP formulation: arc variables between variants of
/// different sites plus a depot, in-degree 1 per site, flow conservation per variant, and
/// generalised subtour elimination x(delta^-(S)) >= 1 for site sets S, separated lazily by
/// connected components (integer points) and max-flow min-cut (fractional points).
/// `incumbent` (may be empty) seeds CBC's cutoff. The returned plan (if any) is re-checked.
Expected<SolveResult> SolveBranchAndCut(const MissionModel& model, const Plan& incumbent,
                                        const StopCondition& stop, const ProgressFn& progress = {});

/// Returns "" if the arc solution `x` (columns as built by the branch-and-cut) is one path
/// from the depot through every site, else a message ("subtour ...") — the check
/// docs/design.md#facts asks for on every returned solution. `arcs` lists (tail, head) pairs,
/// -1 = depot.
std::string CheckArcSolution(const MissionModel& model, const std::vector<std::pair<int, int>>& arcs,
                             const std::vector<double>& x, Plan* plan);

}  // namespace sweep::mission
