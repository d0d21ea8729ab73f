// sweepctl fleet: every robot on the domain (the robot_status topic, partition fleet/*).
#include <fmt/format.h>

#include <map>

#include "ctl_common.h"
#include <nlohmann/json.hpp>
#include "table.h"

namespace {
struct Args {
  double settle_s = 1.5;
};
const bool kRegistered = sweep::cli::Register(11, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto args = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "fleet",
      "List every robot on the domain with its state, whether it is alive (its liveliness lease\n"
      "holds), its plan and progress. Reads the TRANSIENT_LOCAL robot_status topic, so robots\n"
      "that started long ago show up at once.");
  sub->add_option("--settle", args->settle_s, "Seconds to wait for discovery")->capture_default_str();
  return sweep::cli::Registered{sub, [&g, args]() -> int {
    auto c = sweep::cli::MakeClient(g);
    const auto all = c->Fleet(args->settle_s);
    // One row per robot: the daemon's status, with the bridge's state beside it.
    struct Row {
      sweep::client::RobotStatusInfo daemon, bridge;
      bool has_daemon = false, has_bridge = false;
    };
    std::map<std::string, Row> rows;
    for (const auto& s : all) {
      auto& r = rows[s.robot];
      if (s.component == "sweep-bridge") {
        r.bridge = s;
        r.has_bridge = true;
      } else {
        r.daemon = s;
        r.has_daemon = true;
      }
    }
    if (g.json) {
      nlohmann::json arr = nlohmann::json::array();
      for (const auto& [robot, r] : rows) {
        const auto& d = r.has_daemon ? r.daemon : r.bridge;
        arr.push_back({{"robot", robot},
                       {"state", r.has_daemon ? d.state : "absent"},
                       {"alive", r.has_daemon && d.alive},
                       {"plan", d.plan},
                       {"progress", d.progress},
                       {"version", d.version},
                       {"uptime_s", d.uptime_s},
                       {"bridge", r.has_bridge ? r.bridge.state : "absent"},
                       {"bridge_alive", r.has_bridge && r.bridge.alive}});
      }
      std::cout << arr.dump() << "\n";
    } else {
      sweep::cli::Table t({"robot", "state", "alive", "plan", "progress", "bridge", "uptime"});
      for (const auto& [robot, r] : rows) {
        const auto& d = r.has_daemon ? r.daemon : r.bridge;
        t.Add({robot, r.has_daemon ? d.state : "absent", r.has_daemon && d.alive ? "yes" : "no",
               d.plan.empty() ? "-" : d.plan,
               d.progress < 0 ? "-" : fmt::format("{:.0f} %", 100 * d.progress),
               r.has_bridge ? (r.bridge.alive ? r.bridge.state : r.bridge.state + " (lost)") : "absent",
               fmt::format("{:.0f} s", d.uptime_s)});
      }
      t.Print();
      if (rows.empty()) std::cout << "(no robot on this domain)\n";
    }
    return 0;
  }};
});
}  // namespace
