#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>

#include "sweep/core/check.h"
#include "sweep/motion/banded.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/collision.h"
#include "sweep/motion/distance_field.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/ipopt_ik.h"
#include "sweep/motion/onestep.h"
#include "sweep/motion/trajectory.h"
#include "sweep/motion/trajopt.h"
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

/// Restarts bounded by count, not time, so that tests are deterministic on a loaded machine.
OneStepConfig Det() {
  OneStepConfig c;
  c.ik.max_restarts = 200;
  c.restart_budget_s = 60;
  return c;
}

Eigen::VectorXd Home(const RobotModel& m) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_joints());
  // Arm folded forward: shoulder forward, elbow bent, wrist pointing ahead.
  q.tail(6) << 0.0, 0.6, 2.2, 0.0, 1.0, 0.0;
  return q;
}

Eigen::VectorXd RandomArmQ(const RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_joints());
  for (int i = 3; i < m.num_joints(); ++i) {
    const auto& j = m.joint(i);
    q[i] = j.bounded() ? std::uniform_real_distribution<double>(j.lower, j.upper)(rng)
                       : std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
  }
  return q;
}

/// Boustrophedon over a vertical wall x = x0 facing -x, y in [y0, y1], z in [z0, z1].
std::vector<ToolTarget> WallPath(double x0, double y0, double y1, double z0, double z1,
                                 double step = 0.025) {
  std::vector<ToolTarget> t;
  int lane = 0;
  for (double z = z1; z >= z0 - 1e-9; z -= 0.1, ++lane) {
    const int m = static_cast<int>(std::round((y1 - y0) / step));
    for (int i = 0; i <= m; ++i) {
      const double y = lane % 2 ? y1 - i * step : y0 + i * step;
      t.push_back({Vec3(x0, y, z), Vec3(1, 0, 0)});  // approach axis = -normal = +x
    }
  }
  return t;
}

Trajectory ToTrajectory(const RobotModel& m, const std::vector<OneStepPoint>& pts, double dt) {
  Trajectory tr;
  tr.joints = m.joint_names();
  double t = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    TrajectoryPoint p;
    p.t = t;
    t += dt;
    p.q.assign(pts[k].q.data(), pts[k].q.data() + pts[k].q.size());
    p.waypoint = static_cast<int>(k);
    p.pos_err = pts[k].ik.pos_err;
    p.ang_err = pts[k].ik.ang_err;
    p.reached = pts[k].ik.reached;
    tr.points.push_back(p);
  }
  return tr;
}

TEST(Ik, TaskJacobianMatchesFiniteDifferences) {
  const RobotModel& m = Robot();
  IkSolver ik(m, {});
  std::mt19937 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::VectorXd q = RandomArmQ(m, rng);
    q.head<3>() = Vec3(0.3, -0.2, 0.7);
    const ToolTarget t{Vec3(1, 0.2, 0.8), Vec3(0.6, 0.0, -0.8)};
    Eigen::Matrix<double, 6, 1> r, rp, rm;
    Eigen::MatrixXd J, Jd;
    ik.ResidualAndJacobian(t, q.data(), r, J);
    for (int i = 0; i < m.num_joints(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += 1e-6;
      qm[i] -= 1e-6;
      ik.ResidualAndJacobian(t, qp.data(), rp, Jd);
      ik.ResidualAndJacobian(t, qm.data(), rm, Jd);
      EXPECT_LT(((rp - rm) / 2e-6 - J.col(i)).norm(), 1e-6) << "joint " << i;
    }
  }
}

