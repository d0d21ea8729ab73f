#pragma once
// One-step whole-body motion (paper section II-C-1, eq. 10-11): a weighted multi-task IK per
// waypoint, warm-started from the previous solution. The base stays still while the arm alone
// reaches with a cost under the threshold (the paper's base-position constraint); otherwise the
// base is re-placed behind the next stretch of path, facing it, and then freed.

#include <random>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/motion/ik.h"

namespace sweep::motion {

struct OneStepConfig {
  IkConfig ik;
  /// Arm-only solutions are accepted while reached and their cost (eq. 10) is below this.
  double base_lock_cost = 1e-8;
  /// The last joint (the wrist roll about the tool axis) is kept fixed (the paper's 5-DoF arm).
  bool ignore_last_joint = false;
  /// Base re-placement looks at the next stretch of path up to this length (m) ...
  double lookahead_m = 1.2;
  /// ... and at most this many waypoints.
  int lookahead_max = 120;
  /// Horizontal distances (m) from the base origin to the stretch tried when re-placing.
  std::vector<double> base_distances_m = {0.45, 0.6, 0.75, 0.35, 0.9};
  /// Arm-only random restarts tried before the base is re-placed.
  int arm_restarts = 20;
  /// Random-restart budget per waypoint when warm starts fail (s).
  double restart_budget_s = 0.005;
  unsigned seed = 7;
  std::vector<std::string> Validate() const;
};

/// Per-waypoint outcome.
struct OneStepPoint {
  Eigen::VectorXd q;
  IkResult ik;
  bool base_moved = false;  ///< the base was re-placed before this waypoint
};

/// Stateful one-step planner: Plan() continues from the configuration it ended with, so
/// several surfaces are planned in sequence.
class OneStepPlanner {
 public:
  OneStepPlanner(const robot::RobotModel& model, const OneStepConfig& config);

  /// Plans `targets` in order starting from q_start (size n). Returns one point per target;
  /// unreached targets have ik.reached = false (q is the best effort, within limits), and the
  /// next target warm-starts from the last reached solution. Stops early (fewer points) when
  /// `stop` fires.
  std::vector<OneStepPoint> Plan(const std::vector<ToolTarget>& targets,
                                 const Eigen::VectorXd& q_start, const StopCondition& stop = {});

  /// One waypoint: solves targets[i] warm-started from q (the robot's configuration before it;
  /// the rest of `targets` is the lookahead of a base re-placement). On success q becomes the
  /// solution; otherwise q is left as it was, so the caller decides where the robot stands.
  OneStepPoint Step(const std::vector<ToolTarget>& targets, std::size_t i, Eigen::VectorXd& q);

  /// The posture reference: the start configuration's arm with the base wherever it is.
  const Eigen::VectorXd& posture() const { return posture_; }
  IkSolver& ik() { return ik_; }

 private:
  const robot::RobotModel& model_;
  OneStepConfig config_;
  IkSolver ik_;
  std::mt19937 rng_;
  Eigen::VectorXd posture_;
  JointMask arm_mask_ = 0, all_mask_ = 0;

  /// Tries base poses facing the stretch from `i`; on success q is the solution at i.
  bool PlaceBase(const std::vector<ToolTarget>& targets, std::size_t i, Eigen::VectorXd& q,
                 IkResult& res);
};

}  // namespace sweep::motion
