#pragma once
// Trajectory mode (paper section II-C-2, eq. 12-14): the whole time-indexed joint trajectory
// optimised at once. Costs: tool pose targets (the equality constraints h of eq. 13 as
// weighted residuals), second-order smoothness (finite-difference joint accelerations),
// velocity and base-motion penalties; joint position and velocity limits (g of eq. 14) as
// penalties with a margin, raised until satisfied, then verified and, if needed, enforced by
// clamping and retiming. With a scene (TrajOptProblem::clearance), a clearance hinge per
// point: w (margin - d) over every checked collision sphere closer than the margin to the
// scene, over the robot's own body pairs closer than it to each other, and over the tool's
// spheres away from the waypoints served (one residual per point, the root of their sum of
// squares). Solved by Levenberg-Marquardt (Gauss-Newton) on the block-banded
// normal equations with our banded Cholesky (banded.h): O(N n^3) per iteration.

#include <optional>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/ik.h"

namespace sweep::motion {

struct TrajOptConfig {
  double position_weight = 1000;      ///< 1/m, on the tool position residual
  double axis_weight = 100;           ///< on the 3-vector (tool z - target axis)
  double acceleration_weight = 0.3;   ///< s^2/rad (or s^2/m), on every joint's acceleration
  double velocity_weight = 0.01;      ///< s/rad, on every joint's velocity
  double base_velocity_weight = 1.0;  ///< s/m, extra on the planar base (the base-motion penalty)
  double limit_weight = 1e3;          ///< initial penalty weight on limit excess
  double position_margin = 1e-3;      ///< limits tightened by this inside the optimisation (rad, m)
  double velocity_margin = 0.02;      ///< velocity limits tightened by this fraction
  int max_iterations = 25;            ///< Gauss-Newton iterations per penalty round
  int penalty_rounds = 4;             ///< limit weight x10 per round while violated
  double relative_tolerance = 1e-5;   ///< stop when the cost decreases by less than this fraction
  bool ignore_last_joint = false;     ///< keep the last joint at its initial values
  /// After the penalty rounds every target point still off its target by more than these is
  /// polished by damped least-squares iterations (arm joints first, then all), which moves it
  /// by about the remaining error only; <= 0 disables the polish.
  double polish_position_tolerance_m = 1e-4;
  double polish_angle_tolerance_rad = 1.7453292519943295e-3;
  /// With TrajOptProblem::clearance: the clearance hinge's weight (1/m) and margin (m). The
  /// polish keeps the margin too (the IK's clearance push and merit).
  double clearance_weight = 300;
  double clearance_margin_m = 0.03;
  double tool_margin_m = 0.01;
  std::vector<std::string> Validate() const;
};

/// N time-indexed points: times (s, strictly increasing), initial configurations and, where
/// the point serves a waypoint, its tool target.
struct TrajOptProblem {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q;
  std::vector<std::optional<ToolTarget>> target;
  /// The scene and self-collision check (not owned; null: no clearance term).
  const SceneClearance* clearance = nullptr;
  /// Per point (empty, or N lists): the waypoints it serves, near which the tool may touch the
  /// scene (SceneClearance::ToolClearance); elsewhere the tool's spheres keep
  /// TrajOptConfig::tool_margin_m by the same hinge.
  std::vector<std::vector<geometry::Vec3>> served;
  /// Per point (empty, or N flags): kept at its initial configuration (a collision-checked
  /// transfer, whose long steps the point-wise clearance term would not protect).
  std::vector<bool> fixed;
};

struct TrajOptResult {
  std::vector<Eigen::VectorXd> q;
  std::vector<double> t;              ///< equal to the input unless retimed
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
  double max_violation_before_projection = 0;  ///< position/velocity limit excess before the
                                               ///< final clamp/retime (rad, m, rad/s, m/s)
  int polished = 0;                   ///< target points moved by the final polish
  bool retimed = false;               ///< some steps were lengthened to meet velocity limits
  bool stopped = false;               ///< the stop condition fired; q is the best so far
};

/// The optimised cost at the stacked configurations x (N n) with limit weight `limit_weight`,
/// and its gradient when `gradient` is non-null (for derivative tests).
double TrajOptCost(const robot::RobotModel& model, const TrajOptProblem& problem,
                   const TrajOptConfig& config, const Eigen::VectorXd& x, double limit_weight,
                   Eigen::VectorXd* gradient = nullptr);

/// Throws sweep::Error for sizes that disagree, non-increasing t or NaN.
TrajOptResult OptimizeTrajectory(const robot::RobotModel& model, const TrajOptProblem& problem,
                                 const TrajOptConfig& config, const StopCondition& stop = {});

}  // namespace sweep::motion
