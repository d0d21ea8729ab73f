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
      "the per-joint limits. Ctrl-C stops the robot (a controlled stop that begins within 50 ms);\n"
      "`sweepctl estop` stops it at once from anywhere. The performed end-effector path is\n"
      "measured against each surface.\n"
      "Exit 0 completed; 3 did not settle at the goal; 4 stopped early (Ctrl-C, sweepd's\n"
      "heartbeat lost, the robot's state silent, a non-finite number); 1 stopped by the e-stop;\n"
      "5 no daemon or bridge answered, or the execution was refused: a second one while one\n"
      "runs, or the e-stop is latched (release it with `sweepctl estop --release`).");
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
    const auto j = nlohmann::json::parse(doc->json);
    status = j.value("status", "");
    const int code = status == "completed"                                         ? 0
                     : status == "not_settled"                                     ? 3
                     : status == "estopped"                                        ? 1
                     : status == "cancelled" || status == "source_lost" ||
                               status == "backend_lost" || status == "fault"       ? 4
                                                                                   : 1;
    if (code != 0) std::cerr << "sweepctl: execution " << status << ": " << j.value("message", "") << "\n";
    return code;
  }};
});
}  // namespace
