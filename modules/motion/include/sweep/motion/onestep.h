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
  /// Where the arm can no longer follow the path, this many random arm configurations (and the
  /// posture reference) are tried as its new start; the one that then follows the path longest
  /// is kept. 0: no reconfiguration of the arm, the base is re-placed at once.
  int arm_restarts = 20;
  /// A reconfiguration of the arm that follows at least this many waypoints is taken without
  /// looking for a new base pose; a shorter one only when no base pose follows twice as far.
  int keep_arm_stretch = 40;
  /// Random arm starts tried (besides the posture) at each candidate base pose of the map.
  int placement_seeds = 3;
  /// Random restarts per waypoint when warm starts fail: a count, so that the plan does not
  /// depend on how busy the machine is ...
  int waypoint_restarts = 48;
  /// ... and an outer bound in seconds (0: none).
  double restart_budget_s = 0.0;
  unsigned seed = 7;
  /// With a reachability map (SetReachabilityMap), base poses are searched on a grid of this
  /// spacing (m) around the waypoint, within the map's reach radius, ...
  double map_grid_m = 0.1;
  /// ... at this many headings, ...
  int map_yaws = 16;
  /// ... scored by how many consecutive waypoints (at most this many; also the longest stretch
  /// a new arm start is judged on) the map says the arm then reaches, ...
  int map_lookahead_max = 400;
  /// ... and the best this many (clear of the scene at the trunk) are confirmed by IK.
  int map_candidates = 8;
  std::vector<std::string> Validate() const;
};

/// Per-waypoint outcome.
struct OneStepPoint {
  Eigen::VectorXd q;
  IkResult ik;
  bool base_moved = false;  ///< the base was re-placed before this waypoint
  /// When not reached and the map was used: why no base pose serves the waypoint.
  std::string why;
};

class ReachabilityMap;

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
  /// Base re-placement searches base poses with this map (nullptr: the facing heuristic alone).
  /// The map must outlive the planner's use of it.
  void SetReachabilityMap(const ReachabilityMap* map) { map_ = map; }
  /// Base placements made so far, and how many of them came from the map.
  int placements() const { return placements_; }
  int map_placements() const { return map_placements_; }

 private:
  const robot::RobotModel& model_;
  OneStepConfig config_;
  IkSolver ik_;
  std::mt19937 rng_;
  Eigen::VectorXd posture_;
  JointMask arm_mask_ = 0, all_mask_ = 0;
  const ReachabilityMap* map_ = nullptr;
  int placements_ = 0, map_placements_ = 0;
  std::string why_;  ///< set by PlaceBaseFromMap when no base pose serves the waypoint
  bool map_unreachable_ = false;  ///< the map's last search found no base pose reaching it at all

  /// Tries base poses facing the stretch from `i`; on success q is the solution at i.
  bool PlaceBase(const std::vector<ToolTarget>& targets, std::size_t i, Eigen::VectorXd& q,
                 IkResult& res);
  /// The same with base poses searched on the reachability map.
  bool PlaceBaseFromMap(const std::vector<ToolTarget>& targets, std::size_t i, Eigen::VectorXd& q,
                        IkResult& res);
  /// Continuous joints of q (the base's heading among them) moved by whole turns to within pi
  /// of ref.
  void NearestTurns(Eigen::VectorXd& q, const Eigen::VectorXd& ref) const;
  /// The arm alone towards t from q (in place), the body drifting to its middle.
  IkResult Follow(const ToolTarget& t, Eigen::VectorXd& q);
  /// The best arm start at waypoint i with the base of `from`: (at_new_base: from's own arm
  /// configuration,) the posture and `seeds` random configurations solved at i, each followed
  /// along [i, end); returns the longest run, ties going to the least arm motion (0: none
  /// reached; at_new_base: only starts clear of the scene by the margin count).
  int BestStart(const std::vector<ToolTarget>& targets, std::size_t i, std::size_t end, const Eigen::VectorXd& from,
                int seeds, bool at_new_base, Eigen::VectorXd& q_out, IkResult& r_out);
  /// Map placement for the stretch [i, end); `score` (optional): how far the arm then follows.
  bool PlaceFromMap(const std::vector<ToolTarget>& targets, std::size_t i, std::size_t end, Eigen::VectorXd& q,
                    IkResult& res, int* score = nullptr);
  /// How many consecutive waypoints from i the arm reaches alone from `trial` (solved at i).
  int Probe(const std::vector<ToolTarget>& targets, std::size_t i, std::size_t end,
            const Eigen::VectorXd& trial);
};

}  // namespace sweep::motion
