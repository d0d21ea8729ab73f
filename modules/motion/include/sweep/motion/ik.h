#pragma once
// Weighted multi-task inverse kinematics for one waypoint (paper eq. 10-11): tool position,
// normal alignment, joint limits and posture, solved by damped least squares
// (Levenberg-Marquardt) with projection onto the joint limits.

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {
class SceneClearance;
class SelfCollision;
}  // namespace sweep::motion

namespace sweep::motion {

/// Where the tool should be: its tip at p_W and its +z (approach) axis along axis_W (unit).
/// Rotation about the axis is free. For a coverage waypoint: p + standoff n, axis -n.
struct ToolTarget {
  geometry::Vec3 p_W = geometry::Vec3::Zero();
  geometry::Vec3 axis_W = geometry::Vec3::UnitZ();
};

struct IkConfig {
  double position_weight = 1.0;       ///< rho_p of eq. (11), per metre
  double axis_weight = 0.2;           ///< rho_a, on the 3-vector (tool z - target axis)
  double posture_gain = 0.05;         ///< null-space pull towards the posture reference per iteration
  double damping = 1e-6;              ///< initial Levenberg-Marquardt damping (m^2)
  int max_iterations = 60;
  double max_step_rad = 0.4;          ///< largest joint change per iteration (rad or m)
  int restart_iterations = 20;        ///< iterations per random restart (fail fast, restart often)
  int max_restarts = 2000;            ///< SolveWithRestarts stops after this many (or its time budget)
  double position_tolerance_m = 1e-4; ///< "reached": pos_err <= this (0.1 mm)
  double angle_tolerance_rad = 1.7453292519943295e-3;  ///< and ang_err <= this (0.1 deg)
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

struct IkResult {
  bool reached = false;
  double pos_err = 0;   ///< |p_tool - p_target| (m)
  double ang_err = 0;   ///< angle between tool z and the target axis (rad)
  double cost = 0;      ///< weighted squared residual of eq. (10)
  int iterations = 0;
  int restarts = 0;     ///< random restarts used (SolveWithRestarts)
  /// Smallest clearance to the scene (m) when the solver has one (SetClearance), else +inf;
  /// with a self check alone (SetSelfCheck), the overlap (< 0) of a self-colliding result.
  double clearance = std::numeric_limits<double>::infinity();
  int clearance_sphere = -1;  ///< the sphere closest to the scene
  /// Reached and not inside the scene (nor inside itself).
  bool ok() const { return reached && clearance >= 0; }
};

/// Bit i set: joint i may move.
using JointMask = std::uint32_t;
inline JointMask AllJoints(int n) { return n >= 32 ? ~0u : ((1u << n) - 1u); }

/// Solver state for one model; reuse across waypoints (no allocation per call).
class IkSolver {
 public:
  IkSolver(const robot::RobotModel& model, const IkConfig& config);

  /// Refines q (size n, in place; warm start) towards `target`, moving only the joints in
  /// `active`; q stays within the position limits. `q_posture` (size n or null) is the
  /// posture reference pulled towards in the task's null space.
  IkResult Solve(const ToolTarget& target, double* q, JointMask active,
                 const double* q_posture = nullptr);
  /// Random restarts of the active bounded and continuous joints until reached, `max_restarts`
  /// are used or `time_budget_s` is spent (<= 0: no time bound); q holds the best solution found. Prismatic joints with a range
  /// wider than 2 m (a planar base) keep their value.
  IkResult SolveWithRestarts(const ToolTarget& target, double* q, JointMask active,
                             std::mt19937& rng, double time_budget_s,
                             const double* q_posture = nullptr, int max_restarts = -1);
  /// Errors of q against target (one forward kinematics pass).
  IkResult Evaluate(const ToolTarget& target, const double* q);

  /// The weighted task residual r (6) of eq. (11) at q and its Jacobian (6 x n, all joints).
  void ResidualAndJacobian(const ToolTarget& target, const double* q,
                           Eigen::Matrix<double, 6, 1>& r, Eigen::MatrixXd& J);

  /// From now on solutions also keep the robot `margin` (m) clear of the scene where the task
  /// leaves room (a null-space push), and results carry their clearance; nullptr: no scene.
  /// `clearance` must outlive the solver's use of it.
  void SetClearance(const SceneClearance* clearance, double margin);
  const SceneClearance* clearance() const { return clearance_; }
  double clearance_margin() const { return margin_; }
  /// Without a scene: results that would put two of the robot's bodies into each other are
  /// judged once per solve (not ok(), clearance = the overlap), so that restarts and the
  /// planner's fallbacks look further; the iterations do not see it (in the merit, the body
  /// pairs made planning 5x slower). Ignored while a clearance is set (it checks them).
  /// `self` must outlive the solver's use of it; nullptr: off.
  void SetSelfCheck(const SelfCollision* self);

  const IkConfig& config() const { return config_; }
  const robot::RobotModel& model() const { return model_; }

 private:
  const robot::RobotModel& model_;
  IkConfig config_;
  robot::KinematicsWorkspace ws_;
  const SceneClearance* clearance_ = nullptr;
  const SelfCollision* self_check_ = nullptr;
  double margin_ = 0;
  /// The clearance of the result at the configuration of ws_ (SetClearance, SetSelfCheck).
  void Judge(const ToolTarget& target, IkResult& res) const;
  IkResult Solve(const ToolTarget& target, double* q, JointMask active, const double* q_posture,
                 int max_iterations);
  double Residual(const ToolTarget& t, Eigen::Matrix<double, 6, 1>& r) const;
};

}  // namespace sweep::motion
