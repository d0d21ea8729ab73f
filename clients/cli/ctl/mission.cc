// sweepctl mission: the order of the surfaces and the entry/exit on each (an action: progress
// on stderr, Ctrl-C cancels). Prints sweep.mission_result.v1 with the stored plan's id.
#include <fmt/format.h>

#include "ctl_common.h"
#include "sweep/planner/mission.h"
#include "table.h"

namespace {
struct Args {
  std::string instance;
  std::vector<std::string> surfaces;
  std::vector<double> start;
  std::string solver = "exact", objective;
  double width = 0.05, time_limit = 10;
  std::uint64_t seed = 1;
};
const bool kRegistered = sweep::cli::Register(23, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto a = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "mission",
      "Plan a mission: either an instance file (sweep.mission.v1; mesh files relative to it are\n"
      "sent inline) or stored surfaces (--surfaces, from `select`). Minimises the weighted transit\n"
      "distance (or transit + path length with --objective total). `start` defaults to the\n"
      "robot's current end-effector position.");
  sub->add_option("INSTANCE", a->instance, "Instance file (sweep.mission.v1)");
  sub->add_option("--surfaces", a->surfaces, "Stored surface ids");
  sub->add_option("--start", a->start, "End-effector start x y z (m)")->expected(3);
  sub->add_option("--solver", a->solver, "exact | paper-milp")->capture_default_str();
  sub->add_option("--objective", a->objective, "transit | total (default: the instance's, or transit)");
  sub->add_option("--width", a->width, "Sensor width for --objective total with --surfaces (m)")->capture_default_str();
  sub->add_option("--time-limit", a->time_limit, "Seconds; the best plan so far is returned at the limit")
      ->capture_default_str();
  sub->add_option("--seed", a->seed, "Random seed of the heuristics")->capture_default_str();
  return sweep::cli::Registered{sub, [&g, a]() -> int {
    sweep::transport::MissionArgs m;
    SWEEP_THROW_UNLESS(a->instance.empty() != a->surfaces.empty(),
                       "mission needs exactly one of INSTANCE.json or --surfaces ID...");
    if (!a->instance.empty()) {
      auto inst = sweep::planner::LoadMissionInstance(a->instance);
      if (a->start.size() == 3) inst.start = {a->start[0], a->start[1], a->start[2]};
      m.instance_json = sweep::planner::ToJson(inst).dump();
    } else {
      m.surfaces = a->surfaces;
      if (a->start.size() == 3) {
        m.has_start = true;
        m.start = {a->start[0], a->start[1], a->start[2]};
      }
    }
    m.solver = a->solver;
    m.objective = a->objective;
    m.sensor_width = a->width;
    m.time_limit_s = a->time_limit;
    m.seed = a->seed;
    auto c = sweep::cli::MakeClient(g);
    auto o = sweep::cli::JobOptionsWithProgress(g, "mission", a->time_limit + std::max(g.timeout_s, 60.0));
    return sweep::cli::PrintDocument(g, c->raw().Mission(m, o), [](const nlohmann::json& j) {
      fmt::print("plan {}: {} ({}), cost {:.4f} m, lower bound {:.4f}, gap {:.2e}, {:.3f} s\n", j.value("plan", ""),
                 j.value("status", ""), j.value("solver", ""), j.value("cost", 0.0), j.value("lower_bound", 0.0),
                 j.value("gap", 0.0), j.value("seconds", 0.0));
      sweep::cli::Table t({"#", "surface", "entry", "exit"});
      int k = 0;
      auto v = [](const nlohmann::json& p) {
        return fmt::format("({:.3f}, {:.3f}, {:.3f})", p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
      };
      for (const auto& s : j["sequence"]) t.Add({std::to_string(k++), s.value("surface", ""), v(s["entry"]), v(s["exit"])});
      t.Print();
    });
  }};
});
}  // namespace
