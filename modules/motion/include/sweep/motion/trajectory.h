#pragma once
// The whole-body trajectory: the domain type shared by the planner, the bridge and the daemon
// (its JSON form is sweep.trajectory.v1, docs/formats.md#trajectory).

#include <limits>
#include <string>
#include <vector>

#include "sweep/robot/robot_model.h"

namespace sweep::motion {

/// One time-indexed joint state with the task errors of paper Fig. 8.
struct TrajectoryPoint {
  double t = 0;                 ///< s from the start, strictly increasing
  std::vector<double> q;        ///< joint positions in Trajectory::joints order (rad, m)
  int waypoint = -1;            ///< index into `surface`'s path waypoints, -1 on transfers
  std::string surface;          ///< surface id, "" on transits between surfaces
  double pos_err = 0, ang_err = 0, limit_violation = 0;  ///< m, rad, rad or m
  bool reached = false;         ///< pos_err and ang_err within the configured tolerances
  std::string why;              ///< for an unreached waypoint: what was missed and by how much
  /// Smallest distance (m) of the robot's checked collision geometry to the scene
  /// (docs/formats.md#obstacle-scene); NaN when planned without a scene.
  double clearance = std::numeric_limits<double>::quiet_NaN();
};

/// One transfer between configurations, as planned (docs/formats.md#obstacle-scene).
struct TransitRecord {
  int point = 0;                ///< index of the trajectory point the transfer arrives at
  std::string planner;          ///< "straight", "rrtconnect", ...
  bool solved = true;           ///< false: no collision-free path; the robot holds instead
  double seconds = 0, length = 0, base_length_m = 0;
  int vertices = 2;
  std::string failure;
};

struct Trajectory {
  std::string robot, mode, ee;
  std::vector<std::string> joints;
  double seconds = 0;           ///< planning time
  std::vector<TrajectoryPoint> points;
  std::vector<TransitRecord> transits;  ///< empty unless planned with a scene
};

/// Checks t strictly increasing, no NaN, q size == joints size, positions within limits and
/// speeds within velocity limits; returns a list of problems (empty = ok).
std::vector<std::string> ValidateTrajectory(const Trajectory&, const robot::RobotModel&);

/// Largest violation of the position limits by q (0 inside), in the joint's unit.
double PositionLimitViolation(const robot::RobotModel& model, const std::vector<double>& q);

/// Summary figures of a trajectory (for benchmarks, reports and tests).
struct TrajectoryMetrics {
  int points = 0, waypoints = 0, unreached = 0;
  double duration_s = 0;
  double max_pos_err = 0, rms_pos_err = 0, max_ang_err = 0, rms_ang_err = 0;  ///< waypoints only
  double max_limit_violation = 0;
  double max_speed_ratio = 0;   ///< max over steps and joints of |dq/dt| / velocity limit
  double rms_velocity = 0, rms_acceleration = 0, rms_jerk = 0;  ///< finite differences, all joints
  double max_joint_step = 0;    ///< largest |q_{k+1} - q_k| over arm joints (rad)
  double base_travel_m = 0;     ///< sum of base x-y steps (planar base only)
  int base_moves = 0;           ///< steps in which the base moved by more than 1 mm
  /// Smallest clearance over all points (NaN without a scene) and points below zero.
  double min_clearance = std::numeric_limits<double>::quiet_NaN();
  int negative_clearance_points = 0;
  /// Time spent arriving at transfer points (waypoint -1), s.
  double transfer_s = 0;
  /// Largest arm-joint step (rad) between consecutive waypoints of one surface (no transfer
  /// between them): the "no reconfiguration in the middle of a sweep" figure.
  double max_sweep_joint_step = 0;
};
TrajectoryMetrics ComputeMetrics(const Trajectory& traj, const robot::RobotModel& model);

}  // namespace sweep::motion
