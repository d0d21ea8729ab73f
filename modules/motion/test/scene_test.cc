// The scene's distance field, clearance, clearance-aware IK and collision-free transits,
// each checked against something independent: brute-force nearest points, finite
// differences, and the point-sphere checker of collision.h.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>
#include <random>

#include "sweep/core/check.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/collision.h"
#include "sweep/motion/distance_field.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/transit.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {
namespace {

using geometry::Vec3;
using robot::RobotModel;

const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

const RobotModel& Robot() {
  static const RobotModel m = RobotModel::FromUrdfFile(kDefault);
  return m;
}

Eigen::VectorXd Home(const RobotModel& m) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_joints());
  q.tail(6) << 0.0, 0.6, 2.2, 0.0, 1.0, 0.0;
  return q;
}

double BruteDistance(const std::vector<Vec3>& pts, const Vec3& p) {
  double d = 1e300;
  for (const Vec3& s : pts) d = std::min(d, (s - p).norm());
  return d;
}

/// A floor patch, a wall and a pipe axis: points on surfaces, as a scan gives them.
std::vector<Vec3> SceneCloud(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 3) {
      case 0: pts.emplace_back(-1 + 3 * a, -1.5 + 3 * b, 0.0); break;          // floor
      case 1: pts.emplace_back(1.5, -1.5 + 3 * a, 1.5 * b); break;             // wall
      default: {                                                               // pipe r 0.1
        const double t = 2 * M_PI * a;
        pts.emplace_back(0.9 + 0.1 * std::cos(t), -1.5 + 3 * b, 1.0 + 0.1 * std::sin(t));
      }
    }
  }
  return pts;
}

TEST(DistanceField, MatchesBruteForceNearTheSceneAndNeverOverstatesFarAway) {
  std::mt19937 rng(3);
  const auto pts = SceneCloud(rng, 30000);
  DistanceFieldConfig cfg;
  cfg.voxel_m = 0.03;
  cfg.max_distance_m = 0.6;
  const DistanceField f = DistanceField::FromPoints(pts, cfg);
  ASSERT_FALSE(f.empty());
  std::uniform_real_distribution<double> ux(-1.2, 1.8), uy(-1.6, 1.6), uz(-0.2, 1.8);
  int near = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    const double truth = std::min(BruteDistance(pts, p), cfg.max_distance_m);
    const double d = f.Distance(p);
    // Interpolating a 1-Lipschitz function between nodes: within a node diagonal of the truth;
    // and never more than the truth by more than the interpolation error.
    EXPECT_NEAR(d, truth, std::sqrt(3.0) * f.voxel()) << p.transpose();
    EXPECT_LE(d, truth + 0.5 * f.voxel()) << p.transpose();
    if (truth < 2 * f.voxel()) {
      ++near;
      EXPECT_NEAR(d, truth, 0.6 * f.voxel()) << "close to the scene the nodes are exact";
    }
  }
  EXPECT_GT(near, 50);
  // Outside the grid: the cap.
  EXPECT_DOUBLE_EQ(f.Distance(Vec3(50, 0, 0)), cfg.max_distance_m);
}

TEST(DistanceField, GradientMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  const auto pts = SceneCloud(rng, 20000);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  std::uniform_real_distribution<double> ux(-0.8, 1.4), uy(-1.2, 1.2), uz(0.05, 1.4);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    Vec3 g;
    f.Distance(p, &g);
    // Trilinear: exact derivative inside a cell; stay inside by a step far below the voxel.
    const double e = 1e-6;
    Vec3 fd;
    for (int k = 0; k < 3; ++k) {
      Vec3 a = p, b = p;
      a[k] += e;
      b[k] -= e;
      fd[k] = (f.Distance(a) - f.Distance(b)) / (2 * e);
    }
    if ((fd - g).norm() > 1e-3) continue;  // a cell face: one-sided derivatives differ
    ++checked;
    EXPECT_NEAR((fd - g).norm(), 0.0, 1e-4);
  }
  EXPECT_GT(checked, 480);
}

