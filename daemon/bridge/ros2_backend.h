#pragma once
// The ros2 backend of sweep-bridge (docs/interfaces.md#ros2): a ROS 2 robot on the same DDS
// domain, driven without any ROS 2 on this side. Arm joints: position commands to a
// ros2_control forward position controller, measured from joint_states. Planar base
// (base_x, base_y, base_yaw): the planned motion becomes a body-frame cmd_vel by
// bridge::TrackBase with feedback on odom. Body DoFs (base_z, base_pitch, base_roll): body_pose.
// When joint_states or odom is older than state_timeout_s, Read fails and Diagnose() names
// the silent topic; the streaming loop then holds (zero cmd_vel, the last measured arm position).

#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "sweep/bridge/backend.h"
#include "sweep/bridge/base_tracking.h"
#include "sweep/bridge/limits.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/ros2_io.h"

namespace sweep::daemon {

struct Ros2BackendOptions {
  std::string ns;                                          ///< ros2.namespace
  std::string controller = "forward_position_controller";  ///< ros2.controller
  std::vector<std::string> arm_joints;                     ///< ros2.arm_joints; empty: the model's non-base joints
  double state_timeout_s = 0.1;                            ///< ros2.state_timeout_s
  bridge::BaseTrackingGains gains;                         ///< ros2.base_gains
  bridge::BaseLimits base_limits;                          ///< base_limits
  /// Every problem at once, against the model (unknown or repeated arm joints, a base joint
  /// named as an arm joint, timeout not in (0, 10] s, bad gains).
  std::vector<std::string> Validate(const robot::RobotModel& model) const;
};

class Ros2Backend final : public bridge::RobotBackend {
 public:
  /// Throws sweep::Error(kInvalidArgument) listing every problem of `options`.
  Ros2Backend(transport::Participant& participant, const robot::RobotModel& model, Ros2BackendOptions options);

  std::string_view name() const override { return "ros2"; }
  const std::vector<std::string>& joint_names() const override { return names_; }
  bool Read(bridge::JointStateSample& out) override;
  void Write(const bridge::JointCommandSample& cmd) override;
  std::string Diagnose() const override;
  /// Repeats the zero cmd_vel for 0.5 s after every hold (a lost zero must not leave the base
  /// moving: the command writer is reliable, but a best-effort reader may drop it).
  void Idle() override;

  const transport::Ros2RobotIo& io() const { return io_; }
  const Ros2BackendOptions& options() const { return options_; }

 private:
  Ros2BackendOptions options_;
  std::vector<std::string> names_;
  int n_ = 0;
  int ix_ = -1, iy_ = -1, iyaw_ = -1, iz_ = -1, ipitch_ = -1, iroll_ = -1;  ///< base joints in model order
  std::vector<int> arm_index_;  ///< model index of each arm joint (command order)
  transport::Ros2RobotIo io_;
  mutable std::mutex mu_;
  transport::Ros2ArmState arm_;
  transport::Ros2Odometry odom_;
  double yaw_unwrapped_ = 0;
  bool have_yaw_ = false;
  bridge::JointStateSample last_{};  ///< newest good measurement (model order)
  bool have_last_ = false;
  std::vector<double> arm_cmd_;
  bridge::Twist2 twist_;
  bool stale_ = true;                     ///< the last Read failed (a hold then keeps the measured arm)
  double fail_arm_age_s_ = INFINITY, fail_odom_age_s_ = INFINITY;  ///< state ages at the last failed Read
  bool failed_ = false;                   ///< a Read has failed (Diagnose reports the last failure)
  std::int64_t zero_twist_until_ns_ = 0;  ///< Idle repeats the zero cmd_vel until then
  std::array<double, robot::kMaxDof> body_cmd_{};  ///< body DoFs: measured = commanded (no topic)
};

}  // namespace sweep::daemon
