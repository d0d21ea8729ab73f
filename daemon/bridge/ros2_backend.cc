#include "ros2_backend.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "sweep/core/cancel.h"
#include "sweep/core/check.h"

namespace sweep::daemon {

namespace {
bool IsBaseJoint(const std::string& n) {
  return n == "base_x" || n == "base_y" || n == "base_yaw" || n == "base_z" || n == "base_pitch" || n == "base_roll";
}
std::vector<std::string> ArmJoints(const robot::RobotModel& model, const Ros2BackendOptions& o) {
  if (!o.arm_joints.empty()) return o.arm_joints;
  std::vector<std::string> a;
  for (const auto& n : model.joint_names())
    if (!IsBaseJoint(n)) a.push_back(n);
  return a;
}
transport::Ros2IoOptions IoOptions(const robot::RobotModel& model, const Ros2BackendOptions& o) {
  const auto problems = o.Validate(model);
  SWEEP_THROW_UNLESS(problems.empty(), "invalid ros2 backend settings: {}", fmt::join(problems, "; "));
  transport::Ros2IoOptions io;
  io.ns = o.ns;
  io.controller = o.controller;
  io.arm_joints = ArmJoints(model, o);
  io.odometry = model.JointIndex("base_x") >= 0;
  io.body_pose = model.JointIndex("base_z") >= 0 || model.JointIndex("base_pitch") >= 0;
  return io;
}
}  // namespace

std::vector<std::string> Ros2BackendOptions::Validate(const robot::RobotModel& model) const {
  std::vector<std::string> p;
  if (!(state_timeout_s > 0 && state_timeout_s <= 10))
    p.push_back(fmt::format("ros2.state_timeout_s must be in (0, 10] s, got {}", state_timeout_s));
  auto g = gains.Validate();
  p.insert(p.end(), g.begin(), g.end());
  std::set<std::string> seen;
  for (const auto& j : arm_joints) {
    if (!seen.insert(j).second) p.push_back(fmt::format("ros2.arm_joints names '{}' twice", j));
    if (model.JointIndex(j) < 0)
      p.push_back(fmt::format("ros2.arm_joints: robot '{}' has no joint '{}' (joints: {})", model.name(), j,
                              fmt::join(model.joint_names(), ", ")));
    else if (IsBaseJoint(j))
      p.push_back(fmt::format("ros2.arm_joints: '{}' is a base joint (it is driven by cmd_vel/body_pose)", j));
  }
  // Every non-base joint must be commanded: a joint the robot would not receive cannot follow.
  std::size_t arm = 0;
  for (const auto& n : model.joint_names())
    if (!IsBaseJoint(n)) {
      ++arm;
      if (!arm_joints.empty() && !seen.count(n))
        p.push_back(fmt::format("ros2.arm_joints lacks '{}': every arm joint of the robot must be commanded", n));
    }
  if (arm == 0) p.push_back(fmt::format("robot '{}' has no arm joints to command", model.name()));
  const bool base = model.JointIndex("base_x") >= 0;
  if (base && (model.JointIndex("base_y") < 0 || model.JointIndex("base_yaw") < 0))
    p.push_back("a planar base needs base_x, base_y and base_yaw");
  return p;
}

Ros2Backend::Ros2Backend(transport::Participant& participant, const robot::RobotModel& model, Ros2BackendOptions options)
    : options_(std::move(options)), names_(model.joint_names()), n_(model.num_joints()),
      io_(participant, IoOptions(model, options_)) {
  SWEEP_THROW_UNLESS(n_ <= robot::kMaxDof, "ros2 backend: {} joints exceed kMaxDof", n_);
  ix_ = model.JointIndex("base_x");
  iy_ = model.JointIndex("base_y");
  iyaw_ = model.JointIndex("base_yaw");
  iz_ = model.JointIndex("base_z");
  ipitch_ = model.JointIndex("base_pitch");
  iroll_ = model.JointIndex("base_roll");
  for (const auto& j : ArmJoints(model, options_)) arm_index_.push_back(model.JointIndex(j));
  arm_cmd_.assign(arm_index_.size(), 0.0);
  arm_.position.reserve(arm_index_.size());
  arm_.velocity.reserve(arm_index_.size());
  last_.n = n_;
}

bool Ros2Backend::Read(bridge::JointStateSample& out) {
  std::lock_guard<std::mutex> lk(mu_);
  const std::int64_t now = SteadyNowNs();
  const bool has_arm = io_.LatestArm(arm_);
  const bool base = ix_ >= 0;
  const bool has_odom = !base || io_.LatestOdometry(odom_);
  const double arm_age_s = has_arm ? static_cast<double>(now - arm_.received_ns) * 1e-9 : INFINITY;
  const double odom_age_s = !base ? 0.0 : has_odom ? static_cast<double>(now - odom_.received_ns) * 1e-9 : INFINITY;
  stale_ = !(arm_age_s <= options_.state_timeout_s) || !(odom_age_s <= options_.state_timeout_s);
  if (stale_) {
    fail_arm_age_s_ = arm_age_s;
    fail_odom_age_s_ = odom_age_s;
    failed_ = true;
    return false;
  }
  bridge::JointStateSample s{};
  s.n = n_;
  s.stamp_ns = now;
  for (std::size_t a = 0; a < arm_index_.size(); ++a) {
    s.position[arm_index_[a]] = arm_.position[a];
    s.velocity[arm_index_[a]] = arm_.velocity[a];
  }
  if (base) {
    // yaw from the quaternion, unwrapped so a continuous base_yaw has no jump at +-pi.
    const double yaw = std::atan2(2 * (odom_.qw * odom_.qz + odom_.qx * odom_.qy),
                                  1 - 2 * (odom_.qy * odom_.qy + odom_.qz * odom_.qz));
    if (std::isfinite(yaw)) {
      yaw_unwrapped_ = have_yaw_ ? yaw_unwrapped_ + bridge::WrapAngle(yaw - yaw_unwrapped_) : yaw;
      have_yaw_ = true;
    }
    s.position[ix_] = odom_.x;
    s.position[iy_] = odom_.y;
    s.position[iyaw_] = std::isfinite(yaw) ? yaw_unwrapped_ : yaw;
    const double c = std::cos(s.position[iyaw_]), sn = std::sin(s.position[iyaw_]);
    s.velocity[ix_] = c * odom_.vx - sn * odom_.vy;  // base frame -> W
    s.velocity[iy_] = sn * odom_.vx + c * odom_.vy;
    s.velocity[iyaw_] = odom_.wz;
  }
  for (int i : {iz_, ipitch_, iroll_})
    if (i >= 0) s.position[i] = body_cmd_[i];  // no measured body pose topic: open loop
  out = s;
  last_ = s;
  have_last_ = true;
  return true;
}

void Ros2Backend::Write(const bridge::JointCommandSample& cmd) {
  std::lock_guard<std::mutex> lk(mu_);
  // Arm: the command; on a hold because the state went silent, the last measured position
  // (docs/interfaces.md#ros2).
  for (std::size_t a = 0; a < arm_index_.size(); ++a) {
    const int i = arm_index_[a];
    arm_cmd_[a] = cmd.hold && stale_ && have_last_ && std::isfinite(last_.position[i]) ? last_.position[i]
                                                                                     : cmd.position[i];
  }
  io_.PublishArmCommand(arm_cmd_.data(), static_cast<int>(arm_cmd_.size()));
  if (ix_ >= 0) {
    if (cmd.hold || !have_last_) {
      twist_ = {};
      zero_twist_until_ns_ = SteadyNowNs() + 500'000'000;
    } else {
      zero_twist_until_ns_ = 0;
      const bridge::Pose2 measured{last_.position[ix_], last_.position[iy_], last_.position[iyaw_]};
      const bridge::Pose2 desired{cmd.position[ix_], cmd.position[iy_], cmd.position[iyaw_]};
      const bridge::Twist2 rate{cmd.velocity[ix_], cmd.velocity[iy_], cmd.velocity[iyaw_]};
      twist_ = bridge::TrackBase(measured, desired, rate, options_.gains, options_.base_limits, twist_, cmd.dt_s);
      if (!std::isfinite(twist_.vx) || !std::isfinite(twist_.vy) || !std::isfinite(twist_.wz)) twist_ = {};
    }
    io_.PublishTwist(twist_.vx, twist_.vy, twist_.wz);
  }
  if (iz_ >= 0 || ipitch_ >= 0 || iroll_ >= 0) {
    for (int i : {iz_, ipitch_, iroll_})
      if (i >= 0) body_cmd_[i] = cmd.position[i];
    io_.PublishBodyPose(iz_ >= 0 ? cmd.position[iz_] : 0.0, ipitch_ >= 0 ? cmd.position[ipitch_] : 0.0,
                        iroll_ >= 0 ? cmd.position[iroll_] : 0.0);
  }
}

void Ros2Backend::Idle() {
  std::lock_guard<std::mutex> lk(mu_);
  if (ix_ >= 0 && zero_twist_until_ns_ > 0 && SteadyNowNs() < zero_twist_until_ns_) io_.PublishTwist(0, 0, 0);
}

std::string Ros2Backend::Diagnose() const {
  std::lock_guard<std::mutex> lk(mu_);
  if (!failed_) return "state is fresh";
  const std::string missing = io_.missing_joint();
  std::vector<std::string> parts;
  auto age = [&](const std::string& topic, double a) {
    if (a <= options_.state_timeout_s) return;
    parts.push_back(std::isfinite(a) ? fmt::format("no message on {} for {:.3f} s", topic, a)
                                     : fmt::format("no message on {} yet", topic));
  };
  // The ages at the last failed Read: a later good Read (the robot came back) must not turn the
  // message of the failure into "fresh".
  age(io_.joint_states_topic(), fail_arm_age_s_);
  if (ix_ >= 0) age(io_.odom_topic(), fail_odom_age_s_);
  std::string s = fmt::format("{}", fmt::join(parts, ", "));
  if (!missing.empty()) s += fmt::format(" ({} does not name arm joint '{}')", io_.joint_states_topic(), missing);
  return s + fmt::format(" (state timeout {} s)", options_.state_timeout_s);
}

}  // namespace sweep::daemon
