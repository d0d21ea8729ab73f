#pragma once
// Self-collision of the robot's collision spheres (the hardening of issue 11's collision model):
// the sphere sets of two bodies that are not neighbours in the chain must not overlap.
//
// Which body pairs are checked is decided once per robot, as MoveIt's setup assistant does for
// its SRDF: neighbouring bodies (consecutive among the bodies that carry spheres; they overlap
// at their joint by construction) and pairs that overlap in nearly every random configuration
// within the joint limits (parts that always touch, e.g. a wrist over a short link) are
// excluded, and so are the link pairs of the allowed-collision list in config.

#include <string>
#include <utility>
#include <vector>

#include "sweep/motion/body_bound.h"
#include "sweep/robot/kinematics.h"
#include "sweep/robot/robot_model.h"

namespace sweep::motion {

struct SelfCollisionConfig {
  /// Link pairs allowed to touch (either order), e.g. {"forearm_link", "body"}.
  std::vector<std::pair<std::string, std::string>> allowed;
  int samples = 400;              ///< random configurations for the always-in-contact test
  double always_fraction = 0.95;  ///< a pair overlapping in this share of them is not checked
  std::uint64_t seed = 1;
};

struct SelfCollisionResult {
  double distance = 0;  ///< m between the two closest spheres' surfaces (< 0: overlap)
  int a = -1, b = -1;   ///< sphere indices into RobotModel::collision_spheres(); -1: no pair checked
};

class SelfCollision {
 public:
  /// Keeps a reference: `model` must outlive this. Throws sweep::Error for an allowed pair that
  /// names a link the model has no sphere of.
  explicit SelfCollision(const robot::RobotModel& model, const SelfCollisionConfig& config = {});

  /// The closest pair for the configuration of the last ForwardKinematics(ws) call
  /// (distance = a large number when no pair is checked).
  SelfCollisionResult Evaluate(const robot::KinematicsWorkspace& ws) const;
  /// True when every checked pair is at least `threshold` apart (after ForwardKinematics(ws));
  /// a body pair whose bounding spheres are that far apart is passed without its spheres.
  bool AtLeast(const robot::KinematicsWorkspace& ws, double threshold) const;

  /// Sum over the checked sphere pairs closer than `margin` of (margin - d)^2 (after
  /// ForwardKinematics(ws)), for the IK merit.
  double Penalty(const robot::KinematicsWorkspace& ws, double margin) const;
  /// Adds to g (size n) the joint-space direction that separates every pair closer than
  /// `margin`: sum of (margin - d) (J_a - J_b)^T u, u the unit vector from b to a. Returns the
  /// deficit sum of (margin - d).
  double PushDirection(const robot::KinematicsWorkspace& ws, double margin, double* g) const;

  /// Body pairs checked, and the link pairs left out with the reason (for reports and tests).
  std::size_t num_pairs() const { return pairs_.size(); }
  const robot::RobotModel& model() const { return model_; }
  const std::vector<std::string>& excluded() const { return excluded_; }
  /// "link 'forearm_link' and link 'body' overlap by 0.012 m".
  std::string Describe(const SelfCollisionResult& r) const;

 private:
  struct Pair {
    int a, b;                                  ///< indices into bodies_
    std::vector<std::pair<int, int>> spheres;  ///< sphere pairs checked (allowed links left out)
  };
  /// f(sphere a, sphere b, d) for every checked sphere pair closer than `margin`.
  template <typename F>
  void ForEachClose(const robot::KinematicsWorkspace& ws, double margin, F&& f) const;
  const std::vector<geometry::Vec3>& Centers(const robot::KinematicsWorkspace& ws) const;
  /// The closest sphere pair of p (centres c), or a value >= the first one found below
  /// stop_below; spheres of a farther than that from b's bounding sphere are skipped.
  double PairDistance(const std::vector<geometry::Vec3>& c, const geometry::Vec3& center_b, double radius_b,
                      const Pair& p, double stop_below, int* sa, int* sb) const;

  const robot::RobotModel& model_;
  std::vector<BodyBound> bodies_;  ///< every body with spheres, in chain order
  std::vector<Pair> pairs_;
  std::vector<std::string> excluded_;
};

}  // namespace sweep::motion
