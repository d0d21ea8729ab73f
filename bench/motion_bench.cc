// Motion benchmark: FK + Jacobian, warm and cold IK, Ipopt on the same IK problems, and both
// trajectory modes on the same 500-waypoint path, beside the anchors of docs/design.md#figures.
// Usage: motion_bench [OUT.json]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/robot/load.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/ipopt_ik.h"
#include "sweep/motion/trajectory.h"
#include "sweep/planner/trajectory.h"
#include "sweep/robot/kinematics.h"
#include "motion_bench_util.h"

namespace {

using sweep::bench::Clock;
using sweep::bench::Home;
using sweep::bench::Percentile;
using sweep::bench::Since;

using sweep::geometry::Vec3;
namespace motion = sweep::motion;
namespace robot = sweep::robot;

Eigen::VectorXd RandomArmQ(const robot::RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_joints());
  for (int i = 3; i < m.num_joints(); ++i) {
    const auto& j = m.joint(i);
    q[i] = j.bounded() ? std::uniform_real_distribution<double>(j.lower, j.upper)(rng)
                       : std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
  }
  return q;
}

/// 500 waypoints: 10 boustrophedon lanes on a vertical wall in front of the robot.
sweep::planner::PathInput Wall500(double x0, double half_width, double z_top, double dz) {
  sweep::planner::PathInput p;
  p.surface = "wall";
  for (int lane = 0; lane < 10; ++lane)
    for (int i = 0; i < 50; ++i) {
      const double u = -half_width + 2 * half_width * i / 49.0;
      p.p.push_back(Vec3(x0, lane % 2 ? -u : u, z_top - dz * lane));
      p.n.push_back(Vec3(-1, 0, 0));
    }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string urdf = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";
  const robot::RobotModel m = sweep::robot::LoadRobot(urdf, "", false);
  const int n = m.num_joints();
  nlohmann::json out;
  std::mt19937 rng(1);

  // FK + Jacobian.
  robot::KinematicsWorkspace ws(m);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 1000; ++i) qs.push_back(RandomArmQ(m, rng));
  double sink = 0;
  const int fk_reps = 200000;
  auto t0 = Clock::now();
  for (int i = 0; i < fk_reps; ++i) {
    robot::ForwardKinematics(m, qs[static_cast<std::size_t>(i % 1000)].data(), ws);
    robot::ComputeJacobian(m, ws);
    sink += ws.J(0, n - 1);
  }
  const double fk_us = Since(t0) / fk_reps * 1e6;

  motion::IkConfig ikc;
  motion::IkSolver ik(m, ikc);
  const motion::JointMask arm = motion::AllJoints(n) & ~7u;

  // Warm IK: 500 consecutive tool poses along a smooth arm motion (each reachable by
  // construction, 5-25 mm apart), each solved from the previous solution, base fixed.
  std::vector<motion::ToolTarget> targets;
  for (int k = 0; k < 500; ++k) {
    Eigen::VectorXd q = Home(m);
    for (int j = 3; j < n; ++j) q[j] += 0.4 * std::sin(2 * M_PI * k / 500.0 * (j - 2) + j);
    m.Clamp(q.data());
    robot::ForwardKinematics(m, q.data(), ws);
    targets.push_back({ws.X_WE.translation(), ws.X_WE.linear().col(2)});
  }
  std::vector<double> warm_us;
  int warm_ok = 0;
  {
    Eigen::VectorXd q = Home(m);
    ik.SolveWithRestarts(targets[0], q.data(), arm, rng, 1.0);
    for (std::size_t k = 1; k < targets.size(); ++k) {
      t0 = Clock::now();
      const motion::IkResult r = ik.Solve(targets[k], q.data(), arm, nullptr);
      warm_us.push_back(Since(t0) * 1e6);
      warm_ok += r.reached;
    }
  }

  // Cold IK: random reachable poses from one fixed home pose, random restarts within 5 ms.
  const int cold_trials = 1000;
  std::vector<motion::ToolTarget> cold;
  for (int i = 0; i < cold_trials; ++i) {
    robot::ForwardKinematics(m, RandomArmQ(m, rng).data(), ws);
    cold.push_back({ws.X_WE.translation(), ws.X_WE.linear().col(2)});
  }
  std::vector<double> cold_us;
  int cold_ok = 0;
  for (const auto& t : cold) {
    Eigen::VectorXd q = Home(m);
    t0 = Clock::now();
    const motion::IkResult r = ik.SolveWithRestarts(t, q.data(), arm, rng, 0.005);
    const double s = Since(t0);
    cold_us.push_back(s * 1e6);
    cold_ok += r.reached && s <= 0.005;
  }

  // Ipopt on the same IK problems (the first 100 warm and cold ones).
  std::vector<double> ip_warm_ms, ip_cold_ms;
  int ip_warm_ok = 0, ip_cold_ok = 0;
  {
    Eigen::VectorXd q = Home(m);
    ik.SolveWithRestarts(targets[0], q.data(), arm, rng, 1.0);
    for (std::size_t k = 1; k <= 100; ++k) {
      t0 = Clock::now();
      const motion::IkResult r = motion::SolveIkIpopt(m, ikc, targets[k], q.data(), arm);
      ip_warm_ms.push_back(Since(t0) * 1e3);
      ip_warm_ok += r.reached;
    }
    for (int i = 0; i < 100; ++i) {
      Eigen::VectorXd qc = Home(m);
      t0 = Clock::now();
      const motion::IkResult r = motion::SolveIkIpopt(m, ikc, cold[static_cast<std::size_t>(i)], qc.data(), arm);
      ip_cold_ms.push_back(Since(t0) * 1e3);
      ip_cold_ok += r.reached;
    }
  }

  // Both modes on the same 500-waypoint path, far enough that the base has to move.
  const sweep::planner::PathInput wide = Wall500(1.3, 1.5, 1.2, 0.08);
  nlohmann::json modes = nlohmann::json::object();
  std::printf("\n%-10s %8s %9s %10s %10s %10s %10s %9s %9s %6s %9s\n", "mode", "seconds", "unreached",
              "max_pos_mm", "rms_pos_mm", "max_ang_deg", "max_viol", "rms_acc", "rms_jerk", "base", "max_jump");
  for (const std::string mode : {"onestep", "trajopt"}) {
    sweep::planner::TrajectoryOptions o;
    o.mode = mode;
    t0 = Clock::now();
    const auto tr = sweep::planner::PlanTrajectory(m, {wide}, o, {});
    const double secs = Since(t0);
    if (!tr) {
      std::printf("%s failed: %s\n", mode.c_str(), tr.message().c_str());
      continue;
    }
    const motion::TrajectoryMetrics mt = motion::ComputeMetrics(*tr, m);
    const auto problems = motion::ValidateTrajectory(*tr, m);
    std::printf("%-10s %8.3f %9d %10.4f %10.4f %10.4f %10.2g %9.4f %9.4f %6d %9.4f\n", mode.c_str(), secs,
                mt.unreached, mt.max_pos_err * 1e3, mt.rms_pos_err * 1e3, mt.max_ang_err * 180 / M_PI,
                mt.max_limit_violation, mt.rms_acceleration, mt.rms_jerk, mt.base_moves, mt.max_joint_step);
    modes[mode] = {{"seconds", secs},
                   {"points", mt.points},
                   {"unreached", mt.unreached},
                   {"max_pos_err_m", mt.max_pos_err},
                   {"rms_pos_err_m", mt.rms_pos_err},
                   {"max_ang_err_rad", mt.max_ang_err},
                   {"max_limit_violation", mt.max_limit_violation},
                   {"validation_problems", problems.size()},
                   {"rms_acceleration", mt.rms_acceleration},
                   {"rms_jerk", mt.rms_jerk},
                   {"max_joint_step_rad", mt.max_joint_step},
                   {"base_moves", mt.base_moves},
                   {"duration_s", mt.duration_s}};
  }
  const double warm_med = Percentile(warm_us, 0.5), cold_med = Percentile(cold_us, 0.5);
  const double cold_rate = 100.0 * cold_ok / cold_trials;
  std::printf("\n%-44s %14s %24s %16s\n", "figure", "ours", "anchor", "goal");
  std::printf("%-44s %11.3f us %24s %16s\n", "FK + Jacobian, 9 DoF", fk_us, "-", "< 1 us");
  std::printf("%-44s %11.2f us %24s %16s\n", "IK warm median (500 poses along a motion)", warm_med,
              "TRAC-IK 400 us (publ.)", "<= 5 us");
  std::printf("%-44s %11.2f us %24s %16s\n", "IK warm p99", Percentile(warm_us, 0.99), "-", "-");
  std::printf("%-44s %12.1f %% %24s %16s\n", "IK warm reached", 100.0 * warm_ok / (targets.size() - 1), "-", "-");
  std::printf("%-44s %12.1f %% %24s %16s\n", "IK cold success within 5 ms (1000 poses)", cold_rate,
              "TRAC-IK 99.8 % (publ.)", ">= 99.8 %");
  std::printf("%-44s %11.1f us %24s %16s\n", "IK cold median", cold_med, "-", "-");
  std::printf("%-44s %11.3f ms %24s %16s\n", "Ipopt same IK, warm median (100)", Percentile(ip_warm_ms, 0.5),
              "~6 ms (docs/design.md)", "-");
  std::printf("%-44s %12.1f %% %24s %16s\n", "Ipopt warm reached", 1.0 * ip_warm_ok, "-", "-");
  std::printf("%-44s %11.3f ms %24s %16s\n", "DLS warm median on the same 100 (for scale)",
              Percentile(std::vector<double>(warm_us.begin(), warm_us.begin() + 100), 0.5) / 1e3, "-", "-");
  std::printf("%-44s %11.3f ms %24s %16s\n", "Ipopt same IK, cold median (100, no restart)",
              Percentile(ip_cold_ms, 0.5), "-", "-");
  std::printf("%-44s %12.1f %% %24s %16s\n", "Ipopt cold reached (no restarts)", 1.0 * ip_cold_ok, "-", "-");
  if (modes.contains("trajopt"))
    std::printf("%-44s %12.3f s %24s %16s\n", "trajopt 500 waypoints", modes["trajopt"]["seconds"].get<double>(),
                "not published", "<= 0.5 s");
  if (modes.contains("trajopt"))
    std::printf("%-44s %14.4f %24s %16s\n", "trajopt RMS jerk (rad/s^3)", modes["trajopt"]["rms_jerk"].get<double>(),
                "-", "<= 0.2");
  if (modes.contains("trajopt"))
    std::printf("%-44s %14.2g %24s %16s\n", "trajopt max limit violation", modes["trajopt"]["max_limit_violation"].get<double>(),
                "-", "0");

  out = {{"bench", "motion"},
         {"fk_jacobian_us", fk_us},
         {"ik_warm_median_us", warm_med},
         {"ik_warm_p99_us", Percentile(warm_us, 0.99)},
         {"ik_warm_reached", warm_ok},
         {"ik_cold_success_5ms_percent", cold_rate},
         {"ik_cold_median_us", cold_med},
         {"ipopt_ik_warm_median_ms", Percentile(ip_warm_ms, 0.5)},
         {"ipopt_ik_warm_reached_of_100", ip_warm_ok},
         {"ipopt_ik_cold_median_ms", Percentile(ip_cold_ms, 0.5)},
         {"ipopt_ik_cold_reached_of_100", ip_cold_ok},
         {"anchors", {{"trac_ik_ms", 0.4}, {"trac_ik_success_percent", 99.8}, {"ipopt_ms_design", 6.0}}},
         {"modes", modes},
         {"sink", sink}};
  if (argc > 1) {
    std::ofstream f(argv[1]);
    f << out.dump(2) << "\n";
  }
  return 0;
}
