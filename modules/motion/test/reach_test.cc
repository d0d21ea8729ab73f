// The arm's reachability map against the things it summarises: forward kinematics of random
// configurations it never saw (recall), IK on targets out of reach (it must not claim them), and
// its cached form on disk (round trip, corruption, a changed robot).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include "sweep/core/check.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/reachability.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {
namespace {

using geometry::Vec3;
using robot::RobotModel;

const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

const RobotModel& Legged() {
  static const RobotModel m = [] {
    RobotModel r = RobotModel::FromUrdfFile(kDefault);
    r.AddBodyDofs();
    return r;
  }();
  return m;
}

const ReachabilityMap& Map() {
  static const ReachabilityMap m = ReachabilityMap::Build(Legged());
  return m;
}

TEST(Reachability, DirectionBinsAreTheNearestDirections) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  int exact = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 a = Vec3(g(rng), g(rng), g(rng)).normalized();
    const int b = ReachabilityMap::DirectionBin(a);
    double best = -2;
    int nearest = -1;
    for (int k = 0; k < ReachabilityMap::kDirections; ++k)
      if (ReachabilityMap::Direction(k).dot(a) > best) {
        best = ReachabilityMap::Direction(k).dot(a);
        nearest = k;
      }
    exact += b == nearest;
  }
  EXPECT_EQ(exact, 2000);
}

TEST(Reachability, ToolPosesOfUnseenConfigurationsAreOnTheMap) {
  const RobotModel& m = Legged();
  const ReachabilityMap& map = Map();
  ASSERT_FALSE(map.empty());
  EXPECT_GT(map.reach_radius_m(), 0.5);
  EXPECT_LT(map.reach_radius_m(), 2.0);
  std::mt19937 rng(99);  // not the map's seed
  std::uniform_real_distribution<double> u(0, 1);
  robot::KinematicsWorkspace ws(m);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_joints());
  int hit = 0;
  const int trials = 3000;
  for (int i = 0; i < trials; ++i) {
    for (int j = 3; j < m.num_joints(); ++j) {
      const auto& jt = m.joint(j);
      q[j] = jt.bounded() ? jt.lower + u(rng) * (jt.upper - jt.lower) : -M_PI + 2 * M_PI * u(rng);
    }
    // A base pose anywhere: the map is in the base frame.
    q[0] = -3 + 6 * u(rng);
    q[1] = -3 + 6 * u(rng);
    q[2] = -M_PI + 2 * M_PI * u(rng);
    robot::ForwardKinematics(m, q.data(), ws);
    ToolTarget t{ws.X_WE.translation(), ws.X_WE.linear().col(2)};
    hit += map.ReachableFrom(q[0], q[1], q[2], t);
  }
  EXPECT_GT(hit, 0.97 * trials) << hit << " of " << trials;
}

TEST(Reachability, TargetsOutOfReachAreNotOnTheMapAndIkAgrees) {
  const RobotModel& m = Legged();
  const ReachabilityMap& map = Map();
  IkSolver ik(m, IkConfig{});
  const JointMask arm = AllJoints(m.num_joints()) & ~7u;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  int claimed = 0, checked = 0;
  for (int i = 0; i < 200; ++i) {
    // Far beyond the reach radius, or far above the robot.
    const double r = map.reach_radius_m() + 0.2 + u(rng), phi = 2 * M_PI * u(rng);
    for (const Vec3& p : {Vec3(r * std::cos(phi), r * std::sin(phi), u(rng) * 1.5), Vec3(0.3, 0, 3.5)}) {
      ToolTarget t{p, Vec3(0, 0, -1)};
      claimed += map.Reachable(p, t.axis_W);
      Eigen::VectorXd q = m.MidConfiguration();
      q.head<3>().setZero();
      if (i < 20) {
        ++checked;
        EXPECT_FALSE(ik.SolveWithRestarts(t, q.data(), arm, rng, 0.01).reached) << p.transpose();
      }
    }
  }
  EXPECT_EQ(claimed, 0);
  EXPECT_EQ(checked, 40);
}

TEST(Reachability, RoundTripCacheCorruptionAndAChangedRobot) {
  const RobotModel& m = Legged();
  ReachabilityConfig cfg;
  cfg.samples = 20000;
  const ReachabilityMap a = ReachabilityMap::Build(m, cfg);
  const std::string bytes = a.Serialize();
  const ReachabilityMap b = ReachabilityMap::Deserialize(bytes, "mem");
  EXPECT_EQ(a.marked_bins(), b.marked_bins());
  EXPECT_EQ(a.fingerprint(), b.fingerprint());
  EXPECT_DOUBLE_EQ(a.reach_radius_m(), b.reach_radius_m());
  std::string bad = bytes;
  bad[bad.size() / 2] ^= 0x5a;
  EXPECT_THROW(ReachabilityMap::Deserialize(bad, "mem"), Error);
  EXPECT_THROW(ReachabilityMap::Deserialize(bytes.substr(0, 100), "mem"), Error);
  EXPECT_THROW(ReachabilityMap::Deserialize("SWRM", "mem"), Error);
  EXPECT_THROW(ReachabilityMap::Deserialize("not a map at all", "mem"), Error);

  const auto dir = std::filesystem::temp_directory_path() / ("sweep_reach_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const ReachabilityMap c = ReachabilityMap::LoadOrBuild(m, cfg, dir.string());
  EXPECT_EQ(c.marked_bins(), a.marked_bins());
  const auto file = dir / fmt::format("reach-{:08x}.bin", a.fingerprint());
  ASSERT_TRUE(std::filesystem::is_regular_file(file));
  {  // A damaged cache file is rebuilt, not trusted.
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('\x7f');
  }
  const ReachabilityMap d = ReachabilityMap::LoadOrBuild(m, cfg, dir.string());
  EXPECT_EQ(d.marked_bins(), a.marked_bins());
  // Another robot (no body joints) has another fingerprint and its own file.
  const RobotModel planar = RobotModel::FromUrdfFile(kDefault);
  EXPECT_NE(ReachabilityMap::Fingerprint(planar, cfg), a.fingerprint());
  const ReachabilityMap e = ReachabilityMap::LoadOrBuild(planar, cfg, dir.string());
  EXPECT_NE(e.marked_bins(), a.marked_bins());
  std::size_t files = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir)) files += f.path().extension() == ".bin";
  EXPECT_EQ(files, 2u);
  std::filesystem::remove_all(dir);
}

TEST(Reachability, BadConfigAndFixedBaseAreRefused) {
  ReachabilityConfig cfg;
  cfg.cell_m = 0;
  cfg.samples = 10;
  EXPECT_EQ(cfg.Validate().size(), 2u);
  EXPECT_THROW(ReachabilityMap::Build(Legged(), cfg), Error);
  // A fixed-base arm: there is no base to place.
  const auto urdf = std::filesystem::temp_directory_path() / ("sweep_reach_arm_" + std::to_string(::getpid()) + ".urdf");
  std::ofstream(urdf) << R"(<robot name="arm"><link name="base"/><link name="l1"/><link name="tip"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
    <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" velocity="1" effort="1"/></joint></robot>)";
  const RobotModel fixed = RobotModel::FromUrdfFile(urdf.string());
  std::filesystem::remove(urdf);
  ASSERT_FALSE(fixed.has_planar_base());
  EXPECT_THROW(ReachabilityMap::Build(fixed), Error);
}

}  // namespace
}  // namespace sweep::motion
