#pragma once
// The coverage paths a mission plan flies (the trajectory stage's input for a plan): sweepd's
// Trajectory handler and `sweep-plan trajectory --mission` both go through here.

#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"
#include "sweep/planner/mission.h"
#include "sweep/planner/trajectory.h"

namespace sweep::planner {

/// Each surface of `plan.sequence`, in its order, re-planned with the instance's sensor width
/// and floor clearance (no coverage measure): in the path variant the `total` objective chose
/// (the shortest for `transit`), in the orientation it chose (`transit`: from the end nearer the
/// step's entry). Throws sweep::Error
/// naming the plan step (sequence[i]): a surface the instance does not hold, a variant the
/// surface has not or whose name is not the plan's (the coverage stage differs from the one the
/// plan was made with), an empty path, any coverage error, more than `max_waypoints` waypoints
/// together (kInvalidArgument; refused as soon as the bound is passed). Returns kCancelled /
/// kTimeLimit when `stop` fires between surfaces.
Expected<std::vector<PathInput>> MissionPaths(const MissionInstance& instance, const MissionResult& plan,
                                              long max_waypoints, const StopCondition& stop = {});

}  // namespace sweep::planner