TEST(DistanceField, BadInputIsWellDefined) {
  EXPECT_TRUE(DistanceField::FromPoints({}).empty());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const DistanceField f = DistanceField::FromPoints({Vec3(nan, 0, 0), Vec3(0, 0, 0)});
  EXPECT_EQ(f.invalid_points(), 1u);
  EXPECT_EQ(f.points().size(), 1u);
  EXPECT_NEAR(f.Distance(Vec3(0.02, 0, 0)), 0.02, 1e-6);  // exact near the scene
  EXPECT_LE(f.Distance(Vec3(0.1, 0, 0)), 0.1);             // a lower bound further out
  EXPECT_GE(f.Distance(Vec3(0.1, 0, 0)), 0.1 - std::sqrt(3.0) * f.voxel());
  const DistanceField all_nan = DistanceField::FromPoints({Vec3(nan, nan, nan)});
  EXPECT_TRUE(all_nan.empty());
  EXPECT_DOUBLE_EQ(all_nan.Distance(Vec3::Zero()), all_nan.max_distance());
  DistanceFieldConfig bad;
  bad.voxel_m = -1;
  EXPECT_THROW(DistanceField::FromPoints({Vec3::Zero()}, bad), Error);
}

TEST(Clearance, AgreesWithThePointSphereCheckerAndExceptsTheToolAndFeet) {
  const RobotModel& m = Robot();
  std::mt19937 rng(9);
  const auto pts = SceneCloud(rng, 20000);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  const SceneClearance c(m, f);
  // The legs stand on the floor: excepted; the probe is the tool: excepted; the trunk is checked.
  const auto& ex = c.excepted_links();
  EXPECT_NE(std::find(ex.begin(), ex.end(), "leg_lf"), ex.end());
  EXPECT_NE(std::find(ex.begin(), ex.end(), "probe_tip"), ex.end());
  EXPECT_EQ(std::find(ex.begin(), ex.end(), "body"), ex.end());
  robot::KinematicsWorkspace ws(m);
  std::uniform_real_distribution<double> ux(-0.5, 1.2), uy(-1, 1), uyaw(-3, 3);
  int hit = 0, free = 0;
  for (int i = 0; i < 200; ++i) {
    Eigen::VectorXd q = Home(m);
    q[0] = ux(rng);
    q[1] = uy(rng);
    q[2] = uyaw(rng);
    const ClearanceResult r = c.Evaluate(q.data(), ws);
    // Brute force over the checked spheres.
    double brute = 1e300;
    for (int s : c.checked_spheres()) {
      const auto& sp = m.collision_spheres()[static_cast<std::size_t>(s)];
      brute = std::min(brute, BruteDistance(pts, robot::SphereCenter(m, ws, sp)) - sp.radius);
    }
    const double truth = std::min(brute, f.max_distance());
    EXPECT_NEAR(r.clearance, truth, std::sqrt(3.0) * f.voxel());
    EXPECT_LE(r.clearance, truth + 0.5 * f.voxel());
    // The independent checker agrees on which poses touch the scene (away from the boundary).
    Trajectory tr;
    tr.joints = m.joint_names();
    TrajectoryPoint p;
    p.q.assign(q.data(), q.data() + q.size());
    tr.points.push_back(p);
    CollisionCheckConfig cc;
    cc.ignore_links = c.excepted_links();
    const bool touches = !CheckCollisions(m, tr, pts, cc).empty();
    if (r.clearance < -f.voxel()) {
      EXPECT_TRUE(touches) << r.clearance;
      ++hit;
    } else if (r.clearance > f.voxel()) {
      EXPECT_FALSE(touches) << r.clearance;
      ++free;
    }
  }
  EXPECT_GT(hit, 10);
  EXPECT_GT(free, 10);
}

