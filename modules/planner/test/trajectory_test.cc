// The whole-body trajectory stage: both modes on a wall, a table and a pipe, base motion on a
// long wall, unreachable waypoints, bad input, and the sweep.trajectory.v1 JSON.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "sweep/robot/load.h"
#include "sweep/core/check.h"
#include "sweep/motion/trajectory.h"
#include "sweep/planner/trajectory.h"
#include "sweep/robot/kinematics.h"

namespace sweep::planner {
namespace {

using geometry::Vec3;

const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";
const std::string kVendor = std::string(SWEEP_TEST_DATA) +
                            "/robots/kortex_description/arms/gen3/6dof/urdf/"
                            "GEN3-6DOF_NO-VISION_URDF_ARM_V01.urdf";

const robot::RobotModel& Robot() {
  static const robot::RobotModel m = robot::LoadRobot(kDefault, "", false);
  return m;
}

/// Boustrophedon lanes over a vertical wall x = x0 whose normal points at the robot (-x).
PathInput Wall(double x0, double y0, double y1, double z0, double z1, double step = 0.025) {
  PathInput p;
  p.surface = "wall";
  int lane = 0;
  for (double z = z1; z >= z0 - 1e-9; z -= 0.1, ++lane) {
    const int m = static_cast<int>(std::round((y1 - y0) / step));
    for (int i = 0; i <= m; ++i) {
      p.p.push_back(Vec3(x0, lane % 2 ? y1 - i * step : y0 + i * step, z));
      p.n.push_back(Vec3(-1, 0, 0));
    }
  }
  return p;
}

/// A table top at height z0 in front of the robot, normal up: the tool points down.
PathInput Table() {
  PathInput p;
  p.surface = "table";
  int lane = 0;
  for (double x = 0.75; x <= 0.95 + 1e-9; x += 0.05, ++lane)
    for (int i = 0; i <= 16; ++i) {
      p.p.push_back(Vec3(x, lane % 2 ? 0.2 - 0.025 * i : -0.2 + 0.025 * i, 0.45));
      p.n.push_back(Vec3(0, 0, 1));
    }
  p.standoff = 0.02;
  return p;
}

/// The half of a vertical pipe (radius 0.1 m, axis at x = 1.05) that faces the robot.
PathInput Pipe() {
  PathInput p;
  p.surface = "pipe";
  const double r = 0.1;
  int ring = 0;
  for (double z = 0.95; z >= 0.65 - 1e-9; z -= 0.05, ++ring)
    for (int i = 0; i <= 12; ++i) {
      const double a = M_PI / 2 + M_PI * (ring % 2 ? 12 - i : i) / 12.0;
      const Vec3 n(std::cos(a), std::sin(a), 0);
      p.p.push_back(Vec3(1.05, 0, z) + r * n);
      p.n.push_back(n);
    }
  return p;
}

::testing::AssertionResult FollowsWithinLimits(const robot::RobotModel& m, const motion::Trajectory& tr,
                                               const std::vector<PathInput>& paths) {
  const auto problems = motion::ValidateTrajectory(tr, m);
  if (!problems.empty()) return ::testing::AssertionFailure() << problems.front();
  std::size_t waypoints = 0;
  for (const auto& p : paths) waypoints += p.p.size();
  std::size_t seen = 0;
  robot::KinematicsWorkspace ws(m);
  for (const auto& pt : tr.points) {
    if (pt.waypoint < 0) continue;
    ++seen;
    if (!pt.reached) return ::testing::AssertionFailure() << "waypoint " << pt.waypoint << " unreached: " << pt.why;
    if (pt.pos_err > 1e-3 || pt.ang_err > M_PI / 180)
      return ::testing::AssertionFailure() << "waypoint " << pt.waypoint << " error " << pt.pos_err;
    // Our own check of the reported errors, from the joint values.
    const PathInput* path = nullptr;
    for (const auto& p : paths)
      if (p.surface == pt.surface) path = &p;
    if (!path) return ::testing::AssertionFailure() << "unknown surface '" << pt.surface << "'";
    robot::ForwardKinematics(m, pt.q.data(), ws);
    const auto k = static_cast<std::size_t>(pt.waypoint);
    const Vec3 n = path->n[k].normalized();
    const double e = (ws.X_WE.translation() - (path->p[k] + path->standoff * n)).norm();
    const double a = std::acos(std::clamp(ws.X_WE.linear().col(2).dot(-n), -1.0, 1.0));
    if (std::abs(e - pt.pos_err) > 1e-9 || std::abs(a - pt.ang_err) > 1e-6 || e > 1e-3)
      return ::testing::AssertionFailure() << "waypoint " << k << ": FK error " << e << " vs reported " << pt.pos_err;
    if (pt.limit_violation > 0) return ::testing::AssertionFailure() << "limit violation " << pt.limit_violation;
  }
  if (seen != waypoints)
    return ::testing::AssertionFailure() << seen << " waypoint points for " << waypoints << " waypoints";
  return ::testing::AssertionSuccess();
}

class BothModes : public ::testing::TestWithParam<std::string> {};

TEST_P(BothModes, WallTableAndPipeAreFollowedWithinLimits) {
  const auto& m = Robot();
  for (const PathInput& path : {Wall(0.95, -0.2, 0.2, 0.7, 1.0), Table(), Pipe()}) {
    TrajectoryOptions o;
    o.mode = GetParam();
    o.normal_smoothing_m = 0;  // exact normals: the errors are checked against them
    const auto tr = PlanTrajectory(m, {path}, o, {});
    ASSERT_TRUE(tr.ok()) << tr.message();
    EXPECT_TRUE(FollowsWithinLimits(m, *tr, {path})) << path.surface;
    EXPECT_EQ(tr->mode, GetParam());
    EXPECT_EQ(CountUnreached(*tr), 0) << DescribeUnreached(*tr);
  }
}

TEST_P(BothModes, TwoSurfacesAreJoinedByATransit) {
  const auto& m = Robot();
  const std::vector<PathInput> paths = {Wall(0.95, -0.2, 0.0, 0.8, 0.9), Table()};
  TrajectoryOptions o;
  o.mode = GetParam();
  const auto tr = PlanTrajectory(m, paths, o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_TRUE(FollowsWithinLimits(m, *tr, paths));
  int transit = 0;
  for (const auto& p : tr->points) transit += p.waypoint < 0 && p.surface.empty();
  EXPECT_GT(transit, 0);
}

TEST(Trajectory, ALiftBetweenPiecesIsATransferOfThatSurface) {
  // One surface of two pieces (two strips of a wall with a 10 cm gap): the robot reaches the
  // second piece's first waypoint by a transfer marked `why: lift` (of the surface, not a
  // transit between surfaces); every waypoint reached. The same path without the lift has none.
  const auto& m = Robot();
  PathInput path = Wall(0.95, -0.2, -0.05, 0.8, 0.9);
  const PathInput right = Wall(0.95, 0.05, 0.2, 0.8, 0.9);
  const std::size_t at = path.p.size();
  path.p.insert(path.p.end(), right.p.begin(), right.p.end());
  path.n.insert(path.n.end(), right.n.begin(), right.n.end());
  TrajectoryOptions o;
  o.normal_smoothing_m = 0;
  auto count_lift = [](const motion::Trajectory& tr) {
    int lift = 0;
    for (const auto& p : tr.points) {
      if (p.why != "lift") continue;
      ++lift;
      EXPECT_EQ(p.waypoint, -1);
      EXPECT_EQ(p.surface, "wall");
    }
    return lift;
  };
  const auto joined = PlanTrajectory(m, {path}, o, {});
  ASSERT_TRUE(joined.ok()) << joined.message();
  EXPECT_EQ(count_lift(*joined), 0);
  path.lifts = {at};
  const auto lifted = PlanTrajectory(m, {path}, o, {});
  ASSERT_TRUE(lifted.ok()) << lifted.message();
  EXPECT_TRUE(FollowsWithinLimits(m, *lifted, {path}));
  EXPECT_GT(count_lift(*lifted), 0);
  // The lift's transfer lies between the last waypoint of the first piece and the first of the second.
  int before = -1;
  for (const auto& p : lifted->points) {
    if (p.why == "lift") {
      EXPECT_EQ(before, static_cast<int>(at) - 1);
    } else if (p.waypoint >= 0) {
      before = p.waypoint;
    }
  }
  // The lifted waypoint out of reach (4 m up): the lift moves on to the next one reached.
  PathInput held = path;
  held.p[at] = Vec3(0.95, 0.05, 4.0);
  const auto moved = PlanTrajectory(m, {held}, o, {});
  ASSERT_TRUE(moved.ok()) << moved.message();
  EXPECT_GT(count_lift(*moved), 0);
  before = -1;
  for (const auto& p : moved->points) {
    if (p.why == "lift") {
      EXPECT_EQ(before, static_cast<int>(at) - 1);
    } else if (p.waypoint >= 0) {
      if (before == static_cast<int>(at) - 1 && p.waypoint == static_cast<int>(at)) {
        EXPECT_FALSE(p.reached);
      }
      before = p.waypoint == static_cast<int>(at) ? before : p.waypoint;
    }
  }
  path.lifts = {0};
  EXPECT_THROW(PlanTrajectory(m, {path}, o, {}), Error);
  path.lifts = {at, at};
  EXPECT_THROW(PlanTrajectory(m, {path}, o, {}), Error);
}

INSTANTIATE_TEST_SUITE_P(Modes, BothModes, ::testing::Values("onestep", "trajopt"));

TEST(Trajectory, LongWallMovesTheBase) {
  const auto& m = Robot();
  const PathInput wall = Wall(1.4, -1.5, 1.5, 0.6, 1.0);
  TrajectoryOptions o;
  const auto tr = PlanTrajectory(m, {wall}, o, {});
  ASSERT_TRUE(tr.ok());
  EXPECT_TRUE(FollowsWithinLimits(m, *tr, {wall}));
  const auto metrics = motion::ComputeMetrics(*tr, m);
  EXPECT_GT(metrics.base_travel_m, 1.0);
  EXPECT_GT(metrics.base_moves, 0);
}

TEST(Trajectory, TrajoptIsSmootherThanOneStep) {
  const auto& m = Robot();
  const PathInput wall = Wall(1.3, -0.8, 0.8, 0.6, 1.0);
  TrajectoryOptions o;
  const auto a = PlanTrajectory(m, {wall}, o, {});
  o.mode = "trajopt";
  const auto b = PlanTrajectory(m, {wall}, o, {});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(FollowsWithinLimits(m, *b, {wall}));
  const auto ma = motion::ComputeMetrics(*a, m), mb = motion::ComputeMetrics(*b, m);
  EXPECT_LT(mb.rms_jerk, ma.rms_jerk);
  std::printf("onestep: %.3f s, rms jerk %.4g | trajopt: %.3f s, rms jerk %.4g, max pos err %.3g mm\n", a->seconds,
              ma.rms_jerk, b->seconds, mb.rms_jerk, mb.max_pos_err * 1e3);
}

TEST(Trajectory, UnreachableWaypointsAreReportedWithWhy) {
  const auto& m = Robot();
  PathInput wall = Wall(0.95, -0.1, 0.1, 0.8, 0.8);
  wall.p[3] = Vec3(0.95, 0, 4.0);  // 4 m up: out of reach for arm and base alike
  for (const std::string mode : {"onestep", "trajopt"}) {
    TrajectoryOptions o;
    o.mode = mode;
    const auto tr = PlanTrajectory(m, {wall}, o, {});
    ASSERT_TRUE(tr.ok());
    EXPECT_EQ(CountUnreached(*tr), 1) << mode;
    for (const auto& p : tr->points) {
      if (p.waypoint == 3) {
        EXPECT_FALSE(p.reached);
        EXPECT_GT(p.pos_err, 1.0);
        EXPECT_NE(p.why.find("position error"), std::string::npos) << p.why;
      } else if (p.waypoint >= 0) {
        EXPECT_TRUE(p.reached) << mode << " waypoint " << p.waypoint;
      }
    }
    EXPECT_TRUE(motion::ValidateTrajectory(*tr, m).empty());
    EXPECT_NE(DescribeUnreached(*tr).find("waypoint 3"), std::string::npos);
  }
}

TEST(Trajectory, StartConfigurationAndStop) {
  const auto& m = Robot();
  const PathInput wall = Wall(0.95, -0.1, 0.1, 0.8, 0.8);
  TrajectoryOptions o;
  o.q_start = {0.1, -0.1, 0.2, 0, 0.6, 2.2, 0, 1.0, 0};
  const auto tr = PlanTrajectory(m, {wall}, o, {});
  ASSERT_TRUE(tr.ok());
  EXPECT_EQ(tr->points.front().q, o.q_start);
  EXPECT_EQ(tr->points.front().waypoint, -1);
  EXPECT_TRUE(FollowsWithinLimits(m, *tr, {wall}));
  o.q_start[4] = 3.0;  // joint_2 beyond its 2.24 rad limit
  EXPECT_THROW((void)PlanTrajectory(m, {wall}, o, {}), Error);
  o.q_start.clear();
  StopCondition stop;
  stop.cancel.Cancel();
  const auto c = PlanTrajectory(m, {wall}, o, stop);
  EXPECT_EQ(c.status(), Status::kCancelled);
}

TEST(Trajectory, BadPathsAndOptionsThrow) {
  const auto& m = Robot();
  TrajectoryOptions o;
  EXPECT_THROW((void)PlanTrajectory(m, {}, o, {}), Error);
  PathInput empty;
  EXPECT_THROW((void)PlanTrajectory(m, {empty}, o, {}), Error);
  PathInput bad = Wall(0.95, -0.1, 0.1, 0.8, 0.8);
  bad.n[2] = Vec3::Zero();
  EXPECT_THROW((void)PlanTrajectory(m, {bad}, o, {}), Error);
  bad = Wall(0.95, -0.1, 0.1, 0.8, 0.8);
  bad.p[1].x() = std::nan("");
  EXPECT_THROW((void)PlanTrajectory(m, {bad}, o, {}), Error);
  o.mode = "fast";
  EXPECT_THROW((void)PlanTrajectory(m, {Wall(0.95, -0.1, 0.1, 0.8, 0.8)}, o, {}), Error);
  o = {};
  o.ee = "tool0";
  EXPECT_THROW((void)PlanTrajectory(m, {Wall(0.95, -0.1, 0.1, 0.8, 0.8)}, o, {}), Error);
  // The size of the work before it is done: more waypoints than max_waypoints, or a dt of a
  // day between two waypoints, are refused with the figures named.
  o = {};
  o.max_waypoints = 5;
  try {
    (void)PlanTrajectory(m, {Wall(0.95, -0.1, 0.1, 0.8, 0.8)}, o, {});
    ADD_FAILURE() << "a path over max_waypoints was planned";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the trajectory stage's max_waypoints 5"), std::string::npos)
        << e.what();
  }
  o = {};
  o.dt = 86400;
  EXPECT_FALSE(o.Validate().empty());
  o.dt = 0.5;
  EXPECT_TRUE(o.Validate().empty());
}

TEST(Json, PathInputFromJsonReadsAndRejects) {
  const Json ok = ParseJson(R"({"format": "sweep.path.v1", "surface": "w", "sensor_width": 0.05,
      "standoff": 0.01, "waypoints": [{"p": [1, 0, 0.8], "n": [-2, 0, 0]}, {"p": [1, 0.02, 0.8], "n": [-1, 0, 0]}]})",
                            "test");
  const PathInput p = PathInputFromJson(ok);
  EXPECT_EQ(p.surface, "w");
  EXPECT_EQ(p.p.size(), 2u);
  EXPECT_DOUBLE_EQ(p.standoff, 0.01);
  EXPECT_EQ(p.p[1], Vec3(1, 0.02, 0.8));
  auto message = [](const std::string& text) {
    try {
      (void)PathInputFromJson(ParseJson(text, "test"));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"format": "sweep.path.v1", "waypoints": []})").find("empty"), std::string::npos);
  EXPECT_NE(message(R"({"format": "sweep.path.v1", "waypoints": [{"p": [0, 0, 0], "n": [0, 0, 0]}]})")
                .find("waypoints[0].n"),
            std::string::npos);
  EXPECT_NE(message(R"({"format": "sweep.path.v1", "waypoints": [{"p": [0, "a", 0], "n": [0, 0, 1]}]})")
                .find("waypoints[0].p"),
            std::string::npos);
  EXPECT_NE(message(R"({"format": "sweep.scene.v1", "waypoints": []})").find("sweep.path.v1"), std::string::npos);
  Json lifted = ok;
  lifted["lifts"] = {1};
  EXPECT_EQ(PathInputFromJson(lifted).lifts, std::vector<std::size_t>{1});
  lifted["lifts"] = {2};
  EXPECT_NE(message(lifted.dump()).find("lifts[0]"), std::string::npos);
}

TEST(Json, TrajectoryHasTheContractFieldsAndRoundTrips) {
  const auto& m = Robot();
  PathInput wall = Wall(0.95, -0.1, 0.1, 0.8, 0.8);
  wall.p[2] = Vec3(0.95, 0, 4.0);
  const auto tr = PlanTrajectory(m, {wall}, {}, {});
  ASSERT_TRUE(tr.ok());
  const Json j = ToJson(*tr);
  EXPECT_EQ(j["format"], "sweep.trajectory.v1");
  for (const char* k : {"robot", "mode", "ee", "joints", "seconds", "points"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["ee"], "probe_tip");
  EXPECT_EQ(j["joints"][0], "base_x");
  EXPECT_EQ(j["joints"][2], "base_yaw");
  EXPECT_EQ(j["joints"].size(), 9u);
  double t_prev = -1;
  for (const auto& p : j["points"]) {
    for (const char* k : {"t", "q", "waypoint", "pos_err", "ang_err", "limit_violation", "reached"})
      EXPECT_TRUE(p.contains(k)) << k;
    EXPECT_GT(p["t"].get<double>(), t_prev);
    t_prev = p["t"].get<double>();
    EXPECT_EQ(p["q"].size(), 9u);
  }
  const motion::Trajectory back = TrajectoryFromJson(ParseJson(j.dump(), "round trip"));
  ASSERT_EQ(back.points.size(), tr->points.size());
  EXPECT_EQ(back.joints, tr->joints);
  for (std::size_t k = 0; k < back.points.size(); ++k) {
    EXPECT_EQ(back.points[k].q, tr->points[k].q);
    EXPECT_EQ(back.points[k].reached, tr->points[k].reached);
    EXPECT_EQ(back.points[k].why, tr->points[k].why);
    EXPECT_EQ(back.points[k].waypoint, tr->points[k].waypoint);
  }
  EXPECT_THROW((void)TrajectoryFromJson(ParseJson(R"({"format": "sweep.trajectory.v0"})", "x")), Error);
}

TEST(LoadRobot, PlanarBaseInFrontOfAFixedArm) {
  ASSERT_TRUE(std::filesystem::exists(kVendor)) << "test data missing: " << kVendor;
  const robot::RobotModel m = robot::LoadRobot(kVendor, "end_effector_link", true);
  ASSERT_EQ(m.num_joints(), 9);
  EXPECT_EQ(m.joint_names()[0], "base_x");
  EXPECT_EQ(m.joint_names()[1], "base_y");
  EXPECT_EQ(m.joint_names()[2], "base_yaw");
  EXPECT_EQ(m.joint_names()[3], "joint_1");
  // A wall in front of the bare arm (its base on the floor): the planar base carries it.
  const PathInput wall = Wall(0.55, -0.1, 0.1, 0.3, 0.4);
  const auto tr = PlanTrajectory(m, {wall}, {}, {});
  ASSERT_TRUE(tr.ok());
  EXPECT_TRUE(FollowsWithinLimits(m, *tr, {wall}));
  // The default URDF already names its base joints: --planar-base keeps them.
  EXPECT_EQ(robot::LoadRobot(kDefault, "", true).num_joints(), 9);
  EXPECT_THROW(robot::LoadRobot(kDefault, "no_such_link", false), Error);
}

// The CLI end to end, when sweep-plan has been built next to this test.
TEST(Cli, SweepPlanTrajectoryExitCodes) {
  const std::string bin = std::string(SWEEP_BIN_DIR) + "/sweep-plan";
  if (!std::filesystem::exists(bin)) GTEST_SKIP() << "sweep-plan not built at " << bin;
  const auto dir = std::filesystem::temp_directory_path() / ("sweep_traj_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((dir / name).string()) << text;
    return (dir / name).string();
  };
  auto path_json = [](double z) {
    Json w = Json::array();
    for (int i = 0; i < 9; ++i) w.push_back({{"p", {0.95, -0.1 + 0.025 * i, i == 4 ? z : 0.8}}, {"n", {-1, 0, 0}}});
    return Json{{"format", "sweep.path.v1"}, {"surface", "w"}, {"sensor_width", 0.05}, {"standoff", 0.0},
                {"waypoints", w}}
        .dump();
  };
  const std::string good = write("good.json", path_json(0.8));
  const std::string far = write("far.json", path_json(4.0));
  const std::string notjson = write("bad.json", "{not json");
  const std::string noturdf = write("bad.urdf", "hello");
  auto run = [&](const std::string& args) {
    const std::string cmd = bin + " trajectory " + args + " > " + (dir / "out.json").string() + " 2> " +
                            (dir / "err.txt").string();
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(run("--robot " + kDefault + " --ee probe_tip --path " + good), 0);
  const Json out = LoadJsonFile((dir / "out.json").string());
  EXPECT_EQ(out["format"], "sweep.trajectory.v1");
  EXPECT_EQ(out["points"].size(), 9u);
  EXPECT_EQ(run("--robot " + kDefault + " --path " + good + " --mode trajopt --dt 0.5"), 0);
  EXPECT_EQ(run("--robot " + kDefault + " --path " + far), 3);
  EXPECT_EQ(LoadJsonFile((dir / "out.json").string())["points"][4]["reached"], false);
  EXPECT_EQ(run("--robot " + noturdf + " --path " + good), 2);
  EXPECT_EQ(run("--robot " + kDefault + " --path " + notjson), 2);
  EXPECT_EQ(run("--robot " + kDefault + " --ee nope --path " + good), 2);
  EXPECT_EQ(run("--robot " + kDefault + " --path " + good + " --mode fast"), 2);
  std::filesystem::remove_all(dir);
}

TEST(Trajectory, NoisyNormalsAreSmoothedAndArmStepsStaySmall) {
  // A wall scanned with noise: each waypoint's normal about 4 degrees off, one in 25 flipped (a
  // folded mesh). The tool follows the averaged normal: where a waypoint has neighbours on both
  // sides within the window, on average within 2 degrees of the true normal (the raw normals:
  // 4 degrees); nowhere turned round; every waypoint reached; and no arm joint moves more than
  // 10 degrees along a lane.
  const auto& m = Robot();
  PathInput wall = Wall(0.95, -0.25, 0.25, 0.6, 1.0);
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 0.05);
  for (std::size_t k = 0; k < wall.n.size(); ++k) {
    wall.n[k] = (Vec3(-1, 0, 0) + Vec3(0, g(rng), g(rng))).normalized();
    if (k % 25 == 12) wall.n[k] = -wall.n[k];
  }
  TrajectoryOptions o;
  const auto tr = PlanTrajectory(m, {wall}, o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  EXPECT_EQ(CountUnreached(*tr), 0) << DescribeUnreached(*tr);
  robot::KinematicsWorkspace ws(m);
  auto axis_error = [&](const motion::TrajectoryPoint& p) {
    robot::ForwardKinematics(m, p.q.data(), ws);
    return std::acos(std::clamp(ws.X_WE.linear().col(2).dot(Vec3(1, 0, 0)), -1.0, 1.0));
  };
  const motion::TrajectoryPoint* prev = nullptr;
  double sum_inner = 0, worst = 0, worst_step = 0;
  int inners = 0;
  for (const auto& p : tr->points) {
    if (p.waypoint < 0) continue;
    const auto k = static_cast<std::size_t>(p.waypoint);
    const bool inner = k > 0 && k + 1 < wall.p.size() && (wall.p[k - 1] - wall.p[k]).norm() < 0.03 &&
                       (wall.p[k + 1] - wall.p[k]).norm() < 0.03;
    const double e = axis_error(p);
    worst = std::max(worst, e);
    if (inner) {
      sum_inner += e;
      ++inners;
    }
    if (prev && (wall.p[k] - wall.p[static_cast<std::size_t>(prev->waypoint)]).norm() < 0.03)
      for (int j = m.base_joints(); j < m.num_joints(); ++j)
        worst_step = std::max(worst_step, std::abs(p.q[static_cast<std::size_t>(j)] - prev->q[static_cast<std::size_t>(j)]));
    prev = &p;
  }
  ASSERT_GT(inners, 50);
  EXPECT_LT(sum_inner / inners, 2.0 * M_PI / 180);
  EXPECT_LT(worst, 15 * M_PI / 180);
  EXPECT_LT(worst_step, 10.0 * M_PI / 180);
  // With the raw normals the tool turns round for the flipped ones (here, with no scene, it
  // can: the wall is only a path).
  o.normal_smoothing_m = 0;
  const auto raw = PlanTrajectory(m, {wall}, o, {});
  ASSERT_TRUE(raw.ok());
  double raw_worst = 0;
  for (const auto& p : raw->points)
    if (p.waypoint >= 0 && p.reached) raw_worst = std::max(raw_worst, axis_error(p));
  EXPECT_GT(raw_worst, M_PI / 2);
  o.normal_smoothing_m = -1;
  EXPECT_THROW(PlanTrajectory(m, {wall}, o, {}), Error);
}

TEST(Trajectory, ContinuousJointsNeverUnwindFullTurns) {
  // Wherever the arm restarts or the base is re-placed, continuous joints take the turn
  // nearest to where they come from: no joint changes by more than pi between two points.
  const auto& m = Robot();
  TrajectoryOptions o;
  const auto tr = PlanTrajectory(m, {Wall(0.95, -1.2, 1.2, 0.3, 1.5), Pipe()}, o, {});
  ASSERT_TRUE(tr.ok()) << tr.message();
  for (std::size_t k = 1; k < tr->points.size(); ++k)
    for (int j = 0; j < m.num_joints(); ++j)
      if (m.joint(j).continuous) {
        ASSERT_LE(std::abs(tr->points[k].q[static_cast<std::size_t>(j)] - tr->points[k - 1].q[static_cast<std::size_t>(j)]),
                  M_PI + 1e-9) << "point " << k << " joint " << m.joint(j).name;
      }
}

}  // namespace
}  // namespace sweep::planner
