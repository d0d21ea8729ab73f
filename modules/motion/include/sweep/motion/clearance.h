#pragma once
// Clearance of the robot against the scene (docs/formats.md#obstacle-scene): the smallest distance from
// the robot's collision spheres to the scene's distance field, over the spheres that must not
// touch it. Excepted are the end effector and every link rigidly fixed to it (the tool touches
// the surface it serves) and the links that stand on the floor (feet, legs, wheels).

#include <memory>
#include <string>
#include <vector>

#include "sweep/motion/body_bound.h"
#include "sweep/motion/distance_field.h"
#include "sweep/motion/self_collision.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {

struct ClearanceConfig {
  /// Links allowed to touch the scene besides the end effector's (their spheres are not
  /// checked). Empty with auto_ground_contact: the links with a sphere reaching within
  /// ground_height_m of the root frame's z = 0 at the model's mid configuration.
  std::vector<std::string> contact_links;
  bool auto_ground_contact = true;
  double ground_height_m = 0.05;
  /// The tool (the end effector's link and the links fixed to it) may touch the scene only
  /// this close to the waypoint it serves (docs/formats.md#obstacle-scene): a tool sphere whose
  /// surface is within this distance of a served point is exempt, the others are checked.
  double tool_exempt_m = 0.10;
  /// The robot's own bodies must not overlap either (self_collision.h): checked by AtLeast (so
  /// by every validity check of transits and lift-offs) and by the trajectory stage at every
  /// waypoint. Not part of `clearance`, which stays the distance to the scene.
  bool self_collision = true;
  SelfCollisionConfig self;
};

/// The closest approach of one configuration.
struct ClearanceResult {
  double clearance = 0;   ///< m: distance to the scene less the sphere's radius (< 0: inside)
  int sphere = -1;        ///< index into RobotModel::collision_spheres(), -1 if none checked
  geometry::Vec3 at = geometry::Vec3::Zero();  ///< that sphere's centre in W
};

class SceneClearance {
 public:
  /// Keeps references: `model` and `field` must outlive this.
  SceneClearance(const robot::RobotModel& model, const DistanceField& field,
                 const ClearanceConfig& config = {});

  /// For the configuration of the last ForwardKinematics(ws) call.
  ClearanceResult Evaluate(const robot::KinematicsWorkspace& ws) const;
  /// Convenience: forward kinematics of q into ws, then Evaluate.
  ClearanceResult Evaluate(const double* q, robot::KinematicsWorkspace& ws) const;
  /// True when the clearance is at least `threshold` (the same verdict as Evaluate, up to the
  /// field's interpolation error on the safe side): a body whose bounding sphere is clear by a
  /// voxel more than the threshold is passed without looking at its spheres. For validity checks.
  bool AtLeast(const double* q, robot::KinematicsWorkspace& ws, double threshold) const;

  /// The joint-space direction that increases the clearance of every checked sphere closer
  /// than `margin`: g = sum over them of (margin - d_s) J_s^T grad d_s (size n, zeros when all
  /// are farther), plus the direction that separates the robot's own pairs closer than
  /// `margin`. After ForwardKinematics(ws). Returns the deficit sum of (margin - d_s).
  double PushDirection(const robot::KinematicsWorkspace& ws, double margin, double* g) const;

  /// Sum over the checked spheres closer than `margin` of (margin - d_s)^2, and over the
  /// robot's checked sphere pairs closer than `margin` to each other; after
  /// ForwardKinematics(ws).
  double Penalty(const robot::KinematicsWorkspace& ws, double margin) const;

  /// The clearance of the tool's spheres that are not exempt near any of the `n` served points
  /// (the waypoints the tool serves or leaves and arrives at; n = 0: the whole tool is
  /// checked); max_distance() when none is checked. After ForwardKinematics(ws).
  double ToolClearance(const robot::KinematicsWorkspace& ws, const geometry::Vec3* served, int n) const;
  /// Sum of the squared penetrations of those spheres (for the IK merit).
  double ToolPenalty(const robot::KinematicsWorkspace& ws, const geometry::Vec3* served, int n) const;
  /// The self-collision check (null when off or the robot has no spheres).
  const SelfCollision* self() const { return self_.get(); }
  /// The closest approach of two of the robot's checked bodies (after ForwardKinematics(ws));
  /// the field's max_distance() without a self-collision check.
  double SelfDistance(const robot::KinematicsWorkspace& ws) const;
  /// True when no checked body pair of the robot overlaps, for q (leaves ws at q).
  bool SelfFree(const double* q, robot::KinematicsWorkspace& ws) const;

  /// AtLeast(q, ws, threshold) for the rest of the robot, and the tool outside the served
  /// points' zones clear of the scene (clearance >= 0: it is there to come close).
  bool AtLeast(const double* q, robot::KinematicsWorkspace& ws, double threshold, const geometry::Vec3* served,
               int n) const;
  const std::vector<int>& tool_spheres() const { return tool_; }
  /// How close to a served point the tool may touch the scene (ClearanceConfig::tool_exempt_m).
  double tool_exempt_m() const { return tool_exempt_m_; }

  /// The clearance of the checked spheres that ride on the base alone (the trunk: bodies before
  /// the first arm joint) for the configuration of the last ForwardKinematics(ws) call; the
  /// field's max_distance() when there are none. For judging base poses whatever the arm does.
  double BaseClearance(const robot::KinematicsWorkspace& ws) const;

  const std::vector<int>& checked_spheres() const { return checked_; }
  /// The links excepted from the check (the tool's and the contact links), for messages.
  const std::vector<std::string>& excepted_links() const { return excepted_; }
  const DistanceField& field() const { return field_; }
  const robot::RobotModel& model() const { return model_; }
  /// "sphere 12 of link 'forearm_link'", for messages.
  std::string Describe(int sphere) const;

 private:
  const robot::RobotModel& model_;
  const DistanceField& field_;
  std::vector<int> checked_;
  std::vector<int> tool_;  ///< spheres of the tool (body n-1): checked away from served points
  double tool_exempt_m_ = 0.10;
  bool ToolExempt(const geometry::Vec3& c, double r, const geometry::Vec3* served, int n) const;
  /// f(clearance) for each tool sphere not exempt near a served point.
  template <typename F>
  void ForEachCheckedTool(const robot::KinematicsWorkspace& ws, const geometry::Vec3* served, int n, F&& f) const;
  std::vector<BodyBound> bounds_;
  std::vector<std::string> excepted_;
  std::shared_ptr<const SelfCollision> self_;
};

}  // namespace sweep::motion
