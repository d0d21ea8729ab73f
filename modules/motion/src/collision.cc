#include "sweep/motion/collision.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "sweep/core/check.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {

using geometry::Vec3;

std::vector<CollisionHit> CheckCollisions(const robot::RobotModel& model, const Trajectory& traj,
                                          const std::vector<Vec3>& scene,
                                          const CollisionCheckConfig& config) {
  SWEEP_THROW_UNLESS(config.margin_m >= 0, "collision margin must be >= 0, got {}", config.margin_m);
  std::vector<CollisionHit> hits;
  const auto& spheres = model.collision_spheres();
  if (scene.empty() || spheres.empty()) return hits;
  double rmax = 0;
  for (const auto& s : spheres) rmax = std::max(rmax, s.radius + config.margin_m);
  const double cell = std::max(rmax, 1e-3);
  auto key = [&](long x, long y, long z) {
    return (static_cast<std::uint64_t>(x & 0x1FFFFF) << 42) |
           (static_cast<std::uint64_t>(y & 0x1FFFFF) << 21) | static_cast<std::uint64_t>(z & 0x1FFFFF);
  };
  auto coord = [&](double v) { return static_cast<long>(std::floor(v / cell)); };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (std::size_t i = 0; i < scene.size(); ++i)
    grid[key(coord(scene[i].x()), coord(scene[i].y()), coord(scene[i].z()))].push_back(static_cast<int>(i));
  robot::KinematicsWorkspace ws(model);
  for (std::size_t k = 0; k < traj.points.size(); ++k) {
    const auto& q = traj.points[k].q;
    SWEEP_THROW_UNLESS(static_cast<int>(q.size()) == model.num_joints(),
                       "trajectory point {} has {} joint values, robot has {}", k, q.size(),
                       model.num_joints());
    robot::ForwardKinematics(model, q.data(), ws);
    for (std::size_t s = 0; s < spheres.size(); ++s) {
      if (std::find(config.ignore_links.begin(), config.ignore_links.end(), spheres[s].link) !=
          config.ignore_links.end())
        continue;
      const Vec3 c = robot::SphereCenter(model, ws, spheres[s]);
      const double r = spheres[s].radius + config.margin_m;
      CollisionHit best{static_cast<int>(k), static_cast<int>(s), -1, 0};
      const long cx = coord(c.x()), cy = coord(c.y()), cz = coord(c.z());
      for (long x = cx - 1; x <= cx + 1; ++x)
        for (long y = cy - 1; y <= cy + 1; ++y)
          for (long z = cz - 1; z <= cz + 1; ++z) {
            auto it = grid.find(key(x, y, z));
            if (it == grid.end()) continue;
            for (int i : it->second) {
              const double depth = r - (scene[static_cast<std::size_t>(i)] - c).norm();
              if (depth > best.depth_m) {
                best.depth_m = depth;
                best.scene_point = i;
              }
            }
          }
      if (best.scene_point >= 0) hits.push_back(best);
    }
  }
  return hits;
}

}  // namespace sweep::motion
