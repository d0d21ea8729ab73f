#pragma once
// Where the daemons find files that ship with sweep.
#include <string>

namespace sweep::daemon {
/// The default robot's URDF (config/robots/quadruped_gen3.urdf), found beside the executable
/// when installed (../share/sweep/config) or in the build tree (../../config); "" if absent.
std::string DefaultRobotUrdf();
}  // namespace sweep::daemon
