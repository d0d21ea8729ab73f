// sweep-plan mission: surface sequencing offline (docs/formats.md#mission).
#include <fmt/format.h>

#include <iostream>

#include "command.h"
#include "sweep/core/log.h"
#include "sweep/planner/formats.h"
#include "sweep/planner/mission.h"

namespace {

constexpr const char* kHelp = R"(Order surfaces for coverage and choose where to enter and leave each one.

Input: a sweep.mission.v1 JSON file, e.g.
  {"format": "sweep.mission.v1",
   "start": [0, 0, 1.0],              end effector's current position (m, world frame)
   "weights": [1, 1, 4],              metric d(p,q) = sqrt(sum w_k (p_k - q_k)^2): here vertical
                                      motion costs twice as much per metre
   "objective": "transit",            or "total"
   "sensor_width": 0.05,              m, lane spacing of the coverage paths ("total")
   "floor_clearance": 0.06,           optional, m: on steep surfaces the paths keep this
                                      high above the floor z = 0 (0 or absent: off)
   "surfaces": [
     {"id": "w01", "polygon": [[1,0,0.5], [2,0,0.5], [2,0,1.5], [1,0,1.5]]},
     {"id": "pipe", "mesh": "pipe.obj"}]}     mesh path relative to the instance file

Objectives:
  transit  the paper's eq. (1): the sum of weighted distances from the start to the first
           surface and from each surface to the next. Entry and exit may be anywhere on a
           surface, so each step costs exactly the weighted set distance between the two
           surfaces; the problem is an open-path TSP over those distances.
  total    transit plus each surface's coverage path length, choosing one path variant per
           surface (sweep direction x start corner); entry and exit at the path's two ends
           (a generalised TSP). The variants come from the coverage stage (sweep-plan
           coverage with --width = sensor_width), each also flown reversed; `exact` only.

Solvers:
  exact       (default) local search incumbent in milliseconds, then Held-Karp (<= 16
              surfaces) or branch-and-cut over CBC with lazily separated subtour cuts; above
              ~200 surfaces a Held-Karp 1-tree lower bound. Proves optimality or reports a
              valid lower bound at the time limit.
  paper-milp  the seed paper's MILP (eq. 1-6, big-M, polyhedral distance with 32 x 17 facets,
              <= 0.97 % under-estimate) on CBC: the baseline. Its cost is recomputed from its
              points with the true metric.

Output: sweep.mission_result.v1 on stdout; status optimal|feasible, gap = |cost-bound|/cost.
Exit codes: 0 plan found, 2 bad input, 3 infeasible, 4 time limit without a plan, 1 internal.)";

struct Args {
  std::string instance;
  std::string solver = "exact";
  double time_limit = 10.0;
  std::uint64_t seed = 1;
  bool progress = false;
};

const bool kRegistered = sweep::cli::Register(40, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto args = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand("mission", kHelp);
  sub->add_option("INSTANCE", args->instance, "sweep.mission.v1 JSON file")->required();
  sub->add_option("--solver", args->solver, "exact|paper-milp")->capture_default_str();
  sub->add_option("--time-limit", args->time_limit, "wall-clock limit in seconds (> 0)")->capture_default_str();
  sub->add_option("--seed", args->seed, "local search seed (results are deterministic for a seed)")
      ->capture_default_str();
  sub->add_flag("--progress", args->progress, "print progress lines (incumbent, bound, gap, seconds) on stderr");
  return sweep::cli::Registered{sub, [args, &g]() -> int {
    sweep::planner::MissionOptions opt;
    opt.solver = args->solver;
    opt.time_limit_s = args->time_limit;
    opt.seed = args->seed;
    opt.Validate();
    const sweep::planner::MissionInstance in = sweep::planner::LoadMissionInstance(args->instance);
    const bool show = args->progress;
    auto progress = [show](const sweep::planner::MissionProgress& p) {
      const std::string line = fmt::format("mission: incumbent {:.6f} bound {:.6f} gap {:.4f}% t {:.3f}s",
                                           p.incumbent, p.lower_bound, 100 * p.gap, p.elapsed_s);
      if (show) std::cerr << line << "\n";
      else sweep::log::Info("{}", line);
    };
    auto r = sweep::planner::PlanMission(in, opt, sweep::StopCondition{}, progress);
    if (!r.ok()) {
      std::cerr << "sweep-plan mission: " << sweep::ToString(r.status()) << ": " << r.message() << "\n";
      return sweep::ExitCode(r.status());
    }
    std::cout << (g.json ? sweep::planner::Dump(sweep::planner::ToJson(*r)) : sweep::planner::ToJson(*r).dump(2))
              << "\n";
    return 0;
  }};
});

}  // namespace
