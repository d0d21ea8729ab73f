// Fuzz target `bridge_config`: sweep-bridge's YAML configuration (bridge.yaml) as read at
// start-up: the reader, the validation without the robot, and with the default robot (joint
// limits, the ros2 backend's joints), then the limits resolved as the streamer gets them.
#include "config.h"
#include "fuzz_util.h"
#include "sweep/robot/load.h"
#include "sweep/planner/trajectory.h"

namespace {
const sweep::robot::RobotModel& Robot() {
  static const sweep::robot::RobotModel m =
      sweep::robot::LoadRobot(SWEEP_FUZZ_SOURCE_DIR "/config/robots/quadruped_gen3.urdf", "", false);
  return m;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sweep::fuzz::WriteScratch("bridge.yaml", data, size);
  const auto& model = Robot();
  sweep::fuzz::Accepting([&] {
    sweep::daemon::BridgeConfig c;
    auto problems = sweep::daemon::ReadBridgeConfig(path, c);
    const auto v = c.Validate();
    problems.insert(problems.end(), v.begin(), v.end());
    const auto m = sweep::daemon::ValidateForRobot(c, model);
    problems.insert(problems.end(), m.begin(), m.end());
    if (problems.empty()) (void)sweep::bridge::ResolveLimits(model, c.limits);
  });
  return 0;
}
