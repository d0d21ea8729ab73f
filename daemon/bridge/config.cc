#include "config.h"

#include <cstdlib>

#include "sweep/core/check.h"
#include "yaml_config.h"

namespace sweep::daemon {

std::vector<std::string> BridgeConfig::Validate() const {
  std::vector<std::string> p = streamer.Validate();
  auto s = sim.Validate();
  p.insert(p.end(), s.begin(), s.end());
  // sweepd beats every 20 ms: at least 5 beats may be missed before a stop.
  if (!(heartbeat_timeout_s >= 0.1 && heartbeat_timeout_s <= 10))
    p.push_back(fmt::format("heartbeat_timeout_s must be in [0.1, 10] s (sweepd beats every 0.02 s), got {}",
                            heartbeat_timeout_s));
  // A cancel is seen once per tick: the 50 ms rule needs at least 20 ticks a second.
  if (!(streamer.rate_hz >= 20))
    p.push_back(fmt::format("rate_hz must be >= 20 (a cancel must start the stop within 50 ms), got {}",
                            streamer.rate_hz));
  if (!(status_period_s >= 0.05 && status_period_s <= 60))
    p.push_back(fmt::format("status_period_s must be in [0.05, 60] s, got {}", status_period_s));
  if (!(joint_state_rate_hz >= 1 && joint_state_rate_hz <= 1000))
    p.push_back(fmt::format("joint_state_rate_hz must be in [1, 1000], got {}", joint_state_rate_hz));
  if (!(time_scale >= 1 && time_scale <= 1000))
    p.push_back(fmt::format("time_scale must be in [1, 1000], got {}", time_scale));
  if (backend != "sim" && backend != "ros2")
    p.push_back(fmt::format("backend must be sim or ros2, got '{}'", backend));
  if (backend == "ros2" && time_scale != 1)
    p.push_back(fmt::format("time_scale {} needs the sim backend: a real robot runs in real time", time_scale));
  return p;
}

std::vector<std::string> ReadBridgeConfig(const std::string& file, BridgeConfig& c) {
  ConfigReader r(LoadYamlFile(file), file);
  r.Read("robot", c.robot);
  r.Read("domain", c.domain);
  r.Read("dds_config", c.dds_config);
  r.Read("backend", c.backend);
  r.Read("log_level", c.log_level);
  r.Read("state_dir", c.state_dir);
  r.Read("status_period_s", c.status_period_s);
  r.Read("joint_state_rate_hz", c.joint_state_rate_hz);
  r.Read("rate_hz", c.streamer.rate_hz);
  r.Read("watchdog_periods", c.streamer.watchdog_periods);
  r.Read("heartbeat_timeout_s", c.heartbeat_timeout_s);
  r.Read("start_tolerance_rad", c.streamer.start_tolerance);
  r.Read("goal_tolerance", c.streamer.goal_tolerance);
  r.Read("settle_s", c.streamer.settle_s);
  r.Read("time_scale", c.time_scale);
  r.Read("robot_urdf", c.robot_urdf);
  r.Read("robot_ee", c.robot_ee);
  r.Read("robot_body_dofs", c.robot_body_dofs);
  r.Read("robot_body_pivot_height", c.robot_body_pivot_height);
  r.Read("robot_planar_base", c.robot_planar_base);
  r.Read("robot_mount_height_m", c.robot_mount_height_m);
  r.Read("sim_time_constant_s", c.sim.time_constant_s);
  r.Read("sim_position_noise", c.sim.position_noise);
  r.Read("default_acceleration", c.limits.default_acceleration);
  r.Read("acceleration_limits", c.limits.acceleration);
  r.Read("velocity_limits", c.limits.velocity);
  r.Section("base_limits", [&](ConfigReader& b) {
    b.Read("linear_velocity", c.limits.base.linear_velocity);
    b.Read("linear_acceleration", c.limits.base.linear_acceleration);
    b.Read("angular_velocity", c.limits.base.angular_velocity);
    b.Read("angular_acceleration", c.limits.base.angular_acceleration);
  });
  r.Section("ros2", [&](ConfigReader& q) {
    q.Read("namespace", c.ros2.ns);
    q.Read("controller", c.ros2.controller);
    q.Read("arm_joints", c.ros2.arm_joints);
    q.Read("state_timeout_s", c.ros2.state_timeout_s);
    q.Section("base_gains", [&](ConfigReader& g) {
      g.Read("k_xy", c.ros2.gains.k_xy);
      g.Read("k_yaw", c.ros2.gains.k_yaw);
    });
  });
  r.Finish();
  return r.problems();
}

std::string DefaultBridgeStateDir(const std::string& robot) {
  if (const char* s = std::getenv("STATE_DIRECTORY"); s && *s) {
    std::string d = s;
    if (auto colon = d.find(':'); colon != std::string::npos) d.resize(colon);  // several: the first
    return d;
  }
  if (const char* x = std::getenv("XDG_STATE_HOME"); x && *x) return std::string(x) + "/sweep/bridge-" + robot;
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.local/state/sweep/bridge-" + robot;
  return "/var/lib/sweep-bridge";
}

std::vector<std::string> ValidateForRobot(const BridgeConfig& c, const robot::RobotModel& model) {
  std::vector<std::string> p = c.limits.Validate(model);
  if (c.backend == "ros2") {
    auto rp = c.ros2.Validate(model);
    p.insert(p.end(), rp.begin(), rp.end());
  }
  return p;
}

}  // namespace sweep::daemon