TEST(Ik, ColdSolvesRandomReachableTargetsAccurately) {
  const RobotModel& m = Robot();
  IkConfig c;
  c.max_restarts = 250;  // deterministic; the time budget (bench) is loose on a shared machine
  IkSolver ik(m, c);
  std::mt19937 rng(12);
  robot::KinematicsWorkspace ws(m);
  const JointMask arm = AllJoints(m.num_joints()) & ~7u;
  int ok = 0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q_true = RandomArmQ(m, rng);
    robot::ForwardKinematics(m, q_true, ws);
    const ToolTarget t{ws.X_WE.translation(), ws.X_WE.linear().col(2)};
    Eigen::VectorXd q = Home(m);
    const IkResult r = ik.SolveWithRestarts(t, q.data(), arm, rng, 10.0);
    const IkResult check = ik.Evaluate(t, q.data());
    if (!r.reached)
      std::printf("cold fail: restarts %d pos %.3g ang %.3g q5 %.3g q2 %.3g q3 %.3g\n", r.restarts, r.pos_err, r.ang_err,
                  q_true[7], q_true[4], q_true[5]);
    if (r.reached) {
      ++ok;
      EXPECT_LE(check.pos_err, 1e-4);
      EXPECT_LE(check.ang_err, 0.1 * M_PI / 180);
      EXPECT_LE(PositionLimitViolation(m, std::vector<double>(q.data(), q.data() + q.size())), 0.0);
    }
  }
  EXPECT_GE(ok, trials * 0.998) << ok << " of " << trials;
}

TEST(Ik, IpoptSolvesTheSameProblemWithinLimits) {
  const RobotModel& m = Robot();
  IkSolver ik(m, {});
  std::mt19937 rng(16);
  robot::KinematicsWorkspace ws(m);
  const JointMask arm = AllJoints(m.num_joints()) & ~7u;
  int ok = 0;
  for (int trial = 0; trial < 10; ++trial) {
    // A target a few centimetres from a known configuration, started from it (a warm start).
    const Eigen::VectorXd q_true = RandomArmQ(m, rng);
    Eigen::VectorXd q = q_true;
    for (int i = 3; i < m.num_joints(); ++i) q[i] += 0.05 * std::normal_distribution<double>()(rng);
    m.Clamp(q.data());
    robot::ForwardKinematics(m, q_true, ws);
    const ToolTarget t{ws.X_WE.translation(), ws.X_WE.linear().col(2)};
    int status = -99;
    IpoptIkConfig ic;
    if (std::getenv("SWEEP_IPOPT_VERBOSE")) ic.print_level = 5;
    const IkResult r = SolveIkIpopt(m, {}, t, q.data(), arm, ic, &status);
    const IkResult check = ik.Evaluate(t, q.data());
    EXPECT_EQ(r.reached, check.reached);
    EXPECT_LE(PositionLimitViolation(m, std::vector<double>(q.data(), q.data() + q.size())), 0.0);
    EXPECT_EQ(q.head<3>(), q_true.head<3>()) << "inactive joints must not move";
    ok += r.reached;
    if (!r.reached)
      std::printf("ipopt trial %d: status %d, iterations %d, pos_err %.3g, ang_err %.3g\n", trial, status,
                  r.iterations, r.pos_err, r.ang_err);
  }
  EXPECT_GE(ok, 9);
}

TEST(Ik, UnreachableTargetIsReported) {
  const RobotModel& m = Robot();
  IkSolver ik(m, {});
  std::mt19937 rng(13);
  Eigen::VectorXd q = Home(m);
  const IkResult r =
      ik.SolveWithRestarts({Vec3(3, 0, 0.8), Vec3(1, 0, 0)}, q.data(), AllJoints(9) & ~7u, rng, 0.002);
  EXPECT_FALSE(r.reached);
  EXPECT_GT(r.pos_err, 1.0);
}

TEST(OneStep, BaseStaysStillWhileTheArmReaches) {
  const RobotModel& m = Robot();
  OneStepPlanner planner(m, Det());
  const auto path = WallPath(0.95, -0.15, 0.15, 0.7, 0.9);
  const auto pts = planner.Plan(path, Home(m));
  ASSERT_EQ(pts.size(), path.size());
  int moves = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    EXPECT_TRUE(pts[k].ik.reached) << k;
    EXPECT_LE(pts[k].ik.pos_err, 1e-4);
    if (k > 0 && (pts[k].q.head<3>() - pts[k - 1].q.head<3>()).norm() > 0) ++moves;
  }
  EXPECT_EQ(moves, 0);
  EXPECT_LE(pts[0].q.head<3>().norm(), 1e-12) << "the start pose reaches; the base must not move";
}

