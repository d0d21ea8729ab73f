// sweepctl estop: engage (or --release) the robot's emergency stop. The command goes straight
// to the bridge on rt/<robot>/estop and wins over everything there; the bridge latches it on
// disk (it survives restarts of the bridge and of sweepd) and acknowledges on
// rt/<robot>/estop_ack. This command exits 0 only once that acknowledgement arrived
// (docs/interfaces.md#safety), 5 when no bridge acknowledged in time.
#include <fmt/format.h>
#include <unistd.h>

#include "ctl_common.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/robot_io.h"

namespace {
const bool kRegistered = sweep::cli::Register(26, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto release = std::make_shared<bool>(false);
  CLI::App* sub = root.add_subcommand(
      "estop",
      "Engage the emergency stop of --robot (or --release it). The bridge holds the robot where\n"
      "it is at once, latches the stop on disk (a restarted bridge keeps it) and acknowledges.\n"
      "Exit 0 once the bridge acknowledged; 5 when no bridge of the robot answered within\n"
      "--timeout (at most 3 s); 1 when the bridge answered but could not apply it (or engaged it\n"
      "without being able to write it to disk).");
  sub->add_flag("--release", *release, "Release the stop (the only way to release a latched e-stop)");
  return sweep::cli::Registered{sub, [&g, release]() -> int {
    auto c = sweep::cli::MakeClient(g);
    sweep::transport::EstopPublisher p(c->participant(), g.robot);
    const double patience = std::min(g.timeout_s, 3.0);
    const auto t0 = std::chrono::steady_clock::now();
    (void)p.WaitForBridge(patience);
    char host[64] = {0};
    ::gethostname(host, sizeof(host) - 1);
    const bool engage = !*release;
    const std::int64_t stamp = p.Publish(engage, fmt::format("sweepctl@{}", host));
    const double left = patience - std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto ack = p.WaitForAck(stamp, std::max(left, 0.5));
    if (!ack) {
      std::cerr << fmt::format("sweepctl: unavailable: no sweep-bridge of robot '{}' acknowledged the e-stop {} within "
                               "{:.1f} s: the robot may NOT be stopped\n",
                               g.robot, engage ? "engage" : "release", patience);
      if (g.json)
        std::cout << nlohmann::json{{"robot", g.robot}, {"engaged", engage}, {"acknowledged", false}}.dump() << "\n";
      return 5;
    }
    const bool applied = ack->engaged == engage;
    if (g.json) {
      std::cout << nlohmann::json{{"robot", g.robot}, {"engaged", ack->engaged}, {"acknowledged", true},
                                  {"persisted", ack->persisted}, {"source", ack->source}, {"detail", ack->detail}}
                       .dump()
                << "\n";
    } else {
      fmt::print("emergency stop of {} {} ({}{})\n", g.robot, ack->engaged ? "ENGAGED" : "released", ack->detail,
                 ack->persisted ? "" : "; NOT on disk");
    }
    if (!applied) {
      std::cerr << "sweepctl: the bridge did not apply the " << (engage ? "engage" : "release") << ": " << ack->detail
                << "\n";
      return 1;
    }
    if (engage && !ack->persisted) {
      // The robot is stopped, but a restarted bridge would forget it: the bridge retries.
      std::cerr << "sweepctl: the e-stop is ENGAGED but NOT latched on disk (" << ack->detail
                << "); the bridge retries the write every second\n";
      return 1;
    }
    return 0;
  }};
});
}  // namespace
