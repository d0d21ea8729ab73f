#include "sweep/bridge/limits.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "sweep/core/check.h"

namespace sweep::bridge {

namespace {
bool Positive(double v) { return std::isfinite(v) && v > 0; }
bool IsBaseLinear(const std::string& n) { return n == "base_x" || n == "base_y"; }
}  // namespace

std::vector<std::string> LimitConfig::Validate(const robot::RobotModel& model) const {
  std::vector<std::string> p;
  if (!Positive(default_acceleration))
    p.push_back(fmt::format("default_acceleration must be finite and > 0, got {}", default_acceleration));
  for (const auto& [name, a] : acceleration) {
    if (model.JointIndex(name) < 0)
      p.push_back(fmt::format("acceleration_limits.{}: robot '{}' has no joint '{}' (joints: {})", name,
                              model.name(), name, fmt::join(model.joint_names(), ", ")));
    if (!Positive(a)) p.push_back(fmt::format("acceleration_limits.{} must be finite and > 0, got {}", name, a));
  }
  for (const auto& [name, v] : velocity) {
    const int i = model.JointIndex(name);
    if (i < 0)
      p.push_back(fmt::format("velocity_limits.{}: robot '{}' has no joint '{}'", name, model.name(), name));
    if (!Positive(v)) p.push_back(fmt::format("velocity_limits.{} must be finite and > 0, got {}", name, v));
    else if (i >= 0 && v > model.joint(i).velocity)
      p.push_back(fmt::format("velocity_limits.{} = {} exceeds the URDF's limit {} (the URDF's is the most the "
                              "bridge allows)", name, v, model.joint(i).velocity));
  }
  if (!Positive(base.linear_velocity))
    p.push_back(fmt::format("base_limits.linear_velocity must be finite and > 0, got {}", base.linear_velocity));
  if (!Positive(base.linear_acceleration))
    p.push_back(fmt::format("base_limits.linear_acceleration must be finite and > 0, got {}", base.linear_acceleration));
  if (!Positive(base.angular_velocity))
    p.push_back(fmt::format("base_limits.angular_velocity must be finite and > 0, got {}", base.angular_velocity));
  if (!Positive(base.angular_acceleration))
    p.push_back(fmt::format("base_limits.angular_acceleration must be finite and > 0, got {}", base.angular_acceleration));
  return p;
}

std::vector<JointLimit> ResolveLimits(const robot::RobotModel& model, const LimitConfig& config) {
  auto problems = config.Validate(model);
  SWEEP_THROW_UNLESS(problems.empty(), "invalid limits: {}", fmt::join(problems, "; "));
  std::vector<JointLimit> out;
  for (int i = 0; i < model.num_joints(); ++i) {
    const auto& j = model.joint(i);
    JointLimit l;
    l.name = j.name;
    l.lower = j.lower;
    l.upper = j.upper;
    l.velocity = j.velocity;
    l.acceleration = config.default_acceleration;
    if (model.has_planar_base() && i < 3) {
      const bool linear = IsBaseLinear(j.name) || i < 2;
      l.velocity = std::min(l.velocity, linear ? config.base.linear_velocity : config.base.angular_velocity);
      l.acceleration = linear ? config.base.linear_acceleration : config.base.angular_acceleration;
    }
    if (auto it = config.velocity.find(j.name); it != config.velocity.end()) l.velocity = std::min(l.velocity, it->second);
    if (auto it = config.acceleration.find(j.name); it != config.acceleration.end()) l.acceleration = it->second;
    out.push_back(l);
  }
  problems = ValidateLimits(out);
  SWEEP_THROW_UNLESS(problems.empty(), "invalid limits: {}", fmt::join(problems, "; "));
  return out;
}

std::vector<std::string> ValidateLimits(const std::vector<JointLimit>& limits) {
  std::vector<std::string> p;
  std::set<std::string> seen;
  for (const auto& l : limits) {
    if (!seen.insert(l.name).second) p.push_back(fmt::format("joint '{}' has limits twice", l.name));
    if (std::isnan(l.lower) || std::isnan(l.upper) || !(l.lower <= l.upper) || l.lower == INFINITY ||
        l.upper == -INFINITY)
      p.push_back(fmt::format("{}: position limits [{}, {}] are not a range", l.name, l.lower, l.upper));
    if (!Positive(l.velocity)) p.push_back(fmt::format("{}: velocity limit must be finite and > 0, got {}", l.name, l.velocity));
    if (!Positive(l.acceleration))
      p.push_back(fmt::format("{}: acceleration limit must be finite and > 0, got {}", l.name, l.acceleration));
  }
  return p;
}

}  // namespace sweep::bridge
