#pragma once
// Loading the whole-body model of a robot from its URDF as sweepd, sweep-bridge and sweep-plan
// do: the end effector chosen, a planar base and body degrees of freedom added on request.

#include <optional>
#include <string>

#include "sweep/robot/robot_model.h"

namespace sweep::robot {

/// How a URDF becomes the whole-body model (sweepd's and sweep-bridge's robot_* keys,
/// sweep-plan trajectory's flags).
struct RobotLoad {
  std::string ee;                  ///< end-effector link; empty: probe_tip, else the deepest leaf
  bool planar_base = false;        ///< add base_x, base_y, base_yaw unless the URDF has them
  double mount_height_m = 0;       ///< with an added planar base: the URDF's root this high above it
  std::optional<BodyDofConfig> body;  ///< add base_z, base_pitch, base_roll (needs a planar base)
};
/// Throws naming the URDF when the options do not fit it (body DoFs without a planar base, a
/// mount height without an added planar base).
RobotModel LoadRobot(const std::string& urdf_path, const RobotLoad& how);
/// Reads a URDF; `ee` empty picks the default (probe_tip, else the deepest leaf). With
/// `planar_base` the base joints are added unless the URDF already has them.
RobotModel LoadRobot(const std::string& urdf_path, const std::string& ee, bool planar_base);
/// The same, and with `body_dofs` the body's height, pitch and roll are added after the planar
/// base (docs/formats.md#trajectory); throws when the robot has no planar base.
RobotModel LoadRobot(const std::string& urdf_path, const std::string& ee, bool planar_base,
                            const BodyDofConfig* body_dofs);

}  // namespace sweep::robot
