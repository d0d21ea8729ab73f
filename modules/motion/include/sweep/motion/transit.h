#pragma once
// Transfers between configurations (between surfaces, or around a base re-placement):
// straight lines in joint space, time-scaled by a trapezoidal speed profile at the joints'
// velocity and acceleration limits (at rest at both ends).

#include <string>
#include <utility>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/robot/robot_model.h"

namespace sweep::motion {

struct TransitConfig {
  double speed_fraction = 0.9;   ///< peak joint speed and acceleration as fractions of the limits
  double sample_dt_s = 0.1;      ///< spacing of the returned points (s)
  double min_duration_s = 0.2;   ///< shortest transfer (s)
  std::vector<std::string> Validate() const;
};

/// Points (time after qa in s, configuration) from qa to qb, qa excluded and qb last. Speeds
/// between consecutive points stay within speed_fraction of the limits. Empty when qa == qb.
std::vector<std::pair<double, Eigen::VectorXd>> JointTransit(const robot::RobotModel& model,
                                                              const Eigen::VectorXd& qa,
                                                              const Eigen::VectorXd& qb,
                                                              const TransitConfig& config = {});

class SceneClearance;

/// Collision-free transfers (OMPL, docs/formats.md#obstacle-scene): a joint-space path from qa to qb
/// whose every configuration, checked every `resolution` along each straight piece, keeps
/// `clearance_m` from the scene. The straight line is tried first; otherwise the planner runs
/// within its budgets (validity checks, then seconds) and the path is shortened by greedy shortcuts (deterministic: the
/// planner's sampler is seeded per call, so equal inputs give equal paths).
struct CollisionFreeTransitConfig {
  std::string planner = "rrtconnect";  ///< rrtconnect, rrtstar, bitstar or prm
  /// Validity checks per transit (0: no bound): the budget that binds, so a plan does not depend
  /// on how busy the machine is (rrtstar, bitstar and prm use all of it).
  long max_checks = 150000;
  double time_budget_s = 2.0;          ///< per transit: an outer bound in seconds
  double clearance_m = 0.0;            ///< configurations need at least this clearance
  double resolution = 0.01;            ///< largest joint step (rad, m) between checked states
  double base_box_margin_m = 1.5;      ///< base x/y sampled within the start/goal box + this
  unsigned seed = 11;
  /// The waypoints the transfer leaves and arrives at: the tool may touch the scene only near
  /// these (SceneClearance::ToolClearance); empty: the whole tool is checked.
  std::vector<geometry::Vec3> served;
  std::vector<std::string> Validate() const;
};

struct CollisionFreeTransit {
  bool solved = false;
  bool straight = false;                ///< the straight line was free: no planner needed
  std::vector<Eigen::VectorXd> vertices;  ///< qa ... qb (straight pieces between them)
  std::string planner;                  ///< "straight" or the planner used
  double seconds = 0;                   ///< planning time
  double length = 0;                    ///< joint-space length of the path (rad and m mixed)
  double base_length_m = 0;             ///< x-y length of the base's path (planar base)
  int checks = 0;                       ///< clearance evaluations
  std::string failure;                  ///< why it is not solved (start/goal in collision, budget)
};

/// Plans a collision-free transfer. Never throws for an unsolvable problem: `solved` is false
/// and `failure` says why (the start or goal in collision names the sphere and its clearance).
CollisionFreeTransit PlanCollisionFreeTransit(const SceneClearance& clearance,
                                              const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                                              const CollisionFreeTransitConfig& config,
                                              const StopCondition& stop = {});

/// True when every configuration on the straight line qa-qb (at `resolution`) keeps
/// `clearance_m`; `checks` (optional) counts the evaluations.
bool StraightLineFree(const SceneClearance& clearance, const Eigen::VectorXd& qa,
                      const Eigen::VectorXd& qb, double clearance_m, double resolution,
                      int* checks = nullptr, const std::vector<geometry::Vec3>& served = {});

}  // namespace sweep::motion
