#pragma once
// Forward kinematics and the analytic geometric Jacobian of a RobotModel. All buffers are
// fixed-size (at most kMaxDof joints), so a call allocates nothing.

#include <Eigen/Core>
#include <array>

#include "sweep/geometry/types.h"
#include "sweep/robot/robot_model.h"

namespace sweep::robot {

using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
/// Geometric Jacobian, 6 x n: rows 0-2 the linear velocity of the frame origin, rows 3-5 the
/// angular velocity, both in the world (root) frame W.
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>;

/// Per-call scratch and results. Build once per model and thread, reuse.
struct KinematicsWorkspace {
  explicit KinematicsWorkspace(const RobotModel& model);
  int n = 0;
  std::array<geometry::Iso3, kMaxDof> X_WJ;  ///< moved frame of joint i in W
  std::array<geometry::Vec3, kMaxDof> a_W;   ///< axis of joint i in W
  geometry::Iso3 X_WE = geometry::Iso3::Identity();  ///< end effector in W
  Jacobian J;                                ///< of the end-effector origin (after ComputeJacobian)
};

/// Fills ws.X_WJ, ws.a_W and ws.X_WE for q (size n). No allocation.
void ForwardKinematics(const RobotModel& model, const double* q, KinematicsWorkspace& ws);
inline void ForwardKinematics(const RobotModel& model, const Eigen::VectorXd& q,
                              KinematicsWorkspace& ws) {
  ForwardKinematics(model, q.data(), ws);
}
/// ws.J for the end-effector origin; call after ForwardKinematics with the same q.
void ComputeJacobian(const RobotModel& model, KinematicsWorkspace& ws);
/// Jacobian (6 x n, same convention) of a point p_W rigidly attached to the frame after joint
/// `body` (-1: root, giving zeros); columns of later joints are zero.
void PointJacobian(const RobotModel& model, const KinematicsWorkspace& ws, int body,
                   const geometry::Vec3& p_W, Jacobian& J);
/// Convenience: X_WE for q (allocates a workspace; not for hot loops).
geometry::Iso3 EndEffectorPose(const RobotModel& model, const Eigen::VectorXd& q);
/// World position of every collision sphere centre for the last ForwardKinematics call.
geometry::Vec3 SphereCenter(const RobotModel& model, const KinematicsWorkspace& ws,
                            const CollisionSphere& s);

}  // namespace sweep::robot