TEST(Clearance, AtLeastGivesTheVerdictOfEvaluate) {
  const RobotModel& m = Robot();
  std::mt19937 rng(4);
  const auto pts = SceneCloud(rng, 20000);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  const SceneClearance c(m, f);
  robot::KinematicsWorkspace ws(m);
  std::uniform_real_distribution<double> ux(-0.5, 1.2), uy(-1, 1), uyaw(-3, 3), ut(-0.05, 0.2);
  int both = 0;
  for (int i = 0; i < 2000; ++i) {
    Eigen::VectorXd q = Home(m);
    q[0] = ux(rng);
    q[1] = uy(rng);
    q[2] = uyaw(rng);
    for (int j = 3; j < m.num_joints(); ++j) q[j] += 0.5 * ut(rng);
    const double t = ut(rng);
    const double e = c.Evaluate(q.data(), ws).clearance;
    const bool ok = c.AtLeast(q.data(), ws, t);
    EXPECT_EQ(ok, e >= t) << "clearance " << e << " threshold " << t;
    both += ok;
  }
  EXPECT_GT(both, 200);
  EXPECT_LT(both, 1800);
}

TEST(Clearance, PushDirectionIsTheGradientOfThePenalty) {
  const RobotModel& m = Robot();
  std::mt19937 rng(2);
  const auto pts = SceneCloud(rng, 20000);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  const SceneClearance c(m, f);
  robot::KinematicsWorkspace ws(m);
  Eigen::VectorXd q = Home(m);
  q[0] = 0.45;  // the arm near the pipe
  robot::ForwardKinematics(m, q.data(), ws);
  const double margin = 0.3;
  std::vector<double> g(static_cast<std::size_t>(m.num_joints()));
  ASSERT_GT(c.PushDirection(ws, margin, g.data()), 0);
  // penalty = sum (margin - d)^2, so -dpenalty/dq / 2 = sum (margin - d) J^T grad d = g.
  for (int j = 0; j < m.num_joints(); ++j) {
    Eigen::VectorXd a = q, b = q;
    const double e = 1e-6;
    a[j] += e;
    b[j] -= e;
    robot::ForwardKinematics(m, a.data(), ws);
    const double pa = c.Penalty(ws, margin);
    robot::ForwardKinematics(m, b.data(), ws);
    const double pb = c.Penalty(ws, margin);
    EXPECT_NEAR(-(pa - pb) / (2 * e) / 2, g[static_cast<std::size_t>(j)], 1e-3 + 1e-3 * std::abs(g[static_cast<std::size_t>(j)])) << j;
  }
}

TEST(Clearance, IkKeepsTheArmOffAnObstacleTheTaskLeavesRoomFor) {
  const RobotModel& m = Robot();
  // A target in front of the robot and a column of points beside the straight elbow path.
  IkConfig cfg;
  IkSolver ik(m, cfg);
  Eigen::VectorXd q = Home(m);
  robot::KinematicsWorkspace ws(m);
  robot::ForwardKinematics(m, q.data(), ws);
  ToolTarget t;
  t.p_W = ws.X_WE.translation() + Vec3(0.05, 0.0, -0.1);
  t.axis_W = Vec3(1, 0, 0);
  Eigen::VectorXd q_free = q;
  const IkResult free = ik.Solve(t, q_free.data(), AllJoints(m.num_joints()) & ~7u, q.data());
  ASSERT_TRUE(free.reached);
  // Put scene points right at the elbow of the unconstrained solution.
  robot::ForwardKinematics(m, q_free.data(), ws);
  std::vector<Vec3> pts;
  const Vec3 elbow = ws.X_WJ[5].translation();
  for (int i = 0; i < 200; ++i) pts.push_back(elbow + Vec3(0, 0.06 + 0.001 * i, 0));
  const DistanceField f = DistanceField::FromPoints(pts, {});
  const SceneClearance c(m, f);
  ik.SetClearance(&c, 0.03);
  Eigen::VectorXd q_c = q;
  const IkResult res = ik.Solve(t, q_c.data(), AllJoints(m.num_joints()) & ~7u, q.data());
  EXPECT_TRUE(res.reached);
  EXPECT_GE(res.clearance, 0.0);
  const ClearanceResult before = c.Evaluate(q_free.data(), ws);
  EXPECT_GT(res.clearance, before.clearance) << "the push must have moved the arm away";
}

