// The trajectory stage with a scene (docs/formats.md#obstacle-scene): two wall panels with a column
// between them. Without the scene the base drives through the column (the independent
// point-sphere checker of collision.h sees it); with it every point keeps its clearance, the
// transfer goes around, and the documents carry clearance and transfer records.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>
#include <thread>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "sweep/robot/load.h"
#include "sweep/core/check.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/motion/collision.h"
#include "sweep/motion/self_collision.h"
#include "sweep/planner/trajectory.h"
#include "sweep/motion/transit.h"
#include "sweep/robot/kinematics.h"

namespace sweep::planner {
namespace {

using geometry::Vec3;

const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

const robot::RobotModel& Robot() {
  static const robot::RobotModel m = robot::LoadRobot(kDefault, "", false);
  return m;
}

/// Lanes over a vertical panel x = x0 (normal -x), y in [y0, y1], z in [z0, z1].
PathInput Panel(const std::string& id, double x0, double y0, double y1, double z0, double z1) {
  PathInput p;
  p.surface = id;
  int lane = 0;
  for (double z = z1; z >= z0 - 1e-9; z -= 0.1, ++lane)
    for (int i = 0; i <= static_cast<int>(std::round((y1 - y0) / 0.05)); ++i) {
      p.p.push_back(Vec3(x0, lane % 2 ? y1 - i * 0.05 : y0 + i * 0.05, z));
      p.n.push_back(Vec3(-1, 0, 0));
    }
  return p;
}

/// The panels' points, a column of radius 0.12 m at (0.35, 0) and the floor, 1 cm apart.
std::vector<Vec3> Scene() {
  std::vector<Vec3> pts;
  for (double y : {-1.0, 1.0})
    for (double dy = -0.35; dy <= 0.35 + 1e-9; dy += 0.01)
      for (double z = 0.5; z <= 1.1 + 1e-9; z += 0.01) pts.emplace_back(1.0, y + dy, z);
  for (double z = 0; z <= 1.6; z += 0.01)
    for (int a = 0; a < 76; ++a)
      pts.emplace_back(0.35 + 0.12 * std::cos(a * 2 * M_PI / 76), 0.12 * std::sin(a * 2 * M_PI / 76), z);
  for (double x = -1; x <= 1.5; x += 0.02)
    for (double y = -1.8; y <= 1.8; y += 0.02) pts.emplace_back(x, y, 0.0);
  return pts;
}

std::vector<PathInput> Panels() {
  return {Panel("left", 1.0, -1.25, -0.75, 0.6, 1.0), Panel("right", 1.0, 0.75, 1.25, 0.6, 1.0)};
}

/// Scene() and a solid block (points filling a 0.6 m cube) behind the robot at x = -1.2.
std::vector<Vec3> SceneWithABlock() {
  auto pts = Scene();
  for (double x = -0.3; x <= 0.3 + 1e-9; x += 0.02)
    for (double y = -0.3; y <= 0.3 + 1e-9; y += 0.02)
      for (double z = 0.5; z <= 1.1 + 1e-9; z += 0.02) pts.emplace_back(-1.2 + x, y, z);
  return pts;
}

/// Three waypoints inside that block, then the left panel.
PathInput BlockThenLeftPanel() {
  PathInput path = Panels()[0];
  for (int i = 0; i < 3; ++i) {
    path.p.insert(path.p.begin(), Vec3(-1.2, 0.0, 0.75 + 0.05 * i));
    path.n.insert(path.n.begin(), Vec3(1, 0, 0));
  }
  return path;
}

/// The deepest penetration of any checked sphere into the raw scene points, by brute force
/// (collision.h), over every point and along the straight pieces between them.
double DeepestPenetration(const robot::RobotModel& m, const motion::Trajectory& tr,
                          const std::vector<Vec3>& pts, const std::vector<std::string>& excepted) {
  motion::Trajectory dense;
  dense.joints = tr.joints;
  for (std::size_t k = 0; k < tr.points.size(); ++k) {
    for (int s = 0; s < 4; ++s) {
      if (k == 0 && s > 0) break;
      motion::TrajectoryPoint p = tr.points[k];
      if (k > 0)
        for (std::size_t j = 0; j < p.q.size(); ++j)
          p.q[j] = tr.points[k - 1].q[j] + (s + 1) / 4.0 * (tr.points[k].q[j] - tr.points[k - 1].q[j]);
      dense.points.push_back(p);
    }
  }
  motion::CollisionCheckConfig cc;
  cc.ignore_links = excepted;
  double deepest = 0;
  for (const auto& h : motion::CheckCollisions(m, dense, pts, cc)) deepest = std::max(deepest, h.depth_m);
  return deepest;
}

// A second, simpler self-collision checker: the closest approach of any sphere pair of bodies
// that are not neighbours among the bodies with spheres (the default robot leaves no other
// pair out); < 0 where two overlap.
double BruteSelfDistance(const robot::RobotModel& m, const std::vector<double>& q) {
  const auto& sp = m.collision_spheres();
  std::vector<int> bodies;
  for (const auto& s : sp) bodies.push_back(s.body);
  std::sort(bodies.begin(), bodies.end());
  bodies.erase(std::unique(bodies.begin(), bodies.end()), bodies.end());
  auto rank = [&](int b) { return std::lower_bound(bodies.begin(), bodies.end(), b) - bodies.begin(); };
  robot::KinematicsWorkspace ws(m);
  robot::ForwardKinematics(m, q.data(), ws);
  double closest = 1e9;
  for (const auto& a : sp)
    for (const auto& b : sp)
      if (rank(b.body) - rank(a.body) >= 2)
        closest = std::min(closest, (robot::SphereCenter(m, ws, a) - robot::SphereCenter(m, ws, b)).norm() -
                                        a.radius - b.radius);
  return closest;
}

// Configurations of `tr` in self-collision by BruteSelfDistance: its points and 4 steps between
// each two (4 n - 3 in all).
int SelfCollidingConfigurations(const robot::RobotModel& m, const motion::Trajectory& tr) {
  int self_colliding = 0;
  for (std::size_t k = 0; k < tr.points.size(); ++k)
    for (int i = k == 0 ? 4 : 1; i <= 4; ++i) {
      std::vector<double> q = tr.points[k].q;
      if (k > 0)
        for (std::size_t j = 0; j < q.size(); ++j) q[j] = tr.points[k - 1].q[j] + 0.25 * i * (q[j] - tr.points[k - 1].q[j]);
      self_colliding += BruteSelfDistance(m, q) < 0;
    }
  return self_colliding;
}

TEST(TrajectoryScene, WithoutTheSceneTheBaseDrivesThroughTheColumn) {
  const auto& m = Robot();
  const auto pts = Scene();
  const motion::DistanceField f = motion::DistanceField::FromPoints(pts);
  const motion::SceneClearance c(m, f);
  TrajectoryOptions o;
  const auto tr = PlanTrajectory(m, Panels(), o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_TRUE(std::isnan(tr->points[0].clearance));
  // The robot's own bodies are kept apart without a scene too (before, a joint-space transfer
  // here swung the arm through the trunk: 34 of 697 configurations overlapping by up to 0.10 m).
  const int self_colliding = SelfCollidingConfigurations(m, *tr);
  EXPECT_EQ(self_colliding, 0) << "of " << 4 * tr->points.size() - 3 << " configurations";
  EXPECT_FALSE(tr->transits.empty()) << "the transfer between the panels is checked";
  EXPECT_EQ(CountUnreached(*tr), 0) << "kept apart, the robot still reaches both panels: " << DescribeUnreached(*tr);
  EXPECT_GT(DeepestPenetration(m, *tr, pts, c.excepted_links()), 0.05)
      << "the test scene must block the straight transfer, or the next test proves nothing";
}

TEST(TrajectoryScene, WithTheSceneEveryPointKeepsClearAndTheTransferGoesAround) {
  const auto& m = Robot();
  const auto pts = Scene();
  TrajectoryOptions o;
  o.scene = SceneFromPoints(pts);
  const auto tr = PlanTrajectory(m, Panels(), o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_EQ(CountUnreached(*tr), 0) << DescribeUnreached(*tr);
  const motion::SceneClearance c(m, *o.scene);
  for (const auto& p : tr->points) {
    ASSERT_TRUE(std::isfinite(p.clearance));
    EXPECT_GE(p.clearance, 0.0) << "t " << p.t;
  }
  // Independently: no sphere deeper in the raw points than the field's interpolation error.
  EXPECT_LE(DeepestPenetration(m, *tr, pts, c.excepted_links()), 0.5 * o.scene->voxel());
  int planned = 0;
  for (const auto& t : tr->transits) {
    EXPECT_TRUE(t.solved) << t.failure;
    planned += t.planner != "straight";
  }
  EXPECT_GE(planned, 1) << "the transfer between the panels needs the planner";
  const auto metrics = motion::ComputeMetrics(*tr, m);
  EXPECT_EQ(metrics.negative_clearance_points, 0);
  EXPECT_GE(metrics.min_clearance, 0.0);

  // The document carries clearance and transfers, and reads back.
  const Json j = ToJson(*tr);
  ASSERT_TRUE(j.contains("transits"));
  EXPECT_TRUE(j["points"][0].contains("clearance"));
  const motion::Trajectory back = TrajectoryFromJson(j);
  ASSERT_EQ(back.transits.size(), tr->transits.size());
  EXPECT_EQ(back.transits[0].planner, tr->transits[0].planner);
  EXPECT_DOUBLE_EQ(back.points[3].clearance, tr->points[3].clearance);
}

// The closest approach (m; < 0: inside) in the floor plane of any foot (the floor map's
// footprint spheres) to the points of `pts` between 5 cm and the legs' top, by brute force,
// over every point of the trajectory and 4 steps between.
double ClosestFootApproach(const robot::RobotModel& m, const motion::Trajectory& tr, const std::vector<Vec3>& pts,
                           const motion::FloorMap& floor) {
  std::vector<Vec3> band;
  for (const auto& p : pts)
    if (p.z() > 0.05 && p.z() < floor.high_m()) band.push_back(p);
  robot::KinematicsWorkspace ws(m);
  double closest = 1e9;
  std::vector<double> q(tr.points[0].q.size());
  for (std::size_t k = 1; k < tr.points.size(); ++k)
    for (int s = 1; s <= 4; ++s) {
      for (std::size_t j = 0; j < q.size(); ++j)
        q[j] = tr.points[k - 1].q[j] + s / 4.0 * (tr.points[k].q[j] - tr.points[k - 1].q[j]);
      robot::ForwardKinematics(m, q.data(), ws);
      for (int i : floor.footprint_spheres()) {
        const auto& sp = m.collision_spheres()[static_cast<std::size_t>(i)];
        const Vec3 c = robot::SphereCenter(m, ws, sp);
        for (const auto& b : band) closest = std::min(closest, std::hypot(b.x() - c.x(), b.y() - c.y()) - sp.radius);
      }
    }
  return closest;
}

TEST(TrajectoryScene, TheLegsStepAroundAPipeOnTheFloorBetweenTheSurfaces) {
  // Scene() and a pipe 0.16 m thick lying on the floor across the way from the left panel to
  // the right one, lower than the trunk: the 3-D check leaves the legs out of it, the floor
  // map does not.
  const auto& m = Robot();
  auto pts = Scene();
  for (double x = -0.7; x <= 0.25; x += 0.01)
    for (int a = 0; a < 24; ++a)
      pts.emplace_back(x, 0.08 * std::cos(a * 2 * M_PI / 24), 0.08 + 0.08 * std::sin(a * 2 * M_PI / 24));
  TrajectoryOptions o;
  o.scene = SceneFromPoints(pts);
  const motion::SceneClearance c(m, *o.scene, o.clearance);
  const motion::FloorMap floor(c);
  const auto with = PlanTrajectory(m, Panels(), o, {});
  ASSERT_TRUE(with.ok()) << with.message();
  EXPECT_EQ(CountUnreached(*with), 0) << DescribeUnreached(*with);
  int se2 = 0;
  for (const auto& t : with->transits) {
    EXPECT_TRUE(t.solved) << t.failure;
    se2 += t.planner.rfind("se2-", 0) == 0;
  }
  EXPECT_GE(se2, 1) << "the move between the panels is a base move";
  const double foot_with = ClosestFootApproach(m, *with, pts, floor);
  EXPECT_GE(foot_with, -0.01) << "a foot in the pipe";  // the map's voxel/2
  EXPECT_LE(DeepestPenetration(m, *with, pts, c.excepted_links()), 0.5 * o.scene->voxel());
  o.base_planner = false;
  const auto without = PlanTrajectory(m, Panels(), o, {});
  ASSERT_TRUE(without.ok()) << without.message();
  const double foot_without = ClosestFootApproach(m, *without, pts, floor);
  std::printf("closest foot to the pipe: %.3f m with the base planner, %.3f m without\n", foot_with, foot_without);
  EXPECT_LT(foot_without, -0.02) << "the joint-space transfer must walk a leg through the pipe, or this test proves nothing";
}

// Plans twice, the second time while other threads keep every core busy, and expects the same
// trajectory bit for bit.
void ExpectTheSamePlanOnABusyMachine(const robot::RobotModel& m, const std::vector<PathInput>& paths,
                                     const TrajectoryOptions& o) {
  const auto quiet = PlanTrajectory(m, paths, o, {});
  ASSERT_TRUE(quiet.ok()) << quiet.message();
  std::atomic<bool> done{false};
  std::vector<std::thread> hogs;
  const unsigned cores = std::max(2u, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < 2 * cores; ++i)
    hogs.emplace_back([&done] {
      volatile double x = 1;
      while (!done.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  const auto busy = PlanTrajectory(m, paths, o, {});
  done = true;
  for (auto& h : hogs) h.join();
  ASSERT_TRUE(busy.ok()) << busy.message();
  ASSERT_EQ(busy->points.size(), quiet->points.size());
  for (std::size_t k = 0; k < quiet->points.size(); ++k) {
    EXPECT_EQ(busy->points[k].q, quiet->points[k].q) << "point " << k;
    EXPECT_EQ(busy->points[k].t, quiet->points[k].t) << "point " << k;
  }
  ASSERT_EQ(busy->transits.size(), quiet->transits.size());
  for (std::size_t i = 0; i < quiet->transits.size(); ++i) EXPECT_EQ(busy->transits[i].planner, quiet->transits[i].planner);
}

TEST(TrajectoryScene, TrajoptKeepsTheClearanceTheOneStepPlanHad) {
  // The whole-trajectory optimiser smooths the one-step plan; its clearance hinge keeps every
  // point out of the scene (checked by the field and by the raw points). Without the hinge
  // the smoothing pulled the robot 0.12 m into the column.
  const auto& m = Robot();
  const auto pts = Scene();
  TrajectoryOptions o;
  o.scene = SceneFromPoints(pts);
  o.mode = "trajopt";
  const auto tr = PlanTrajectory(m, Panels(), o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_EQ(CountUnreached(*tr), 0) << DescribeUnreached(*tr);
  double worst = 1e9;
  for (const auto& p : tr->points) worst = std::min(worst, p.clearance);
  EXPECT_GE(worst, 0.0);
  const motion::SceneClearance c(m, *o.scene);
  EXPECT_LE(DeepestPenetration(m, *tr, pts, c.excepted_links()), 0.5 * o.scene->voxel());
  for (const auto& p : tr->points) EXPECT_GE(BruteSelfDistance(m, p.q), 0.0) << "t " << p.t;
  // ... and it is the optimised plan (not the one-step plan kept because the check failed).
  o.mode = "onestep";
  const auto one = PlanTrajectory(m, Panels(), o, {});
  ASSERT_TRUE(one.ok()) << one.message();
  ASSERT_EQ(one->points.size(), tr->points.size());
  int moved = 0;
  for (std::size_t k = 0; k < tr->points.size(); ++k)
    moved += (Eigen::Map<const Eigen::VectorXd>(tr->points[k].q.data(), m.num_joints()) -
              Eigen::Map<const Eigen::VectorXd>(one->points[k].q.data(), m.num_joints()))
                 .norm() > 1e-6;
  EXPECT_GT(moved, static_cast<int>(tr->points.size()) / 4);
}

TEST(TrajectoryScene, ThePlanIsTheSameOnABusyMachine) {
  // The budgets that bind are counts (IK restarts, collision checks), not seconds, so nothing
  // in the stage may depend on the clock. Two cases: transfers between panels around a column
  // (OMPL), and waypoints inside a solid block that no IK solution serves. (A guard for the
  // whole stage; the check budget itself is tested in motion's Transit tests, which fail with
  // a time budget.)
  const auto& m = Robot();
  TrajectoryOptions o;
  o.scene = SceneFromPoints(Scene());
  ExpectTheSamePlanOnABusyMachine(m, Panels(), o);
  o.scene = SceneFromPoints(SceneWithABlock());
  const PathInput path = BlockThenLeftPanel();
  ExpectTheSamePlanOnABusyMachine(m, {path}, o);
}

TEST(TrajectoryScene, LeadingWaypointsReachableOnlyInsideTheSceneAreHeldNotCommanded) {
  // The path begins with waypoints in the middle of a solid block (points filling 0.6 m
  // cube), which the tool could only reach with the arm inside it, then the left panel. With no
  // start configuration the robot is never commanded to those: they are held at the first
  // reached configuration.
  const auto& m = Robot();
  TrajectoryOptions o;
  o.scene = SceneFromPoints(SceneWithABlock());
  const PathInput path = BlockThenLeftPanel();
  const auto tr = PlanTrajectory(m, {path}, o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  const auto valid = motion::ValidateTrajectory(*tr, m);
  EXPECT_TRUE(valid.empty()) << valid.front();
  for (const auto& p : tr->points) EXPECT_GE(p.clearance, 0.0) << "t " << p.t << " waypoint " << p.waypoint;
  std::size_t first_reached = 0;
  while (first_reached < tr->points.size() && !tr->points[first_reached].reached) ++first_reached;
  ASSERT_GE(first_reached, 3u);
  ASSERT_LT(first_reached, tr->points.size());
  for (std::size_t k = 0; k < first_reached; ++k) {
    EXPECT_NE(tr->points[k].why.find("holds"), std::string::npos) << tr->points[k].why;
    EXPECT_EQ(tr->points[k].q, tr->points[first_reached].q);
  }
}

TEST(TrajectoryScene, AfterUnreachedWaypointsTheTransferLeavesFromTheLastReachedOne) {
  // The left panel, then three waypoints inside a solid block (unreached: the robot holds with
  // its tool on the left panel's last waypoint), then the right panel behind the column. The
  // transfer to it starts from the held configuration, whose tool touches the left panel: it
  // serves that waypoint, so the tool may. (It used to be judged as serving nothing, refused as
  // "the start configuration has the tool inside the scene", and every later waypoint was lost.)
  // A vendor arm (Kinova Gen3 6-DoF, tests/data) with a 10 cm probe, 0.4 m up on a planar base:
  // its probe's spheres reach the tip, so the tool is in the panel where it touches it.
  const std::string vendor = std::string(SWEEP_TEST_DATA) +
                             "/robots/kortex_description/arms/gen3/6dof/urdf/GEN3-6DOF_NO-VISION_URDF_ARM_V01.urdf";
  ASSERT_TRUE(std::filesystem::exists(vendor)) << "test data missing: " << vendor;
  std::ifstream in(vendor);
  std::string xml((std::istreambuf_iterator<char>(in)), {});
  const std::size_t end = xml.rfind("</robot>");
  ASSERT_NE(end, std::string::npos);
  xml.insert(end, R"(<link name="probe_tip"><collision><origin xyz="0 0 -0.05"/>
    <geometry><cylinder radius="0.015" length="0.10"/></geometry></collision></link>
    <joint name="probe_joint" type="fixed"><parent link="end_effector_link"/><child link="probe_tip"/>
    <origin xyz="0 0 0.10"/></joint>
)");
  const std::string probe = std::filesystem::temp_directory_path().string() + "/sweep_gen3_probe.urdf";
  {
    std::ofstream o(probe);
    o << xml;
  }
  robot::RobotLoad how;
  how.planar_base = true;
  how.mount_height_m = 0.4;
  const robot::RobotModel m = robot::LoadRobot(probe, how);
  EXPECT_EQ(m.ee_link(), "probe_tip");
  TrajectoryOptions o;
  o.scene = SceneFromPoints(SceneWithABlock());
  const auto panels = Panels();
  PathInput path = panels[0];
  for (int i = 0; i < 3; ++i) {
    path.p.push_back(Vec3(-1.2, 0.0, 0.75 + 0.05 * i));
    path.n.push_back(Vec3(1, 0, 0));
  }
  path.p.insert(path.p.end(), panels[1].p.begin(), panels[1].p.end());
  path.n.insert(path.n.end(), panels[1].n.begin(), panels[1].n.end());
  const auto tr = PlanTrajectory(m, {path}, o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_EQ(CountUnreached(*tr), 3) << DescribeUnreached(*tr);
  for (const auto& t : tr->transits) EXPECT_TRUE(t.solved) << t.failure;
  for (const auto& p : tr->points) EXPECT_GE(p.clearance, 0.0) << "t " << p.t << " waypoint " << p.waypoint;
}

TEST(TrajectoryScene, TheBaseWalksAroundATankToCoverItAllRound) {
  // A tank (vertical cylinder, r 0.35 m) with rings of waypoints all round it: no single base
  // pose reaches the far side, so the base must walk round (issue 11: closed surfaces). Every
  // waypoint is reached clear of the tank, and the base's bearing from the tank's axis sweeps
  // most of the circle.
  const auto& m = Robot();
  const Vec3 c(1.5, 0.0, 0.0);
  const double r = 0.35;
  PathInput ring;
  ring.surface = "tank";
  int lane = 0;
  for (double z = 1.0; z >= 0.6 - 1e-9; z -= 0.1, ++lane)
    for (int i = 0; i < 72; ++i) {
      const double a = 2 * M_PI * (lane % 2 ? 71 - i : i) / 72;
      const Vec3 n(std::cos(a), std::sin(a), 0);
      ring.p.push_back(c + r * n + Vec3(0, 0, z));
      ring.n.push_back(n);
    }
  std::vector<Vec3> pts;
  for (double z = 0; z <= 1.4; z += 0.01)
    for (int i = 0; i < 220; ++i) {
      const double a = 2 * M_PI * i / 220;
      pts.push_back(c + r * Vec3(std::cos(a), std::sin(a), 0) + Vec3(0, 0, z));
    }
  for (double x = -1; x <= 3.5; x += 0.02)
    for (double y = -2; y <= 2; y += 0.02) pts.emplace_back(x, y, 0.0);
  TrajectoryOptions o;
  o.scene = SceneFromPoints(pts);
  const auto tr = PlanTrajectory(m, {ring}, o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_LE(CountUnreached(*tr), static_cast<int>(ring.p.size()) / 100) << DescribeUnreached(*tr);
  std::vector<bool> sector(12, false);
  const int self_colliding = SelfCollidingConfigurations(m, *tr);
  EXPECT_EQ(self_colliding, 0) << "of " << 4 * tr->points.size() - 3 << " configurations";
  for (const auto& p : tr->points) {
    EXPECT_GE(p.clearance, 0.0);
    const double a = std::atan2(p.q[1] - c.y(), p.q[0] - c.x());
    sector[static_cast<std::size_t>(std::clamp(static_cast<int>((a + M_PI) / (2 * M_PI) * 12), 0, 11))] = true;
  }
  EXPECT_GE(std::count(sector.begin(), sector.end(), true), 9) << "the base stayed on one side of the tank";
}

TEST(TrajectoryScene, AStartInsideTheSceneIsInfeasibleAndNamesTheLinkAndThePoint) {
  const auto& m = Robot();
  TrajectoryOptions o;
  o.scene = SceneFromPoints(Scene());
  Eigen::VectorXd q = m.MidConfiguration();
  q.head<3>() << 0.35, 0.0, 0.0;  // the trunk around the column
  o.q_start.assign(q.data(), q.data() + q.size());
  const auto tr = PlanTrajectory(m, Panels(), o, {});
  ASSERT_FALSE(tr.ok());
  EXPECT_EQ(tr.status(), Status::kInfeasible);
  EXPECT_NE(tr.message().find("start configuration is in collision"), std::string::npos) << tr.message();
  EXPECT_NE(tr.message().find("link '"), std::string::npos) << tr.message();
  EXPECT_NE(tr.message().find("scene point ("), std::string::npos) << tr.message();
}

TEST(TrajectoryScene, ASelfCollidingStartWithoutASceneIsInfeasibleAndNamesBothLinks) {
  const auto& m = Robot();
  // A random configuration of the arm folded into the robot's own body (by brute force).
  std::mt19937 rng(17);
  Eigen::VectorXd q = m.MidConfiguration();
  bool found = false;
  const motion::SelfCollision self(m);
  robot::KinematicsWorkspace ws(m);
  for (int k = 0; k < 2000 && !found; ++k) {
    for (int j = m.base_joints(); j < m.num_joints(); ++j) {
      const auto& jt = m.joint(j);
      q[j] = std::uniform_real_distribution<double>(jt.bounded() ? jt.lower : -3.1, jt.bounded() ? jt.upper : 3.1)(rng);
    }
    robot::ForwardKinematics(m, q.data(), ws);
    found = BruteSelfDistance(m, std::vector<double>(q.data(), q.data() + q.size())) < -0.02 && !self.AtLeast(ws, 0.0);
  }
  ASSERT_TRUE(found) << "no self-colliding configuration found for the test";
  TrajectoryOptions o;  // no scene
  o.q_start.assign(q.data(), q.data() + q.size());
  const auto tr = PlanTrajectory(m, Panels(), o, {});
  ASSERT_FALSE(tr.ok());
  EXPECT_EQ(tr.status(), Status::kInfeasible);
  EXPECT_NE(tr.message().find("start configuration is in self-collision: link '"), std::string::npos) << tr.message();
  EXPECT_NE(tr.message().find("' and link '"), std::string::npos) << tr.message();
}

TEST(TrajectoryScene, SceneFilesCloudsMeshesAndBadOnes) {
  const auto dir = std::filesystem::temp_directory_path() / ("sweep_scene_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  // A mesh: one 1 m square, sampled every half voxel.
  geometry::TriangleMesh sq;
  sq.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
  sq.faces = {{0, 1, 2}, {0, 2, 3}};
  geometry::SaveMeshPly((dir / "square.ply").string(), sq);
  const auto f = LoadScene((dir / "square.ply").string());
  EXPECT_GT(f->points().size(), 2000u);
  EXPECT_NEAR(f->Distance(Vec3(0.5, 0.5, 0.03)), 0.03, 1e-3);
  // A cloud with NaN points: they are dropped.
  geometry::PointCloud cl;
  cl.points = {Vec3(0, 0, 0), Vec3(std::nan(""), 0, 0), Vec3(0.1, 0, 0)};
  geometry::SavePointsPly((dir / "cloud.ply").string(), cl);
  EXPECT_EQ(LoadScene((dir / "cloud.ply").string())->points().size(), 2u);
  EXPECT_THROW(LoadScene((dir / "missing.ply").string()), Error);
  std::ofstream((dir / "junk.scene")) << "not a scene";
  try {
    LoadScene((dir / "junk.scene").string());
    ADD_FAILURE() << "junk accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("junk.scene"), std::string::npos);
  }
  // An empty scene plans as without one (no clearance reported).
  TrajectoryOptions o;
  o.scene = SceneFromPoints({});
  const auto tr = PlanTrajectory(Robot(), {Panels()[0]}, o, {});
  ASSERT_TRUE(tr.ok());
  EXPECT_TRUE(std::isnan(tr->points[0].clearance));
  std::filesystem::remove_all(dir);
}

TEST(TrajectoryBody, ALeggedBodyReachesTheLowAndHighLanesThePlanarBaseCannot) {
  // A tall panel from 0.1 m to 1.8 m: the planar model misses the lanes near the floor and at
  // the top (issue 11's demo finding); crouching, rising and pitching reach more of them.
  const auto planar = Robot();
  robot::BodyDofConfig body;
  const robot::RobotModel legged = robot::LoadRobot(kDefault, "", false, &body);
  ASSERT_EQ(legged.num_joints(), 12);
  const PathInput tall = Panel("tall", 1.0, -0.3, 0.3, 0.1, 1.8);
  TrajectoryOptions o;
  const auto a = PlanTrajectory(planar, {tall}, o, {});
  const auto b = PlanTrajectory(legged, {tall}, o, {});
  ASSERT_TRUE(a.ok() && b.ok());
  const int ua = CountUnreached(*a), ub = CountUnreached(*b);
  EXPECT_GT(ua, 0) << "the planar base must miss some lanes, or this test proves nothing";
  EXPECT_LT(ub, ua) << "planar " << ua << " unreached, legged " << ub;
  const auto valid = motion::ValidateTrajectory(*b, legged);
  EXPECT_TRUE(valid.empty()) << valid.front();
  EXPECT_EQ(b->joints[3], "base_z");
  // Within the body limits, and the body did move.
  double moved = 0;
  for (const auto& p : b->points)
    for (int j = 3; j < 6; ++j) {
      EXPECT_GE(p.q[static_cast<std::size_t>(j)], legged.joint(j).lower - 1e-12);
      EXPECT_LE(p.q[static_cast<std::size_t>(j)], legged.joint(j).upper + 1e-12);
      moved = std::max(moved, std::abs(p.q[static_cast<std::size_t>(j)]));
    }
  EXPECT_GT(moved, 0.01);
  // A bridge whose robot has no body refuses the trajectory and says why.
  const auto problems = motion::ValidateTrajectory(*b, planar);
  ASSERT_FALSE(problems.empty());
  EXPECT_NE(problems[0].find("moves the body"), std::string::npos) << problems[0];
  robot::RobotModelConfig arm_only;
  arm_only.root_link = "arm_base_link";  // the arm without its base
  robot::RobotModel arm = robot::RobotModel::FromUrdfFile(kDefault, arm_only);
  EXPECT_THROW(arm.AddBodyDofs(body), Error);
}

}  // namespace
}  // namespace sweep::planner
