// sweepctl status: this robot's daemon.
#include <fmt/format.h>

#include "ctl_common.h"
#include <nlohmann/json.hpp>
#include "table.h"

namespace {
const bool kRegistered = sweep::cli::Register(10, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  CLI::App* sub = root.add_subcommand(
      "status", "Show the daemon of --robot: state, version, uptime and what it stores.");
  return sweep::cli::Registered{sub, [&g]() -> int {
    auto c = sweep::cli::MakeClient(g);
    auto s = c->Status();
    if (!s) return sweep::cli::Fail(s.failure());
    if (g.json) {
      nlohmann::json j = {{"robot", s->robot},       {"state", s->state},
                                {"version", s->version},   {"uptime_s", s->uptime_s},
                                {"scans", s->scans},       {"scenes", s->scenes},
                                {"surfaces", s->surfaces}, {"plans", s->plans},
                                {"trajectories", s->trajectories}, {"executions", s->executions},
                                {"workers", s->workers},   {"requests_served", s->requests_served},
                                {"uploads_in_progress", s->uploads_in_progress},
                                {"store", s->store_path}};
      std::cout << j.dump() << "\n";
    } else {
      sweep::cli::Table t({"robot", "state", "version", "uptime", "scans", "surfaces", "plans",
                           "trajectories", "executions"});
      t.Add({s->robot, s->state, s->version, fmt::format("{:.0f} s", s->uptime_s),
             std::to_string(s->scans), std::to_string(s->surfaces), std::to_string(s->plans),
             std::to_string(s->trajectories), std::to_string(s->executions)});
      t.Print();
    }
    return 0;
  }};
});
}  // namespace