TEST(Clearance, TheToolMayTouchOnlyNearTheWaypointItServes) {
  // A blob of scene points around one of the tool's spheres: the tool is inside the scene.
  // Served nearby (within 0.10 m) that is allowed; served elsewhere, or nowhere, it is not:
  // ToolClearance goes negative, AtLeast with the served points says no, and the IK result
  // for a target far from the blob is not ok.
  const RobotModel& m = Robot();
  const Eigen::VectorXd q = Home(m);
  robot::KinematicsWorkspace ws(m);
  robot::ForwardKinematics(m, q.data(), ws);
  std::vector<Vec3> pts;
  const SceneClearance probe_only(m, DistanceField::FromPoints({Vec3(50, 50, 50)}));
  ASSERT_FALSE(probe_only.tool_spheres().empty());
  const auto& s = m.collision_spheres()[static_cast<std::size_t>(probe_only.tool_spheres().front())];
  const Vec3 c = robot::SphereCenter(m, ws, s);
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      for (int k = -3; k <= 3; ++k) pts.push_back(c + 0.005 * Vec3(i, j, k));
  const DistanceField f = DistanceField::FromPoints(pts);
  const SceneClearance clr(m, f);
  robot::ForwardKinematics(m, q.data(), ws);
  // The rest of the robot is clear of the blob (or this test proves nothing about the tool).
  ASSERT_GT(clr.Evaluate(ws).clearance, 0.0);
  const Vec3 near = c + Vec3(0, 0, s.radius + 0.05), far = c + Vec3(0, 0, s.radius + 0.3);
  EXPECT_LT(clr.ToolClearance(ws, nullptr, 0), 0.0);
  EXPECT_LT(clr.ToolClearance(ws, &far, 1), 0.0);
  EXPECT_GT(clr.ToolClearance(ws, &near, 1), 0.0);
  const Vec3 both[2] = {far, near};
  EXPECT_GT(clr.ToolClearance(ws, both, 2), 0.0);
  EXPECT_TRUE(clr.AtLeast(q.data(), ws, 0.0));  // the old verdict: the tool is not looked at
  EXPECT_FALSE(clr.AtLeast(q.data(), ws, 0.0, &far, 1));
  EXPECT_TRUE(clr.AtLeast(q.data(), ws, 0.0, &near, 1));
  EXPECT_GT(clr.ToolPenalty(ws, &far, 1), 0.0);
  EXPECT_EQ(clr.ToolPenalty(ws, &near, 1), 0.0);
  // IK evaluation: the same configuration serving a target at `far` is not ok, at `near` it is.
  IkSolver ik(m, IkConfig{});
  ik.SetClearance(&clr, 0.0);
  EXPECT_LT(ik.Evaluate({far, Vec3::UnitZ()}, q.data()).clearance, 0.0);
  EXPECT_GT(ik.Evaluate({near, Vec3::UnitZ()}, q.data()).clearance, 0.0);
  // A straight line that keeps the tool in the blob is free only when it serves the blob.
  EXPECT_FALSE(StraightLineFree(clr, q, q, 0.0, 0.01, nullptr, {far}));
  EXPECT_TRUE(StraightLineFree(clr, q, q, 0.0, 0.01, nullptr, {near}));
}

