#include "sweep/robot/load.h"

#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace sweep::robot {

RobotModel LoadRobot(const std::string& urdf_path, const RobotLoad& how) {
  RobotModelConfig cfg;
  cfg.ee_link = how.ee;
  RobotModel m = RobotModel::FromUrdfFile(urdf_path, cfg);
  if (how.planar_base) {
    if (m.has_planar_base()) {
      log::Info("{}: the URDF already has a planar base ({}, {}, {})", urdf_path, m.joint(0).name,
                m.joint(1).name, m.joint(2).name);
      SWEEP_THROW_UNLESS(how.mount_height_m == 0, "{}: a mount height ({} m) applies only to a planar base that sweep "
                         "adds; this URDF has its own (put the height in its first joint's origin)", urdf_path,
                         how.mount_height_m);
    } else {
      m.AddPlanarBase(0.5, 1.0, 100.0, how.mount_height_m);
    }
  } else {
    SWEEP_THROW_UNLESS(how.mount_height_m == 0, "{}: a mount height ({} m) needs a planar base added (--planar-base, "
                       "robot_planar_base: true)", urdf_path, how.mount_height_m);
  }
  if (how.body) {
    SWEEP_THROW_UNLESS(m.has_planar_base(), "{}: body degrees of freedom need a planar base (named in the URDF "
                       "or added with --planar-base)", urdf_path);
    m.AddBodyDofs(*how.body);
  }
  return m;
}

RobotModel LoadRobot(const std::string& urdf_path, const std::string& ee, bool planar_base,
                            const BodyDofConfig* body_dofs) {
  RobotLoad how;
  how.ee = ee;
  how.planar_base = planar_base;
  if (body_dofs) how.body = *body_dofs;
  return LoadRobot(urdf_path, how);
}

RobotModel LoadRobot(const std::string& urdf_path, const std::string& ee, bool planar_base) {
  return LoadRobot(urdf_path, ee, planar_base, nullptr);
}

}  // namespace sweep::robot
