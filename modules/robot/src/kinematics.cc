#include "sweep/robot/kinematics.h"

#include <cmath>

namespace sweep::robot {

using geometry::Iso3;
using geometry::Mat3;
using geometry::Vec3;

KinematicsWorkspace::KinematicsWorkspace(const RobotModel& model) : n(model.num_joints()) {
  for (auto& X : X_WJ) X.setIdentity();
  for (auto& a : a_W) a.setZero();
  J.setZero(6, n);
}

namespace {

// Rotation by angle q about the unit axis a (Rodrigues).
inline Mat3 AxisRotation(const Vec3& a, double q) {
  const double c = std::cos(q), s = std::sin(q), v = 1 - c;
  Mat3 R;
  R << c + a.x() * a.x() * v, a.x() * a.y() * v - a.z() * s, a.x() * a.z() * v + a.y() * s,
      a.y() * a.x() * v + a.z() * s, c + a.y() * a.y() * v, a.y() * a.z() * v - a.x() * s,
      a.z() * a.x() * v - a.y() * s, a.z() * a.y() * v + a.x() * s, c + a.z() * a.z() * v;
  return R;
}

}  // namespace

void ForwardKinematics(const RobotModel& model, const double* q, KinematicsWorkspace& ws) {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  const int n = model.num_joints();
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joint(i);
    p += R * j.X_PJ.translation();
    R = R * j.X_PJ.linear();
    ws.a_W[static_cast<std::size_t>(i)] = R * j.axis;
    if (j.type == JointType::kRevolute) {
      R = R * AxisRotation(j.axis, q[i]);
    } else {
      p += ws.a_W[static_cast<std::size_t>(i)] * q[i];
    }
    Iso3& X = ws.X_WJ[static_cast<std::size_t>(i)];
    X.linear() = R;
    X.translation() = p;
  }
  ws.X_WE.translation() = p + R * model.X_LE().translation();
  ws.X_WE.linear() = R * model.X_LE().linear();
}

void PointJacobian(const RobotModel& model, const KinematicsWorkspace& ws, int body,
                   const Vec3& p_W, Jacobian& J) {
  const int n = model.num_joints();
  J.setZero(6, n);
  for (int i = 0; i <= body && i < n; ++i) {
    const Vec3& a = ws.a_W[static_cast<std::size_t>(i)];
    if (model.joint(i).type == JointType::kRevolute) {
      J.block<3, 1>(0, i) = a.cross(p_W - ws.X_WJ[static_cast<std::size_t>(i)].translation());
      J.block<3, 1>(3, i) = a;
    } else {
      J.block<3, 1>(0, i) = a;
    }
  }
}

void ComputeJacobian(const RobotModel& model, KinematicsWorkspace& ws) {
  PointJacobian(model, ws, model.num_joints() - 1, ws.X_WE.translation(), ws.J);
}

Iso3 EndEffectorPose(const RobotModel& model, const Eigen::VectorXd& q) {
  KinematicsWorkspace ws(model);
  ForwardKinematics(model, q.data(), ws);
  return ws.X_WE;
}

Vec3 SphereCenter(const RobotModel& model, const KinematicsWorkspace& ws, const CollisionSphere& s) {
  (void)model;
  if (s.body < 0) return s.center;
  return ws.X_WJ[static_cast<std::size_t>(s.body)] * s.center;
}

}  // namespace sweep::robot
