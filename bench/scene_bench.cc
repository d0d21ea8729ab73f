// Scene benchmark (issue 11): the distance field and the robot's clearance against a 1 M-point
// scene, beside the brute-force point-sphere checker of collision.h on the same
// configurations; and OMPL's planners compared on base transfers in the demo's scene
// (the built-in plant scene, rendered and reconstructed as the demo does).
// Usage: scene_bench [OUT.json]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/motion/clearance.h"
#include "sweep/motion/collision.h"
#include "sweep/motion/distance_field.h"
#include "sweep/motion/transit.h"
#include "sweep/perception/config.h"
#include "sweep/perception/synth.h"
#include "sweep/planner/perception.h"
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

/// 1 M points on a room's surfaces: floor, three walls, pipes and a tank (2.5 mm apart or so).
std::vector<Vec3> MillionPoints(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> pts;
  pts.reserve(1'000'000);
  for (int i = 0; i < 1'000'000; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 6) {
      case 0: pts.emplace_back(-2 + 4 * a, -1 + 3 * b, 0.0); break;
      case 1: pts.emplace_back(-2 + 4 * a, 2.0, 2 * b); break;
      case 2: pts.emplace_back(-2.0, -1 + 3 * a, 2 * b); break;
      case 3: pts.emplace_back(2.0, -1 + 3 * a, 2 * b); break;
      case 4: {
        const double t = 2 * M_PI * a;
        pts.emplace_back(0.6 + 0.08 * std::cos(t), 1.0 + 0.08 * std::sin(t), 1.6 * b);
        break;
      }
      default: {
        const double t = 2 * M_PI * a;
        pts.emplace_back(-0.8 + 0.35 * std::cos(t), 1.2 + 0.35 * std::sin(t), 1.2 * b);
      }
    }
  }
  return pts;
}

}  // namespace

