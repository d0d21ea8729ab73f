#pragma once
// Planned against performed (docs/formats.md#execution): what an execution covered of each
// surface of its plan, measured on the tool positions of the trajectory's waypoints and on
// those of the joint samples the bridge measured, both by this robot's forward kinematics.

#include <optional>
#include <string>
#include <vector>

#include "sweep/contracts/execution.h"
#include "sweep/geometry/types.h"
#include "sweep/motion/trajectory.h"
#include "sweep/planner/mission.h"
#include "sweep/robot/robot_model.h"

namespace sweep::planner {

struct SurfaceExecution {
  std::string surface;
  double planned = 0;          ///< coverage of the planned waypoints' tool positions, 0..1
  double performed = 0;        ///< coverage of the performed tool path, 0..1 (0: under 2 samples on it)
  double planned_max_gap = 0;  ///< m
};

struct ExecutionComparison {
  std::vector<SurfaceExecution> surfaces;  ///< per surface of the plan the trajectory flies
  std::vector<geometry::Vec3> planned_path;    ///< the tool at every trajectory point
  std::vector<geometry::Vec3> performed_path;  ///< the tool at the samples, at most every 1/20 s
  std::optional<geometry::Vec3> end_effector;  ///< the tool at the last sample
  std::size_t performed_samples = 0;
};

/// Compares `performed` (samples in `model`'s joint order) with `trajectory`, per surface of
/// `instance` (null: the plan is unknown, no coverage measured). Each surface's paths are
/// those of its waypoints' time span, broken at its lifts (the transfer between two pieces of a
/// surface leaves no footprint, planned or performed), and measured at the instance's sensor
/// width. Throws sweep::Error (kInvalidArgument) for samples with another number of joints.
ExecutionComparison CompareExecution(const robot::RobotModel& model, const motion::Trajectory& trajectory,
                                     const std::vector<contracts::BridgeResult::Sample>& performed,
                                     const MissionInstance* instance);

}  // namespace sweep::planner
