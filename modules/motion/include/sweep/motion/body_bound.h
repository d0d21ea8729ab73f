#pragma once
// A sphere around a body's collision spheres, for skipping a whole body in clearance and
// self-collision queries (SceneClearance, SelfCollision).

#include <algorithm>
#include <map>
#include <vector>

#include "sweep/robot/kinematics.h"
#include "sweep/robot/robot_model.h"

namespace sweep::motion {

struct BodyBound {
  int body = -1;                                   ///< the joint whose motion moves it; -1 the root
  geometry::Vec3 center = geometry::Vec3::Zero();  ///< in the body frame (the spheres' centroid)
  double radius = 0;                               ///< encloses every sphere of `spheres`
  std::vector<int> spheres;                        ///< indices into RobotModel::collision_spheres()
};

/// One bound per body over the spheres `ids`, in body order (the root first).
inline std::vector<BodyBound> BoundBodies(const robot::RobotModel& model, const std::vector<int>& ids) {
  const auto& spheres = model.collision_spheres();
  std::map<int, std::vector<int>> by_body;
  for (int i : ids) by_body[spheres[static_cast<std::size_t>(i)].body].push_back(i);
  std::vector<BodyBound> out;
  for (auto& [body, idx] : by_body) {
    BodyBound b{body, geometry::Vec3::Zero(), 0.0, std::move(idx)};
    for (int i : b.spheres) b.center += spheres[static_cast<std::size_t>(i)].center;
    b.center /= static_cast<double>(b.spheres.size());
    for (int i : b.spheres) {
      const auto& s = spheres[static_cast<std::size_t>(i)];
      b.radius = std::max(b.radius, (s.center - b.center).norm() + s.radius);
    }
    out.push_back(std::move(b));
  }
  return out;
}

/// The bound's centre in W for the configuration of the last ForwardKinematics(ws) call.
inline geometry::Vec3 BoundCenter(const robot::KinematicsWorkspace& ws, const BodyBound& b) {
  return b.body < 0 ? b.center : ws.X_WJ[static_cast<std::size_t>(b.body)] * b.center;
}

}  // namespace sweep::motion