TEST(Transit, GoesAroundAWallThatBlocksTheStraightLine) {
  const RobotModel& m = Robot();
  // A wall across the straight base path, 1.2 m wide and high, with room around it.
  std::vector<Vec3> pts;
  for (double y = -0.6; y <= 0.6; y += 0.01)
    for (double z = 0; z <= 1.2; z += 0.01) pts.emplace_back(1.0, y, z);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  ClearanceConfig cc;
  cc.auto_ground_contact = true;
  const SceneClearance c(m, f, cc);
  Eigen::VectorXd qa = Home(m), qb = Home(m);
  qb[0] = 2.0;
  CollisionFreeTransitConfig cfg;
  cfg.clearance_m = 0.02;
  ASSERT_FALSE(StraightLineFree(c, qa, qb, cfg.clearance_m, cfg.resolution));
  const CollisionFreeTransit tr = PlanCollisionFreeTransit(c, qa, qb, cfg);
  ASSERT_TRUE(tr.solved) << tr.failure;
  EXPECT_FALSE(tr.straight);
  EXPECT_EQ(tr.planner, "rrtconnect");
  ASSERT_GE(tr.vertices.size(), 3u);
  EXPECT_TRUE(tr.vertices.front().isApprox(qa));
  EXPECT_TRUE(tr.vertices.back().isApprox(qb));
  // Independent check: every state along the pieces, every sphere, against the raw points.
  CollisionCheckConfig check;
  check.ignore_links = c.excepted_links();
  Trajectory t;
  t.joints = m.joint_names();
  for (std::size_t i = 1; i < tr.vertices.size(); ++i)
    for (int s = 0; s <= 100; ++s) {
      const Eigen::VectorXd q = tr.vertices[i - 1] + (s / 100.0) * (tr.vertices[i] - tr.vertices[i - 1]);
      TrajectoryPoint p;
      p.q.assign(q.data(), q.data() + q.size());
      t.points.push_back(p);
    }
  EXPECT_TRUE(CheckCollisions(m, t, pts, check).empty());
  // Deterministic: the same inputs plan the same path.
  const CollisionFreeTransit again = PlanCollisionFreeTransit(c, qa, qb, cfg);
  ASSERT_EQ(again.vertices.size(), tr.vertices.size());
  for (std::size_t i = 0; i < tr.vertices.size(); ++i) EXPECT_TRUE(again.vertices[i].isApprox(tr.vertices[i]));
}

// Every state along the pieces of a transit, every sphere but the excepted links', against
// the raw points (the test's own checker), and every footprint sphere against the raw points
// in the floor map's band, in the floor plane.
void ExpectTransitFree(const RobotModel& m, const SceneClearance& c, const std::vector<Vec3>& pts,
                       const std::vector<Eigen::VectorXd>& vertices, const FloorMap* floor) {
  CollisionCheckConfig check;
  check.ignore_links = c.excepted_links();
  Trajectory t;
  t.joints = m.joint_names();
  robot::KinematicsWorkspace ws(m);
  double worst_foot = 1e9;
  for (std::size_t i = 1; i < vertices.size(); ++i)
    for (int s = 0; s <= 100; ++s) {
      const Eigen::VectorXd q = vertices[i - 1] + (s / 100.0) * (vertices[i] - vertices[i - 1]);
      TrajectoryPoint p;
      p.q.assign(q.data(), q.data() + q.size());
      t.points.push_back(p);
      if (!floor) continue;
      robot::ForwardKinematics(m, q.data(), ws);
      for (int k : floor->footprint_spheres()) {
        const auto& sp = m.collision_spheres()[static_cast<std::size_t>(k)];
        const Vec3 cc = robot::SphereCenter(m, ws, sp);
        for (const auto& o : pts)
          if (o.z() > 0.05 && o.z() < floor->high_m())
            worst_foot = std::min(worst_foot, std::hypot(o.x() - cc.x(), o.y() - cc.y()) - sp.radius);
      }
    }
  EXPECT_TRUE(CheckCollisions(m, t, pts, check).empty());
  if (floor) {
    EXPECT_GE(worst_foot, -0.01) << "a foot stands in an obstacle on the floor";  // the map's voxel/2
  }
}

