#pragma once
// The tracking law of a velocity-controlled mobile base (the ros2 backend's cmd_vel): the
// planned base motion (x, y, yaw and their rates in W) becomes a body-frame twist with
// proportional feedback on the measured odometry,
//
//   v_W   = v_d + k_xy (p_d - p)               (m/s, world frame)
//   w     = w_d + k_yaw wrap(yaw_d - yaw)      (rad/s)
//   v_B   = R(yaw)^T v_W                       (m/s, base frame: what cmd_vel carries)
//
// then limited: |v_B| <= linear_velocity (the direction kept), |w| <= angular_velocity, and
// each component changes from the previous command by at most acceleration x dt. This is the
// feed-forward + P law of unicycle/holonomic trajectory tracking (e.g. Siciliano et al.,
// "Robotics: Modelling, Planning and Control", sec. 11.6.2); a holonomic base (quadruped,
// mecanum) takes v_B.y directly.

#include "sweep/bridge/limits.h"

namespace sweep::bridge {

struct Pose2 {
  double x = 0, y = 0, yaw = 0;  ///< m, m, rad (W)
};
struct Twist2 {
  double vx = 0, vy = 0, wz = 0;  ///< m/s, m/s, rad/s
};

/// bridge.yaml `ros2.base_gains`.
struct BaseTrackingGains {
  double k_xy = 2.0;   ///< 1/s: a 0.1 m error asks for 0.2 m/s extra
  double k_yaw = 2.0;  ///< 1/s
  /// Every problem at once (gains finite and >= 0).
  std::vector<std::string> Validate() const;
};

/// The wrapped angle in (-pi, pi].
double WrapAngle(double a);

/// The body-frame twist that tracks `desired` (pose and world-frame velocity `desired_rate`)
/// from `measured`, within `limits`, changing from `previous` by at most acceleration x `dt_s`.
/// Every input finite (the caller checks); the result is finite.
Twist2 TrackBase(const Pose2& measured, const Pose2& desired, const Twist2& desired_rate,
                 const BaseTrackingGains& gains, const BaseLimits& limits, const Twist2& previous,
                 double dt_s);

}  // namespace sweep::bridge
