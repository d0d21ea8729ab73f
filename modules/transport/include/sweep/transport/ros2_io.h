#pragma once
// The ROS 2 robot interface of sweep-bridge's ros2 backend (docs/interfaces.md#ros2) over plain
// Cyclone DDS: ROS 2 topic and type names, classic CDR (XCDR1), no ROS 2 installation needed.
//
//   rt/<ns>/<controller>/commands  std_msgs::msg::dds_::Float64MultiArray_  written (RELIABLE, KEEP_LAST 1)
//   rt/<ns>/cmd_vel                geometry_msgs::msg::dds_::Twist_         written (RELIABLE, KEEP_LAST 1)
//   rt/<ns>/body_pose              geometry_msgs::msg::dds_::Pose_          written (robots with body DoFs)
//   rt/<ns>/joint_states           sensor_msgs::msg::dds_::JointState_      read (BEST_EFFORT, KEEP_LAST 1)
//   rt/<ns>/odom                   nav_msgs::msg::dds_::Odometry_           read (BEST_EFFORT, KEEP_LAST 1)
//
// No DDS type in this header. Thread-safe; the calls allocate nothing once warmed up (the
// joint-name match is cached while the robot keeps sending the same names).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sweep/transport/participant.h"

namespace sweep::transport {

struct Ros2IoOptions {
  std::string ns;                                          ///< "" or "robot_a" (no slashes at the ends)
  std::string controller = "forward_position_controller";  ///< ros2_control controller name
  std::vector<std::string> arm_joints;                     ///< command order, matched by name in joint_states
  bool body_pose = false;                                  ///< create the body_pose writer
  bool odometry = true;                                    ///< read odom (robots with a mobile base)
};

/// The newest arm state, in arm_joints order.
struct Ros2ArmState {
  std::int64_t received_ns = 0;  ///< steady clock at arrival, ns (0: none yet)
  std::int64_t stamp_ns = 0;     ///< the message's header stamp, ns
  std::vector<double> position, velocity;  ///< sized arm_joints (velocity 0 where the robot sends none)
};

/// The newest odometry: base pose in the odom frame, twist in the base (child) frame.
struct Ros2Odometry {
  std::int64_t received_ns = 0;
  double x = 0, y = 0, z = 0;
  double qx = 0, qy = 0, qz = 0, qw = 1;
  double vx = 0, vy = 0, wz = 0;
};

class Ros2RobotIo {
 public:
  /// Throws sweep::Error(kInvalidArgument) for an empty joint list or a namespace/controller
  /// that is not a valid ROS name.
  Ros2RobotIo(Participant& participant, const Ros2IoOptions& options);
  ~Ros2RobotIo();
  Ros2RobotIo(const Ros2RobotIo&) = delete;
  Ros2RobotIo& operator=(const Ros2RobotIo&) = delete;

  /// The DDS topic names ("rt/...") for messages.
  std::string commands_topic() const;
  std::string cmd_vel_topic() const;
  std::string body_pose_topic() const;
  std::string joint_states_topic() const;
  std::string odom_topic() const;

  /// One position per arm joint, in arm_joints order.
  void PublishArmCommand(const double* q, int n);
  /// Base-frame velocity (linear.x, linear.y, angular.z); the rest zero.
  void PublishTwist(double vx, double vy, double wz);
  /// Body height offset (m) and pitch, roll (rad) relative to the nominal stance.
  void PublishBodyPose(double z, double pitch, double roll);

  /// Takes what arrived and fills `out` with the newest complete arm state (every arm joint
  /// named in it). False when none has arrived yet. `out` keeps its capacity.
  bool LatestArm(Ros2ArmState& out);
  /// The newest odometry; false when none has arrived yet.
  bool LatestOdometry(Ros2Odometry& out);
  /// Joint names of the newest joint_states message that lacked an arm joint ("" if none).
  std::string missing_joint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::transport