TEST(Transit, ABaseMoveIsPlannedInSE2AroundAWallWithTheArmCarried) {
  const RobotModel& m = Robot();
  std::vector<Vec3> pts;  // the wall of the test above, and the floor it stands on
  for (double y = -0.6; y <= 0.6; y += 0.01)
    for (double z = 0; z <= 1.2; z += 0.01) pts.emplace_back(1.0, y, z);
  for (double x = -1.0; x <= 3.0; x += 0.02)
    for (double y = -2.0; y <= 2.0; y += 0.02) pts.emplace_back(x, y, 0.0);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  const SceneClearance c(m, f);
  const FloorMap floor(c);
  EXPECT_GT(floor.footprint_spheres().size(), 0u) << "the legs";
  EXPECT_GT(floor.obstacle_points(), 0u);
  EXPECT_LT(floor.obstacle_points(), 121u * 121u) << "the floor itself is no obstacle";
  Eigen::VectorXd qa = Home(m), qb = Home(m);
  qb[0] = 2.0;
  qb[2] = 0.5;  // and turned
  CollisionFreeTransitConfig cfg;
  cfg.clearance_m = 0.02;
  const CollisionFreeTransit tr = PlanBaseTransit(c, &floor, qa, qb, cfg);
  ASSERT_TRUE(tr.solved) << tr.failure;
  EXPECT_EQ(tr.planner, "se2-rrtconnect");
  ASSERT_GE(tr.vertices.size(), 3u);
  EXPECT_TRUE(tr.vertices.front().isApprox(qa));
  EXPECT_TRUE(tr.vertices.back().isApprox(qb));
  for (const auto& v : tr.vertices) EXPECT_TRUE(v.tail(m.num_joints() - 3).isApprox(qa.tail(m.num_joints() - 3)));
  EXPECT_GT(tr.base_length_m, 2.0);  // round the wall, not through it
  ExpectTransitFree(m, c, pts, tr.vertices, &floor);
  const CollisionFreeTransit again = PlanBaseTransit(c, &floor, qa, qb, cfg);
  ASSERT_EQ(again.vertices.size(), tr.vertices.size());
  for (std::size_t i = 0; i < tr.vertices.size(); ++i) EXPECT_TRUE(again.vertices[i].isApprox(tr.vertices[i]));
}

TEST(Transit, TheLegsGoAroundALowObstacleTheJointSpacePlannerWalksThrough) {
  // A 0.25 m kerb across the way, lower than the trunk: the 3-D check (legs excepted) lets the
  // legs through it; the floor map's footprints do not.
  const RobotModel& m = Robot();
  std::vector<Vec3> pts;
  for (double x = 0.95; x <= 1.05; x += 0.01)
    for (double y = -0.7; y <= 0.7; y += 0.01)
      for (double z = 0.06; z <= 0.25; z += 0.02) pts.emplace_back(x, y, z);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  const SceneClearance c(m, f);
  const FloorMap floor(c);
  Eigen::VectorXd qa = Home(m), qb = Home(m);
  qb[0] = 2.0;
  CollisionFreeTransitConfig cfg;
  const CollisionFreeTransit joint = PlanCollisionFreeTransit(c, qa, qb, cfg);
  ASSERT_TRUE(joint.solved) << joint.failure;
  robot::KinematicsWorkspace ws(m);
  double worst = 1e9;
  for (std::size_t i = 1; i < joint.vertices.size(); ++i)
    for (int s = 0; s <= 100; ++s) {
      const Eigen::VectorXd q = joint.vertices[i - 1] + (s / 100.0) * (joint.vertices[i] - joint.vertices[i - 1]);
      robot::ForwardKinematics(m, q.data(), ws);
      worst = std::min(worst, floor.Clearance(ws));
    }
  EXPECT_LT(worst, 0.0) << "the joint-space plan must put a leg in the kerb, or this test proves nothing";
  const CollisionFreeTransit tr = PlanBaseTransit(c, &floor, qa, qb, cfg);
  ASSERT_TRUE(tr.solved) << tr.failure;
  ExpectTransitFree(m, c, pts, tr.vertices, &floor);
  // With a foot in the kerb at the goal, the SE(2) plan is refused and says why.
  Eigen::VectorXd in_kerb = qb;
  for (double x = 0.4; x <= 1.6; x += 0.01) {
    in_kerb[0] = x;
    robot::ForwardKinematics(m, in_kerb.data(), ws);
    if (floor.Clearance(ws) < -0.02 && c.AtLeast(in_kerb.data(), ws, 0.0)) break;
  }
  robot::ForwardKinematics(m, in_kerb.data(), ws);
  ASSERT_LT(floor.Clearance(ws), -0.02) << "no base pose with a foot in the kerb and the rest clear";
  const CollisionFreeTransit refused = PlanBaseTransit(c, &floor, qa, in_kerb, cfg);
  EXPECT_FALSE(refused.solved);
  EXPECT_NE(refused.failure.find("goal configuration is not free"), std::string::npos) << refused.failure;
}

