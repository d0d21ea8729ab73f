#pragma once
// sweep.trajectory.v1 (docs/formats.md#trajectory): the whole-body trajectory document that
// sweepd stores and sends, sweep-plan and sweepctl print, and sweep-bridge executes.

#include "sweep/contracts/json.h"
#include "sweep/motion/trajectory.h"

namespace sweep::contracts {

/// sweep.trajectory.v1 of `trajectory` (a point's `clearance` only when finite, `why` only
/// when set, `transits` only when there are any).
Json ToJson(const motion::Trajectory& trajectory);
/// Parses sweep.trajectory.v1; throws sweep::Error (kInvalidArgument) naming the bad field.
motion::Trajectory TrajectoryFromJson(const Json& j);

}  // namespace sweep::contracts
