// sweepctl execute: a stored trajectory through the robot's bridge (an action: live progress,
// Ctrl-C brings the robot to a controlled stop). Prints how it ended and the planned vs
// performed coverage of each surface.
#include <fmt/format.h>

#include "ctl_common.h"
#include "table.h"

namespace {
const bool kRegistered = sweep::cli::Register(25, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto a = std::make_shared<sweep::transport::ExecuteArgs>();
  CLI::App* sub = root.add_subcommand(
      "execute",
      "Execute a stored trajectory through sweep-bridge: joint commands at a fixed rate within\n"
      "the URDF limits. Ctrl-C stops the robot (controlled stop); `sweepctl estop` stops it at\n"
      "once from anywhere. The performed end-effector path is measured against each surface.\n"
      "Exit 0 when completed, 4 when cancelled, 1 when stopped by the e-stop or a fault.");
  sub->add_option("--trajectory", a->trajectory, "Trajectory id (from `trajectory`)")->required();
  return sweep::cli::Registered{sub, [&g, a]() -> int {
    auto c = sweep::cli::MakeClient(g);
    auto o = sweep::cli::JobOptionsWithProgress(g, "executing", std::max(g.timeout_s, 3600.0));
    const auto doc = c->raw().Execute(*a, o);
    std::string status;
    const int rc = sweep::cli::PrintDocument(g, doc, [&](const nlohmann::json& j) {
      fmt::print("execution {}: {} {}\n", j.value("execution", ""), j.value("status", ""), j.value("message", ""));
      sweep::cli::Table t({"surface", "planned", "performed"});
      for (const auto& s : j["coverage"])
        t.Add({s.value("surface", ""), fmt::format("{:.2f} %", 100 * s.value("planned", 0.0)),
               fmt::format("{:.2f} %", 100 * s.value("performed", 0.0))});
      t.Print();
    });
    if (rc != 0 || !doc) return rc;
    status = nlohmann::json::parse(doc->json).value("status", "");
    return status == "completed" ? 0 : status == "cancelled" ? 4 : 1;
  }};
});
}  // namespace