TEST(OneStep, LongWallReplacesTheBaseAndReachesEverything) {
  const RobotModel& m = Robot();
  OneStepPlanner planner(m, Det());
  const auto path = WallPath(1.6, -2.0, 2.0, 0.4, 1.2);
  const auto pts = planner.Plan(path, Home(m));
  ASSERT_EQ(pts.size(), path.size());
  int moves = 0, reached = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    reached += pts[k].ik.reached;
    if (pts[k].ik.reached) {
      EXPECT_LE(pts[k].ik.pos_err, 1e-3);
      EXPECT_LE(pts[k].ik.ang_err, M_PI / 180);
    }
    const bool moved = k > 0 && (pts[k].q.head<3>() - pts[k - 1].q.head<3>()).norm() > 0;
    EXPECT_EQ(moved, k > 0 && pts[k].base_moved) << k;
    moves += moved;
  }
  EXPECT_EQ(reached, static_cast<int>(path.size()));
  EXPECT_GE(moves, 2);
  EXPECT_LE(moves, static_cast<int>(path.size()) / 10) << "base must stay still along stretches";
}

TEST(OneStep, UnreachableWaypointsAreReportedNotSkipped) {
  const RobotModel& m = Robot();
  OneStepPlanner planner(m, Det());
  auto path = WallPath(0.95, -0.1, 0.1, 0.8, 0.8);
  path.insert(path.begin() + 3, ToolTarget{Vec3(0.95, 0, 4.0), Vec3(1, 0, 0)});  // 4 m up
  const auto pts = planner.Plan(path, Home(m));
  ASSERT_EQ(pts.size(), path.size());
  EXPECT_FALSE(pts[3].ik.reached);
  EXPECT_GT(pts[3].ik.pos_err, 1.0);
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (k != 3) {
      EXPECT_TRUE(pts[k].ik.reached) << k;
    }
}

TEST(OneStep, IgnoreLastJointKeepsTheWristRoll) {
  const RobotModel& m = Robot();
  OneStepConfig c = Det();
  c.ignore_last_joint = true;
  OneStepPlanner planner(m, c);
  const auto path = WallPath(0.95, -0.15, 0.15, 0.8, 0.9);
  const Eigen::VectorXd q0 = Home(m);
  const auto pts = planner.Plan(path, q0);
  for (const auto& p : pts) {
    EXPECT_TRUE(p.ik.reached);
    EXPECT_EQ(p.q[8], q0[8]);
  }
}

TEST(Banded, CholeskyMatchesDense) {
  std::mt19937 rng(14);
  const int N = 60, b = 7;
  BandedSpd A(N, b);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(N, N);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < N; ++i)
    for (int j = std::max(0, i - b); j <= i; ++j) {
      const double v = i == j ? 20 + u(rng) : u(rng);
      A.at(i, j) = v;
      D(i, j) = D(j, i) = v;
    }
  Eigen::VectorXd x = Eigen::VectorXd::NullaryExpr(N, [&] { return u(rng); });
  EXPECT_LT((A.Multiply(x) - D * x).norm(), 1e-12);
  Eigen::VectorXd y = x;
  ASSERT_TRUE(A.Factor());
  A.Solve(y);
  EXPECT_LT((y - D.llt().solve(x)).norm(), 1e-12);
  BandedSpd bad(3, 1);
  bad.at(0, 0) = -1;
  EXPECT_FALSE(bad.Factor());
}

TrajOptProblem ProblemFromOneStep(const RobotModel& m, const std::vector<ToolTarget>& path,
                                  const std::vector<OneStepPoint>& pts, double dt) {
  TrajOptProblem p;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    p.t.push_back(dt * static_cast<double>(k));
    p.q.push_back(pts[k].q);
    p.target.push_back(path[k]);
  }
  return p;
}

