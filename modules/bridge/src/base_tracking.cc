#include "sweep/bridge/base_tracking.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace sweep::bridge {

std::vector<std::string> BaseTrackingGains::Validate() const {
  std::vector<std::string> p;
  if (!(std::isfinite(k_xy) && k_xy >= 0)) p.push_back(fmt::format("base_gains.k_xy must be finite and >= 0, got {}", k_xy));
  if (!(std::isfinite(k_yaw) && k_yaw >= 0))
    p.push_back(fmt::format("base_gains.k_yaw must be finite and >= 0, got {}", k_yaw));
  return p;
}

double WrapAngle(double a) {
  a = std::remainder(a, 2 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2 * M_PI : a;
}

namespace {
double Step(double target, double prev, double max_step) {
  return std::clamp(target, prev - max_step, prev + max_step);
}
}  // namespace

Twist2 TrackBase(const Pose2& measured, const Pose2& desired, const Twist2& desired_rate,
                 const BaseTrackingGains& gains, const BaseLimits& limits, const Twist2& previous,
                 double dt_s) {
  const double vxw = desired_rate.vx + gains.k_xy * (desired.x - measured.x);
  const double vyw = desired_rate.vy + gains.k_xy * (desired.y - measured.y);
  double w = desired_rate.wz + gains.k_yaw * WrapAngle(desired.yaw - measured.yaw);
  const double c = std::cos(measured.yaw), s = std::sin(measured.yaw);
  double vx = c * vxw + s * vyw, vy = -s * vxw + c * vyw;
  const double speed = std::hypot(vx, vy);
  if (speed > limits.linear_velocity) {
    vx *= limits.linear_velocity / speed;
    vy *= limits.linear_velocity / speed;
  }
  w = std::clamp(w, -limits.angular_velocity, limits.angular_velocity);
  Twist2 out;
  const double dv = limits.linear_acceleration * dt_s, dw = limits.angular_acceleration * dt_s;
  out.vx = Step(vx, previous.vx, dv);
  out.vy = Step(vy, previous.vy, dv);
  out.wz = Step(w, previous.wz, dw);
  // The per-axis acceleration step can lengthen a vector that turns at the speed cap (from
  // (v, 0) towards (v, v) / sqrt 2 it gives (v - dv, dv)): the speed limit wins.
  const double out_speed = std::hypot(out.vx, out.vy);
  if (out_speed > limits.linear_velocity) {
    out.vx *= limits.linear_velocity / out_speed;
    out.vy *= limits.linear_velocity / out_speed;
  }
  return out;
}

}  // namespace sweep::bridge
