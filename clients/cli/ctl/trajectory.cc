// sweepctl trajectory: the whole-body joint trajectory of a stored plan (sweep.trajectory.v1).
#include <fmt/format.h>

#include "ctl_common.h"

namespace {
const bool kRegistered = sweep::cli::Register(24, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto a = std::make_shared<sweep::transport::TrajectoryArgs>();
  CLI::App* sub = root.add_subcommand(
      "trajectory",
      "Turn a stored plan into a whole-body trajectory of the daemon's robot (planar base +\n"
      "arm): one-step IK per waypoint with base re-placement, or trajectory optimisation over\n"
      "all steps (--mode trajopt). Prints sweep.trajectory.v1 with its stored id.");
  sub->add_option("--plan", a->plan, "Plan id (from `mission`)")->required();
  sub->add_option("--mode", a->mode, "onestep | trajopt")->capture_default_str();
  sub->add_option("--dt", a->dt, "Seconds between waypoints (0: from the tool speed)")->capture_default_str();
  return sweep::cli::Registered{sub, [&g, a]() -> int {
    auto c = sweep::cli::MakeClient(g);
    auto o = sweep::cli::JobOptionsWithProgress(g, "trajectory", std::max(g.timeout_s, 600.0));
    return sweep::cli::PrintDocument(g, c->raw().Trajectory(*a, o), [](const nlohmann::json& j) {
      int reached = 0, waypoints = 0;
      double t_end = 0, max_pos = 0;
      for (const auto& p : j["points"]) {
        t_end = p.value("t", 0.0);
        if (p.value("waypoint", -1) < 0) continue;
        ++waypoints;
        reached += p.value("reached", false) ? 1 : 0;
        max_pos = std::max(max_pos, p.value("pos_err", 0.0));
      }
      fmt::print("trajectory {} of plan {} ({}): {} points over {:.1f} s, {}/{} waypoints reached, "
                 "worst position error {:.2f} mm, planned in {:.2f} s\n",
                 j.value("trajectory", ""), j.value("plan", ""), j.value("mode", ""), j["points"].size(), t_end,
                 reached, waypoints, 1000 * max_pos, j.value("seconds", 0.0));
    });
  }};
});
}  // namespace
