#pragma once
// The limits the bridge enforces on every command (docs/interfaces.md#safety): position and
// velocity from the URDF, acceleration per joint from config (URDF has none), and the base's
// own limits (a planar base's x/y share a linear limit, yaw an angular one). Built once at
// start-up; Validate reports every problem at once.

#include <map>
#include <string>
#include <vector>

#include "sweep/robot/robot_model.h"

namespace sweep::bridge {

/// One joint's limits as the streaming loop enforces them.
struct JointLimit {
  std::string name;
  double lower = 0, upper = 0;  ///< rad or m (+-inf for continuous joints)
  double velocity = 0;          ///< rad/s or m/s, > 0
  double acceleration = 0;      ///< rad/s^2 or m/s^2, > 0
};

/// Limits of a planar base (joints base_x, base_y, base_yaw) in config (bridge.yaml `base_limits`).
struct BaseLimits {
  double linear_velocity = 0.5;       ///< m/s, each of x and y (and |v| of cmd_vel)
  double linear_acceleration = 1.0;   ///< m/s^2
  double angular_velocity = 1.0;      ///< rad/s
  double angular_acceleration = 2.0;  ///< rad/s^2
};

/// bridge.yaml `acceleration_limits` / `velocity_limits` / `base_limits`.
struct LimitConfig {
  double default_acceleration = 5.0;          ///< rad/s^2 or m/s^2 for joints not named below
  std::map<std::string, double> acceleration;  ///< per joint name, > 0
  std::map<std::string, double> velocity;      ///< per joint name, > 0, at most the URDF's
  BaseLimits base;
  /// Every problem at once (unknown joint names, values not finite or <= 0, a velocity above
  /// the URDF's); empty when valid.
  std::vector<std::string> Validate(const robot::RobotModel& model) const;
};

/// The limits of every model joint, in model order: URDF position and velocity, lowered by
/// `config.velocity`; acceleration from `config.acceleration` or the default; a planar base's
/// joints capped by `config.base`. Throws sweep::Error(kInvalidArgument) listing every problem.
std::vector<JointLimit> ResolveLimits(const robot::RobotModel& model, const LimitConfig& config);

/// The problems of a resolved limit table (empty: usable): names must be unique and every
/// number finite where it must be (lower <= upper, velocity and acceleration > 0).
std::vector<std::string> ValidateLimits(const std::vector<JointLimit>& limits);

}  // namespace sweep::bridge
