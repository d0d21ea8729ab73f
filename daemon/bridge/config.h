#pragma once
// sweep-bridge's configuration (bridge.yaml): the values, their validation with and without the
// robot model, and the reader (unknown keys and wrong types reported with the validation's
// problems, all at once).

#include <string>
#include <vector>

#include "ros2_backend.h"
#include "sweep/bridge/backend.h"
#include "sweep/bridge/limits.h"
#include "sweep/bridge/streamer.h"
#include "sweep/robot/robot_model.h"

namespace sweep::daemon {

struct BridgeConfig {
  std::string robot = "robot1", backend = "sim", log_level = "info", dds_config, robot_urdf, robot_ee, state_dir;
  bool robot_body_dofs = false;
  double robot_body_pivot_height = 0.5;
  bool robot_planar_base = false;     ///< as sweepd's: add base_x, base_y, base_yaw to a fixed-base arm URDF
  double robot_mount_height_m = 0.0;  ///< as sweepd's (kinematics only; the joints are the same)
  int domain = 0;
  double time_scale = 1.0, status_period_s = 1.0, joint_state_rate_hz = 100;
  double heartbeat_timeout_s = 0.25;  ///< no heartbeat of sweepd this long -> controlled stop
  bridge::StreamerOptions streamer;
  bridge::SimBackendOptions sim;
  bridge::LimitConfig limits;
  daemon::Ros2BackendOptions ros2;

  /// Every problem of the values that need no robot model (all at once).
  std::vector<std::string> Validate() const;
};

/// Reads `file` into `c`; returns the problems found (unknown keys, wrong types).
std::vector<std::string> ReadBridgeConfig(const std::string& file, BridgeConfig& c);

/// The problems that need the robot model: joint limits and the ros2 backend's joints.
std::vector<std::string> ValidateForRobot(const BridgeConfig& c, const robot::RobotModel& model);

/// $STATE_DIRECTORY (systemd StateDirectory=), else $XDG_STATE_HOME/sweep/bridge-<robot>, else
/// ~/.local/state/sweep/bridge-<robot>.
std::string DefaultBridgeStateDir(const std::string& robot);

}  // namespace sweep::daemon