// The one-step plan of a short wall strip as a trajectory problem (the derivative tests').
TrajOptProblem ShortWallProblem(const RobotModel& m) {
  OneStepPlanner planner(m, Det());
  const auto path = WallPath(0.95, -0.1, 0.1, 0.8, 0.8, 0.05);
  return ProblemFromOneStep(m, path, planner.Plan(path, Home(m)), 0.3);
}

// The central difference of the cost in variable i (step 1e-6).
double CentralDifference(const RobotModel& m, const TrajOptProblem& p, const TrajOptConfig& c,
                         const Eigen::VectorXd& x, int i) {
  Eigen::VectorXd xp = x, xm = x;
  xp[i] += 1e-6;
  xm[i] -= 1e-6;
  return (TrajOptCost(m, p, c, xp, 1e3) - TrajOptCost(m, p, c, xm, 1e3)) / 2e-6;
}

TEST(TrajOpt, CostGradientMatchesFiniteDifferences) {
  const RobotModel& m = Robot();
  TrajOptProblem p = ShortWallProblem(m);
  p.target[2].reset();  // a transfer point without a target
  std::mt19937 rng(15);
  std::normal_distribution<double> noise(0, 0.05);
  const int n = m.num_joints();
  Eigen::VectorXd x(n * static_cast<int>(p.q.size()));
  for (std::size_t k = 0; k < p.q.size(); ++k) x.segment(static_cast<int>(k) * n, n) = p.q[k];
  for (int i = 0; i < x.size(); ++i) x[i] += noise(rng);
  x[5] = m.joint(5).upper + 0.05;  // active position-limit penalty
  x[n + 4] = x[4] + 2.0;           // active velocity-limit penalty
  TrajOptConfig c;
  Eigen::VectorXd g;
  const double cost = TrajOptCost(m, p, c, x, 1e3, &g);
  // Central differences lose about eps * cost / h to round-off on top of their O(h^2) error.
  const double roundoff = 8 * std::numeric_limits<double>::epsilon() * cost / 1e-6;
  for (int i = 0; i < x.size(); ++i) {
    const double fd = CentralDifference(m, p, c, x, i);
    EXPECT_NEAR(fd, g[i], 1e-4 * std::max(1.0, std::abs(fd)) + roundoff) << "variable " << i << " x " << x[i] << " lim " << m.joint(i % n).lower << " " << m.joint(i % n).upper;
  }
}

TEST(TrajOpt, ClearanceGradientMatchesFiniteDifferences) {
  // The same problem beside a scene close enough that spheres of the arm and trunk are inside
  // the clearance margin (the hinge active at some points, not at others).
  const RobotModel& m = Robot();
  TrajOptProblem p = ShortWallProblem(m);
  std::vector<Vec3> scene;
  for (double y = -0.6; y <= 0.6; y += 0.01)
    for (double z = 0.0; z <= 1.4; z += 0.01) scene.emplace_back(0.55, y, z);  // a screen the arm reaches through
  const DistanceField f = DistanceField::FromPoints(scene);
  const SceneClearance clr(m, f);
  p.clearance = &clr;
  const int n = m.num_joints();
  Eigen::VectorXd x(n * static_cast<int>(p.q.size()));
  for (std::size_t k = 0; k < p.q.size(); ++k) x.segment(static_cast<int>(k) * n, n) = p.q[k];
  TrajOptConfig c, off = c;
  c.clearance_margin_m = 0.15;  // wide, so that several spheres are in it
  off.clearance_weight = 0;
  Eigen::VectorXd g;
  const double cost = TrajOptCost(m, p, c, x, 1e3, &g);
  ASSERT_GT(cost, TrajOptCost(m, p, off, x, 1e3) + 1e-3) << "the clearance term must be active";
  const double roundoff = 8 * std::numeric_limits<double>::epsilon() * cost / 1e-6;
  Eigen::VectorXd g_off;
  TrajOptCost(m, p, off, x, 1e3, &g_off);
  int bad = 0, active = 0;
  for (int i = 0; i < x.size(); ++i) {
    active += std::abs(g[i] - g_off[i]) > 1e-6;
    const double fd = CentralDifference(m, p, c, x, i);
    // (The field's gradient jumps across its 2 cm cells: a difference across a cell face can
    // miss by that jump; allowed for one variable.)
    bad += std::abs(fd - g[i]) > 1e-4 * std::max(1.0, std::abs(fd)) + roundoff;
  }
  std::printf("[ clearance ] cost %.4g (without %.4g), %d of %ld variables off their finite difference, the term "
              "acting on %d\n",
              cost, TrajOptCost(m, p, off, x, 1e3), bad, static_cast<long>(x.size()), active);
  EXPECT_GE(active, 10);
  EXPECT_LE(bad, 1) << "of " << active << " variables the term acts on";
}

