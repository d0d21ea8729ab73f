// sweepctl estop: engage (or --release) the robot's emergency stop. It goes straight to the
// bridge on rt/<robot>/estop and wins over everything there; the bridge keeps the stop engaged
// after this process exits, until a release arrives. (A bridge started later does not see it:
// TRANSIENT_LOCAL data lives only as long as its writer.)
#include <fmt/format.h>
#include <unistd.h>

#include "ctl_common.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/robot_io.h"

namespace {
const bool kRegistered = sweep::cli::Register(26, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto release = std::make_shared<bool>(false);
  CLI::App* sub = root.add_subcommand("estop", "Engage the emergency stop of --robot (or --release it).");
  sub->add_flag("--release", *release, "Release the stop");
  return sweep::cli::Registered{sub, [&g, release]() -> int {
    auto c = sweep::cli::MakeClient(g);
    sweep::transport::EstopPublisher p(c->participant(), g.robot);
    const bool seen = p.WaitForBridge(std::min(g.timeout_s, 3.0));
    char host[64] = {0};
    ::gethostname(host, sizeof(host) - 1);
    p.Publish(!*release, fmt::format("sweepctl@{}", host));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let reliable delivery finish
    if (g.json) {
      std::cout << nlohmann::json{{"robot", g.robot}, {"engaged", !*release}, {"bridge_seen", seen}}.dump() << "\n";
    } else {
      fmt::print("emergency stop of {} {}{}\n", g.robot, *release ? "released" : "ENGAGED",
                 seen ? "" : " (no bridge of this robot is running: nothing received it)");
    }
    return 0;
  }};
});
}  // namespace
