#pragma once
// Transfers between configurations (between surfaces, or around a base re-placement):
// straight lines in joint space, time-scaled by a trapezoidal speed profile at the joints'
// velocity and acceleration limits (at rest at both ends).

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/robot/kinematics.h"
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
class DistanceField;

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
  /// The base joints (a planar base's x, y, yaw) stay at qa's, which must be qb's: an arm
  /// moving while the robot stands.
  bool fix_base = false;
  /// PlanBaseTransit only: an arm to carry besides qa's and qb's (all joints; the base's are
  /// ignored), changed to at qa's base and from at qb's; empty: none.
  Eigen::VectorXd stow;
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

/// The floor round a legged or wheeled base: the scene's points between `low_m` above the
/// floor (z = 0; the floor itself is below) and the top of the links that stand on it, as a
/// distance field in the floor plane. The links that stand on the floor (legs, wheels: the
/// spheres SceneClearance checks neither as the robot nor as the tool) are checked by their
/// footprints, the circles under their spheres, which the 3-D check leaves out.
class FloorMap {
 public:
  /// Keeps a reference to `clearance` (its scene and model must outlive this).
  explicit FloorMap(const SceneClearance& clearance, double low_m = 0.05);
  /// True when every footprint keeps `margin` (m) from the obstacles, after ForwardKinematics(ws),
  /// with the field's interpolation error (3/4 of a node) as slack on the safe side.
  bool Free(const robot::KinematicsWorkspace& ws, double margin = 0.0) const;
  /// The smallest footprint distance (m; < 0: overlapping), after ForwardKinematics(ws).
  double Clearance(const robot::KinematicsWorkspace& ws) const;
  /// True when every configuration on the straight line qa-qb (checked every `resolution` of
  /// a joint's step and of a footprint's motion) has its footprints free.
  bool LineFree(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, double resolution) const;
  const std::vector<int>& footprint_spheres() const { return contact_; }
  std::size_t obstacle_points() const;
  double high_m() const { return high_; }

 private:
  const SceneClearance& clearance_;
  std::vector<int> contact_;
  double high_ = 0;
  double foot_reach_ = 0;  // the farthest footprint from the base's axis, m
  std::shared_ptr<const DistanceField> field_;
};

/// A base move. First the straight line in the joint space (planner "straight"), every state
/// checked as below; else a path in SE(2) (x, y, yaw) on the floor with the arm carried: OMPL in SE(2)
/// (config.planner, seeded, budgets as PlanCollisionFreeTransit's), every state checked in 3-D
/// (SceneClearance::AtLeast, the served points' tool rule) and, with `floor`, by the
/// footprints; the arm and body joints change only at the ends, at a fixed base (the straight
/// line, else PlanCollisionFreeTransit with fix_base): held at qa's values (changed at qb's base), at qb's (changed at qa's base) or at
/// config.stow's (changed at both), tried in that order, sharing the budgets. The path is
/// shortened by greedy shortcuts, in (x, y, yaw) and then in the joint space; the yaw is an
/// interval, not wrapped, so the path ends at qb's yaw.
/// Needs a planar base. `planner` is "se2-" + config.planner. Not solved (never throws for an
/// unsolvable problem) when an end is not free, no carried arm works or the budget runs out.
CollisionFreeTransit PlanBaseTransit(const SceneClearance& clearance, const FloorMap* floor,
                                     const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                                     const CollisionFreeTransitConfig& config, const StopCondition& stop = {});

/// True when every configuration on the straight line qa-qb (at `resolution`) keeps
/// `clearance_m`; `checks` (optional) counts the evaluations.
bool StraightLineFree(const SceneClearance& clearance, const Eigen::VectorXd& qa,
                      const Eigen::VectorXd& qb, double clearance_m, double resolution,
                      int* checks = nullptr, const std::vector<geometry::Vec3>& served = {});

}  // namespace sweep::motion
