#pragma once
// Final collision check of a trajectory: the robot's collision spheres against a scene given
// as points (a reconstructed cloud or sampled surface meshes), through a uniform hash grid.

#include <vector>

#include "sweep/geometry/types.h"
#include "sweep/motion/trajectory.h"

namespace sweep::motion {

struct CollisionCheckConfig {
  double margin_m = 0.0;        ///< spheres inflated by this
  /// Spheres of these links are skipped (e.g. the probe, which touches the surface).
  std::vector<std::string> ignore_links = {"probe_tip"};
};

struct CollisionHit {
  int point = 0;                ///< trajectory point index
  int sphere = 0;               ///< index into RobotModel::collision_spheres()
  int scene_point = 0;          ///< index into the scene points
  double depth_m = 0;           ///< penetration (radius + margin - distance)
};

/// Every (trajectory point, sphere) that has a scene point inside it (the deepest one).
std::vector<CollisionHit> CheckCollisions(const robot::RobotModel& model, const Trajectory& traj,
                                          const std::vector<geometry::Vec3>& scene,
                                          const CollisionCheckConfig& config = {});

}  // namespace sweep::motion