TEST(TrajOpt, SmoothsWithinLimitsAndKeepsTracking) {
  const RobotModel& m = Robot();
  OneStepPlanner planner(m, Det());
  const auto path = WallPath(1.6, -1.0, 1.0, 0.6, 1.0);
  const auto pts = planner.Plan(path, Home(m));
  TrajOptProblem p = ProblemFromOneStep(m, path, pts, 0.5);
  // Start from a perturbed one-step solution so the optimiser has work to do.
  const TrajOptResult r = OptimizeTrajectory(m, p, {});
  Trajectory tr;
  tr.joints = m.joint_names();
  IkSolver ik(m, {});
  for (std::size_t k = 0; k < r.q.size(); ++k) {
    TrajectoryPoint pt;
    pt.t = r.t[k];
    pt.q.assign(r.q[k].data(), r.q[k].data() + r.q[k].size());
    pt.waypoint = static_cast<int>(k);
    const IkResult e = ik.Evaluate(path[k], r.q[k].data());
    pt.pos_err = e.pos_err;
    pt.ang_err = e.ang_err;
    pt.reached = e.reached;
    tr.points.push_back(pt);
  }
  const auto problems = ValidateTrajectory(tr, m);
  EXPECT_TRUE(problems.empty()) << problems.front();
  const TrajectoryMetrics after = ComputeMetrics(tr, m);
  const TrajectoryMetrics before = ComputeMetrics(ToTrajectory(m, pts, 0.5), m);
  EXPECT_LE(after.max_pos_err, 1e-3);
  EXPECT_LE(after.max_ang_err, M_PI / 180);
  EXPECT_LE(after.rms_jerk, before.rms_jerk + 1e-12);
  EXPECT_LE(r.final_cost, r.initial_cost);
  std::printf("one-step: rms jerk %.4g, acc %.4g | trajopt: rms jerk %.4g acc %.4g, max pos err %.3g, iters %d\n",
              before.rms_jerk, before.rms_acceleration, after.rms_jerk, after.rms_acceleration,
              after.max_pos_err, r.iterations);
}

