// Planned against performed (planner/execution.h): the comparison sweepd makes after every
// execution, on a trajectory planned here and "performed" from its own points.
#include <gtest/gtest.h>

#include <string>

#include "sweep/core/check.h"
#include "sweep/planner/execution.h"
#include "sweep/planner/trajectory.h"
#include "sweep/robot/kinematics.h"
#include "sweep/robot/load.h"

namespace sweep::planner {
namespace {

using geometry::Vec3;

const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

struct Fixture {
  robot::RobotModel model = robot::LoadRobot(kDefault, "", false);
  MissionInstance instance;
  motion::Trajectory trajectory;
  Fixture() {
    // A wall panel 0.4 m x 0.4 m at x = 0.95, swept in lanes 0.1 m apart with a 0.1 m sensor.
    PathInput wall;
    wall.surface = "wall";
    int lane = 0;
    for (double z = 0.9; z >= 0.6 - 1e-9; z -= 0.1, ++lane)
      for (int i = 0; i <= 16; ++i) {
        wall.p.push_back(Vec3(0.95, lane % 2 ? 0.2 - 0.025 * i : -0.2 + 0.025 * i, z));
        wall.n.push_back(Vec3(-1, 0, 0));
      }
    auto tr = PlanTrajectory(model, {wall}, {}, {});
    SWEEP_CHECK_MSG(tr.ok() && CountUnreached(*tr) == 0, "the test trajectory must reach every waypoint");
    trajectory = *tr;
    instance.sensor_width = 0.1;
    MissionSurface s;
    s.id = "wall";
    s.polygon.outer = {Vec3(0.95, -0.2, 0.55), Vec3(0.95, 0.2, 0.55), Vec3(0.95, 0.2, 0.95), Vec3(0.95, -0.2, 0.95)};
    instance.surfaces.push_back(s);
  }
  /// The trajectory's points as measured samples, those up to time t_max.
  std::vector<contracts::BridgeResult::Sample> Performed(double t_max = 1e300) const {
    std::vector<contracts::BridgeResult::Sample> out;
    for (const auto& p : trajectory.points)
      if (p.t <= t_max) out.push_back({p.t, p.q, 0.0});
    return out;
  }
};

TEST(CompareExecution, PerformedAsPlannedCoversWhatThePlanCovers) {
  const Fixture f;
  const auto c = CompareExecution(f.model, f.trajectory, f.Performed(), &f.instance);
  ASSERT_EQ(c.surfaces.size(), 1u);
  EXPECT_EQ(c.surfaces[0].surface, "wall");
  EXPECT_GT(c.surfaces[0].planned, 0.95);
  EXPECT_NEAR(c.surfaces[0].performed, c.surfaces[0].planned, 0.01);
  EXPECT_EQ(c.performed_samples, f.trajectory.points.size());
  ASSERT_EQ(c.planned_path.size(), f.trajectory.points.size());
  // The planned tool positions of the waypoints are on the wall.
  for (std::size_t k = 0; k < c.planned_path.size(); ++k)
    if (f.trajectory.points[k].waypoint >= 0) {
      EXPECT_NEAR(c.planned_path[k].x(), 0.95, 1e-3) << k;
    }
  ASSERT_TRUE(c.end_effector.has_value());
  EXPECT_LT((*c.end_effector - c.planned_path.back()).norm(), 1e-9);
  EXPECT_LE(c.performed_path.size(), c.performed_samples);
}

TEST(CompareExecution, AnExecutionStoppedHalfWayCoversAboutHalf) {
  const Fixture f;
  const double mid = 0.5 * f.trajectory.points.back().t;
  const auto c = CompareExecution(f.model, f.trajectory, f.Performed(mid), &f.instance);
  ASSERT_EQ(c.surfaces.size(), 1u);
  EXPECT_GT(c.surfaces[0].performed, 0.3);
  EXPECT_LT(c.surfaces[0].performed, 0.75);
  EXPECT_GT(c.surfaces[0].planned, 0.95) << "what was planned does not change";
  // Nothing performed: no coverage, no end effector.
  const auto none = CompareExecution(f.model, f.trajectory, {}, &f.instance);
  EXPECT_EQ(none.surfaces[0].performed, 0.0);
  EXPECT_FALSE(none.end_effector.has_value());
}

TEST(CompareExecution, ThePerformedPathIsKeptAtMostEvery20thOfASecond) {
  const Fixture f;
  // 65 samples 1/64 s apart (exact in binary): every 4th is kept, 0.0625 s >= 0.05 s apart.
  std::vector<contracts::BridgeResult::Sample> s;
  for (int k = 0; k <= 64; ++k) s.push_back({k / 64.0, f.trajectory.points[0].q, 0.0});
  const auto c = CompareExecution(f.model, f.trajectory, s, nullptr);
  EXPECT_EQ(c.performed_samples, 65u);
  EXPECT_EQ(c.performed_path.size(), 17u);
}

TEST(CompareExecution, WithoutThePlanOnlyThePathsAndSamplesOfTheOtherRobotAreRefused) {
  const Fixture f;
  const auto c = CompareExecution(f.model, f.trajectory, f.Performed(), nullptr);
  EXPECT_TRUE(c.surfaces.empty());
  EXPECT_EQ(c.planned_path.size(), f.trajectory.points.size());
  std::vector<contracts::BridgeResult::Sample> other = {{0.0, {0.1, 0.2, 0.3}, 0.0}};
  try {
    (void)CompareExecution(f.model, f.trajectory, other, &f.instance);
    FAIL() << "samples of another robot were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("performed sample 0 has 3 joint positions, the robot 9"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sweep::planner
