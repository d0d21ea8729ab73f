// Self-collision of the robot's spheres, against a brute-force checker written here.
#include <gtest/gtest.h>

#include <random>

#include "sweep/core/check.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/self_collision.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {
namespace {

using geometry::Vec3;
using robot::RobotModel;

const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

// Every pair of spheres on bodies that are not neighbours among the bodies with spheres.
double BruteForce(const RobotModel& m, const robot::KinematicsWorkspace& ws) {
  const auto& sp = m.collision_spheres();
  std::vector<int> bodies;
  for (const auto& s : sp)
    if (std::find(bodies.begin(), bodies.end(), s.body) == bodies.end()) bodies.push_back(s.body);
  std::sort(bodies.begin(), bodies.end());
  auto rank = [&](int body) { return std::find(bodies.begin(), bodies.end(), body) - bodies.begin(); };
  double best = 1e9;
  for (const auto& a : sp)
    for (const auto& b : sp) {
      if (rank(b.body) - rank(a.body) < 2) continue;
      best = std::min(best, (robot::SphereCenter(m, ws, a) - robot::SphereCenter(m, ws, b)).norm() - a.radius - b.radius);
    }
  return best;
}

TEST(SelfCollision, AgreesWithBruteForceOnRandomConfigurations) {
  const RobotModel m = RobotModel::FromUrdfFile(kDefault);
  SelfCollisionConfig c;
  c.samples = 0;  // no pair left out by sampling: the brute force checks them all
  const SelfCollision self(m, c);
  ASSERT_GT(self.num_pairs(), 0u);
  robot::KinematicsWorkspace ws(m);
  std::mt19937_64 rng(7);
  int overlapping = 0;
  for (int k = 0; k < 300; ++k) {
    Eigen::VectorXd q = m.MidConfiguration();
    for (int j = m.base_joints(); j < m.num_joints(); ++j) {
      const auto& jt = m.joint(j);
      q[j] = std::uniform_real_distribution<double>(jt.bounded() ? jt.lower : -3.14, jt.bounded() ? jt.upper : 3.14)(rng);
    }
    robot::ForwardKinematics(m, q.data(), ws);
    const double expect = BruteForce(m, ws);
    const SelfCollisionResult r = self.Evaluate(ws);
    ASSERT_NEAR(r.distance, expect, 1e-9) << "configuration " << k;
    EXPECT_EQ(self.AtLeast(ws, 0.0), expect >= 0) << k;
    EXPECT_EQ(self.AtLeast(ws, 0.02), expect >= 0.02) << k;
    overlapping += expect < 0;
  }
  // The Gen3 on the quadruped can fold into its own body: some random configurations do.
  EXPECT_GT(overlapping, 0);
  EXPECT_LT(overlapping, 300);
}

TEST(SelfCollision, TheRestPoseIsFreeAndPartsThatAlwaysTouchAreLeftOut) {
  const RobotModel m = RobotModel::FromUrdfFile(kDefault);
  const SelfCollision self(m);
  robot::KinematicsWorkspace ws(m);
  robot::ForwardKinematics(m, m.MidConfiguration().data(), ws);
  const auto r = self.Evaluate(ws);
  EXPECT_GE(r.distance, 0) << self.Describe(r);
  EXPECT_TRUE(self.AtLeast(ws, 0.0));
  EXPECT_FALSE(self.excluded().empty());
  std::printf("default robot: %zu body pairs checked; not checked:\n", self.num_pairs());
  for (const auto& e : self.excluded()) {
    EXPECT_NE(e.find(": "), std::string::npos) << e;
    std::printf("  %s\n", e.c_str());
  }
}

// Three links in a plane: the third folds back onto the first at 180 degrees.
const char* const kFoldUrdf = R"(<robot name="fold"><link name="base"/>
    <link name="l1"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
    <link name="l2"><collision><origin xyz="0.05 0 0"/><geometry><box size="0.1 0.05 0.05"/></geometry></collision></link>
    <link name="l3"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.5 0.05 0.05"/></geometry></collision></link>
    <link name="tip"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>
    <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-3.1" upper="3.1" effort="1" velocity="1"/></joint>
    <joint name="jt" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0.5 0 0"/></joint></robot>)";

TEST(SelfCollision, AFoldedArmOverlapsAndIsNamed) {
  const RobotModel m = RobotModel::FromUrdfString(kFoldUrdf, {}, "fold.urdf");
  const SelfCollision self(m);
  robot::KinematicsWorkspace ws(m);
  const double straight[3] = {0, 0, 0}, folded[3] = {0, 1.57, 1.57};
  robot::ForwardKinematics(m, straight, ws);
  EXPECT_TRUE(self.AtLeast(ws, 0.0)) << self.Describe(self.Evaluate(ws));
  robot::ForwardKinematics(m, folded, ws);
  const auto r = self.Evaluate(ws);
  EXPECT_LT(r.distance, 0);
  EXPECT_FALSE(self.AtLeast(ws, 0.0));
  EXPECT_NE(self.Describe(r).find("link 'l1' and link 'l3' overlap"), std::string::npos) << self.Describe(r);
  // Allowed in config: no longer checked.
  SelfCollisionConfig c;
  c.allowed = {{"l3", "l1"}};
  const SelfCollision allowed(m, c);
  EXPECT_TRUE(allowed.AtLeast(ws, 0.0));
  c.allowed = {{"l3", "nosuchlink"}};
  EXPECT_THROW(SelfCollision(m, c), Error);
}

TEST(SelfCollision, TheIkWithASelfCheckNeverReturnsASelfCollidingSolutionAsOk) {
  // Without a scene (IkSolver::SetSelfCheck): tip targets of random configurations, solved
  // from random starts; the plain solver returns some folded solutions as ok, the checked one
  // none, and still reaches most targets.
  const RobotModel m = RobotModel::FromUrdfString(kFoldUrdf, {}, "fold.urdf");
  const SelfCollision self(m);
  IkConfig c;
  c.axis_weight = 0;  // a planar arm: the tool axis is always z
  IkSolver plain(m, c), checked(m, c);
  checked.SetSelfCheck(&self);
  robot::KinematicsWorkspace ws(m);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  int plain_folded = 0, checked_folded = 0, checked_ok = 0, judged = 0;
  for (int k = 0; k < 200; ++k) {
    const double goal[3] = {u(rng), u(rng), u(rng)};
    robot::ForwardKinematics(m, goal, ws);
    const ToolTarget t{ws.X_WE.translation(), ws.X_WE.linear().col(2)};
    double start[3] = {u(rng), u(rng), u(rng)};
    double qp[3] = {start[0], start[1], start[2]}, qc[3] = {start[0], start[1], start[2]};
    const IkResult rp = plain.Solve(t, qp, AllJoints(3));
    const IkResult rc = checked.SolveWithRestarts(t, qc, AllJoints(3), rng, 0.0, nullptr, 8);
    robot::ForwardKinematics(m, qp, ws);
    plain_folded += rp.ok() && !self.AtLeast(ws, 0.0);
    robot::ForwardKinematics(m, qc, ws);
    const bool folded = !self.AtLeast(ws, 0.0);
    checked_folded += rc.ok() && folded;
    checked_ok += rc.ok();
    if (rc.reached && folded) {
      ++judged;  // reached only in collision: judged, with the overlap as its clearance
      EXPECT_LT(rc.clearance, 0);
      EXPECT_NEAR(rc.clearance, self.Evaluate(ws).distance, 1e-12);
    }
  }
  std::printf("plain: %d folded solutions ok; checked: %d ok, %d folded ok, %d judged\n", plain_folded, checked_ok,
              checked_folded, judged);
  EXPECT_GT(plain_folded, 0) << "the targets must tempt the solver into folding, or this proves nothing";
  EXPECT_EQ(checked_folded, 0);
  EXPECT_GT(checked_ok, 100);
}

}  // namespace
}  // namespace sweep::motion