int main(int argc, char** argv) {
  nlohmann::json out = {{"bench", "scene"}};
  const robot::RobotModel m =
      sweep::planner::LoadRobot(std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf", "", false);

  // ---- 1. Distance queries against 1 M points ---------------------------------------------
  std::mt19937 rng(1);
  const auto pts = MillionPoints(rng);
  auto t0 = Clock::now();
  const motion::DistanceField field = motion::DistanceField::FromPoints(pts);
  const double build_s = Since(t0);
  const motion::SceneClearance clr(m, field);
  robot::KinematicsWorkspace ws(m);
  std::uniform_real_distribution<double> ux(-1.5, 1.5), uy(-0.5, 1.5), uyaw(-3, 3), uj(-0.5, 0.5);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < 20000; ++i) {
    Eigen::VectorXd q = Home(m);
    q[0] = ux(rng);
    q[1] = uy(rng);
    q[2] = uyaw(rng);
    for (int j = 3; j < m.num_joints(); ++j) q[j] += uj(rng);
    qs.push_back(q);
  }
  double sink = 0;
  t0 = Clock::now();
  for (const auto& q : qs) sink += clr.Evaluate(q.data(), ws).clearance;
  const double eval_us = 1e6 * Since(t0) / static_cast<double>(qs.size());
  t0 = Clock::now();
  int free = 0;
  for (const auto& q : qs) free += clr.AtLeast(q.data(), ws, 0.0);
  const double atleast_us = 1e6 * Since(t0) / static_cast<double>(qs.size());
  t0 = Clock::now();
  robot::ForwardKinematics(m, qs[0].data(), ws);
  for (const auto& q : qs) robot::ForwardKinematics(m, q.data(), ws);
  const double fk_us = 1e6 * Since(t0) / static_cast<double>(qs.size());
  // The anchor: exact point-sphere checks through a hash grid, on the first 2000 configurations.
  motion::Trajectory tr;
  tr.joints = m.joint_names();
  for (std::size_t i = 0; i < 2000; ++i) {
    motion::TrajectoryPoint p;
    p.q.assign(qs[i].data(), qs[i].data() + qs[i].size());
    tr.points.push_back(p);
  }
  motion::CollisionCheckConfig cc;
  cc.ignore_links = clr.excepted_links();
  t0 = Clock::now();
  const auto hits = motion::CheckCollisions(m, tr, pts, cc);
  const double brute_us = 1e6 * Since(t0) / 2000.0;  // includes building its grid once
  std::vector<bool> brute_hit(2000, false);
  for (const auto& h : hits) brute_hit[static_cast<std::size_t>(h.point)] = true;
  int agree = 0;
  for (std::size_t i = 0; i < 2000; ++i) agree += clr.AtLeast(qs[i].data(), ws, 0.0) == !brute_hit[i];
  std::printf("%-52s %14s %22s %12s\n", "figure", "ours", "anchor (brute force)", "goal");
  std::printf("%-52s %12.2f s %22s %12s\n", "distance field build, 1 M points", build_s, "-", "-");
  std::printf("%-52s %11.2f us %19.2f us %12s\n", "full-robot clearance query (FK incl.)", eval_us, brute_us, "<= 5 us");
  std::printf("%-52s %11.2f us %22s %12s\n", "full-robot validity check (AtLeast, FK incl.)", atleast_us, "-", "-");
  std::printf("%-52s %11.2f us %22s %12s\n", "  of which forward kinematics", fk_us, "-", "-");
  std::printf("%-52s %12.1f %% %22s %12s\n", "verdict agrees with brute force (2000 configs)", 100.0 * agree / 2000,
              "-", "-");
  std::printf("%-52s %14zu %22s %12s\n", "field nodes", field.num_nodes(), "-", "-");
  out["distance"] = {{"points", pts.size()},       {"build_s", build_s},     {"clearance_query_us", eval_us},
                     {"validity_check_us", atleast_us}, {"fk_us", fk_us},    {"brute_force_query_us", brute_us},
                     {"agree_percent", 100.0 * agree / 2000}, {"nodes", field.num_nodes()}, {"voxel_m", field.voxel()},
                     {"free_fraction", static_cast<double>(free) / static_cast<double>(qs.size())}};

  // ---- 2. OMPL planners on base transfers in the demo scene ---------------------------------
  const auto dir = std::filesystem::temp_directory_path() / "sweep_scene_bench";
  std::filesystem::remove_all(dir);
  sweep::perception::SynthOptions so;
  so.out_dir = dir.string();
  sweep::perception::SynthScene(so);
  sweep::planner::ScanSource src;
  src.rgbd_dir = dir.string();
  const auto scene = sweep::planner::ReconstructScene(src, sweep::perception::PerceptionConfig{}, "bench");
  std::filesystem::remove_all(dir);
  const motion::DistanceField demo = motion::DistanceField::FromPoints(scene.cloud.points);
  const motion::SceneClearance dc(m, demo);
  // Pairs of free base poses (arm folded) whose straight line is blocked.
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> pairs;
  std::mt19937 prng(7);
  std::uniform_real_distribution<double> bx(-1.8, 1.8), by(-0.2, 1.9);
  for (int tries = 0; tries < 20000 && pairs.size() < 12; ++tries) {
    Eigen::VectorXd a = Home(m), b = Home(m);
    a[0] = bx(prng), a[1] = by(prng), a[2] = uyaw(prng);
    b[0] = bx(prng), b[1] = by(prng), b[2] = uyaw(prng);
    if ((a.head<2>() - b.head<2>()).norm() < 1.0) continue;
    if (!dc.AtLeast(a.data(), ws, 0.0) || !dc.AtLeast(b.data(), ws, 0.0)) continue;
    if (motion::StraightLineFree(dc, a, b, 0.0, 0.01)) continue;
    pairs.emplace_back(a, b);
  }
  std::printf("\nOMPL planners on %zu blocked base transfers of the demo scene (%zu points), 2 s budget each\n",
              pairs.size(), scene.cloud.points.size());
  std::printf("%-12s %8s %12s %12s %14s %14s\n", "planner", "solved", "median s", "max s", "joint length",
              "base length m");
  nlohmann::json planners = nlohmann::json::object();
  for (const std::string name : {"rrtconnect", "rrtstar", "bitstar", "prm"}) {
    motion::CollisionFreeTransitConfig cfg;
    cfg.planner = name;
    cfg.time_budget_s = 2.0;
    int solved = 0;
    std::vector<double> secs, len, blen;
    for (const auto& [a, b] : pairs) {
      const auto r = motion::PlanCollisionFreeTransit(dc, a, b, cfg);
      secs.push_back(r.seconds);
      if (!r.solved) continue;
      ++solved;
      len.push_back(r.length);
      blen.push_back(r.base_length_m);
    }
    std::printf("%-12s %5d/%-2zu %12.3f %12.3f %14.3f %14.3f\n", name.c_str(), solved, pairs.size(),
                Percentile(secs, 0.5), secs.empty() ? 0.0 : *std::max_element(secs.begin(), secs.end()),
                Percentile(len, 0.5), Percentile(blen, 0.5));
    planners[name] = {{"solved", solved},
                      {"transfers", pairs.size()},
                      {"median_s", Percentile(secs, 0.5)},
                      {"median_joint_length", Percentile(len, 0.5)},
                      {"median_base_length_m", Percentile(blen, 0.5)}};
  }
  out["planners"] = planners;
  out["sink"] = sink;
  if (argc > 1) {
    std::ofstream f(argv[1]);
    f << out.dump(2) << "\n";
  }
  return 0;
}