TEST(Trajectory, ValidateCatchesEveryProblem) {
  const RobotModel& m = Robot();
  Trajectory tr;
  tr.joints = m.joint_names();
  const Eigen::VectorXd q = Home(m);
  for (int k = 0; k < 4; ++k) {
    TrajectoryPoint p;
    p.t = k;
    p.q.assign(q.data(), q.data() + q.size());
    tr.points.push_back(p);
  }
  EXPECT_TRUE(ValidateTrajectory(tr, m).empty());
  auto bad = tr;
  bad.points[1].q[4] = std::nan("");
  EXPECT_EQ(ValidateTrajectory(bad, m).size(), 1u);
  bad = tr;
  bad.points[2].t = 1.0;
  EXPECT_EQ(ValidateTrajectory(bad, m).size(), 1u);
  bad = tr;
  bad.points[3].q.pop_back();
  EXPECT_EQ(ValidateTrajectory(bad, m).size(), 1u);
  bad = tr;
  bad.points[2].q[3] += 1.0;  // joint_1 at 1 rad/s then back: two steps over 1.3963? no: 1 < 1.3963
  EXPECT_TRUE(ValidateTrajectory(bad, m).empty());
  bad.points[2].q[3] += 1.0;  // 2 rad in 1 s > 1.3963 rad/s, twice (there and back)
  EXPECT_EQ(ValidateTrajectory(bad, m).size(), 2u);
  bad = tr;
  bad.points[0].q[4] = 3.0;  // joint_2 beyond 2.24, and too fast into the next point
  EXPECT_EQ(ValidateTrajectory(bad, m).size(), 2u);
  bad = tr;
  bad.joints.pop_back();
  EXPECT_FALSE(ValidateTrajectory(bad, m).empty());
}

TEST(Transit, RespectsVelocityLimitsAndEndsExactly) {
  const RobotModel& m = Robot();
  Eigen::VectorXd qa = Home(m), qb = Home(m);
  qb[0] = 2.0;
  qb[2] = 1.0;
  qb[4] = -1.0;
  const auto pts = JointTransit(m, qa, qb);
  ASSERT_GE(pts.size(), 2u);
  EXPECT_EQ(pts.back().second, qb);
  Eigen::VectorXd prev = qa;
  double tprev = 0;
  for (const auto& [t, q] : pts) {
    ASSERT_GT(t, tprev);
    for (int j = 0; j < m.num_joints(); ++j)
      EXPECT_LE(std::abs(q[j] - prev[j]) / (t - tprev), m.joint(j).velocity);
    prev = q;
    tprev = t;
  }
  EXPECT_TRUE(JointTransit(m, qa, qa).empty());
  // At the acceleration limits too (second differences of the samples), and not slower than
  // the slowest joint's own time-optimal move by more than the speed fraction's share.
  TransitConfig fine;
  fine.sample_dt_s = 0.01;
  const auto f = JointTransit(m, qa, qb, fine);
  double t_opt = 0;
  for (int j = 0; j < m.num_joints(); ++j) {
    const double d = std::abs(qb[j] - qa[j]), v = m.joint(j).velocity, a = m.joint(j).acceleration;
    t_opt = std::max(t_opt, d * a >= v * v ? d / v + v / a : 2 * std::sqrt(d / a));
  }
  EXPECT_LE(f.back().first, t_opt / fine.speed_fraction + 1e-9);
  EXPECT_GE(f.back().first, t_opt);
  for (std::size_t k = 2; k < f.size(); ++k) {
    const double h = f[k].first - f[k - 1].first;
    for (int j = 0; j < m.num_joints(); ++j) {
      const double acc = (f[k].second[j] - 2 * f[k - 1].second[j] + f[k - 2].second[j]) / (h * h);
      EXPECT_LE(std::abs(acc), m.joint(j).acceleration * 1.001) << k << " " << j;
    }
  }
}

TEST(Collision, ReportsSpheresTouchingTheScene) {
  const RobotModel& m = Robot();
  Trajectory tr;
  tr.joints = m.joint_names();
  const Eigen::VectorXd q = Home(m);
  TrajectoryPoint p;
  p.q.assign(q.data(), q.data() + q.size());
  tr.points.push_back(p);
  // A point inside the trunk (centre 0.5 m up) collides; one 3 m away does not.
  const auto hits = CheckCollisions(m, tr, {Vec3(0, 0, 0.5), Vec3(3, 3, 3)});
  ASSERT_FALSE(hits.empty());
  for (const auto& h : hits) {
    EXPECT_EQ(h.scene_point, 0);
    EXPECT_GT(h.depth_m, 0);
  }
  EXPECT_TRUE(CheckCollisions(m, tr, {Vec3(3, 3, 3)}).empty());
}

}  // namespace
}  // namespace sweep::motion
