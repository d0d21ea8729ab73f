// Fuzz target `urdf`: a robot description as sweep-plan, sweepd and sweep-bridge load it
// (robot::LoadRobot: urdfdom, the collision model, the planar base and body joints added).
#include "fuzz_util.h"
#include "sweep/robot/load.h"
#include "sweep/planner/trajectory.h"
#include "sweep/robot/robot_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sweep::fuzz::WriteScratch("robot.urdf", data, size);
  sweep::fuzz::Accepting([&] { (void)sweep::robot::LoadRobot(path, "", false); });
  sweep::fuzz::Accepting([&] {
    const sweep::robot::BodyDofConfig body;
    (void)sweep::robot::LoadRobot(path, "", true, &body);
  });
  return 0;
}