TEST(Transit, AnImpossibleTransferSpendsTheSameCheckBudgetOnABusyMachine) {
  const RobotModel& m = Robot();
  // The goal stands inside a closed ring wall 1.5 m high: free where it is, but unreachable.
  std::vector<Vec3> pts;
  for (int a = 0; a < 400; ++a)
    for (double z = 0; z <= 1.5; z += 0.02)
      pts.emplace_back(2.0 + 0.8 * std::cos(a * 2 * M_PI / 400), 0.8 * std::sin(a * 2 * M_PI / 400), z);
  const DistanceField f = DistanceField::FromPoints(pts, {});
  ClearanceConfig cc;
  cc.auto_ground_contact = true;
  const SceneClearance c(m, f, cc);
  Eigen::VectorXd qa = Home(m), qb = Home(m);
  qb[0] = 2.0;
  CollisionFreeTransitConfig cfg;
  cfg.max_checks = 20000;
  cfg.time_budget_s = 60;  // an outer bound only
  const CollisionFreeTransit quiet = PlanCollisionFreeTransit(c, qa, qb, cfg);
  ASSERT_FALSE(quiet.solved);
  EXPECT_NE(quiet.failure.find("within 20000 validity checks"), std::string::npos) << quiet.failure;
  std::atomic<bool> done{false};
  std::vector<std::thread> hogs;
  for (unsigned i = 0; i < 2 * std::max(2u, std::thread::hardware_concurrency()); ++i)
    hogs.emplace_back([&done] {
      volatile double x = 1;
      while (!done.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  const CollisionFreeTransit busy = PlanCollisionFreeTransit(c, qa, qb, cfg);
  done = true;
  for (auto& h : hogs) h.join();
  EXPECT_FALSE(busy.solved);
  EXPECT_EQ(busy.checks, quiet.checks);  // the same work, however long it took
  EXPECT_GE(quiet.checks, 20000);
  EXPECT_LT(quiet.checks, 21000);
  cfg.max_checks = -1;  // refused
  EXPECT_FALSE(cfg.Validate().empty());
}

TEST(Transit, AStartInCollisionIsNamed) {
  const RobotModel& m = Robot();
  const DistanceField f = DistanceField::FromPoints({Vec3(0, 0, 0.5)}, {});  // inside the trunk
  const SceneClearance c(m, f);
  const Eigen::VectorXd q = Home(m);
  Eigen::VectorXd qb = q;
  qb[0] = 1;
  const CollisionFreeTransit tr = PlanCollisionFreeTransit(c, q, qb, {});
  EXPECT_FALSE(tr.solved);
  EXPECT_NE(tr.failure.find("start configuration is in collision"), std::string::npos) << tr.failure;
  EXPECT_NE(tr.failure.find("link 'body'"), std::string::npos) << tr.failure;
}

}  // namespace
}  // namespace sweep::motion
