// Scene benchmark (issue 11): the distance field and the robot's clearance against a 1 M-point
// scene, beside the brute-force point-sphere checker of collision.h on the same
// configurations; and OMPL's planners compared on base transfers in the demo's scene
// (the built-in plant scene, rendered and reconstructed as the demo does); the arm's
// reachability map (recall, precision) and base placement with it beside the facing heuristic.
// Usage: scene_bench [OUT.json]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/robot/load.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/self_collision.h"
#include "sweep/motion/collision.h"
#include "sweep/motion/distance_field.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/reachability.h"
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
      sweep::robot::LoadRobot(std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf", "", false);

  // ---- 1. Distance queries against 1 M points ---------------------------------------------
  std::mt19937 rng(1);
  const auto pts = MillionPoints(rng);
  auto t0 = Clock::now();
  const motion::DistanceField field = motion::DistanceField::FromPoints(pts);
  const double build_s = Since(t0);
  motion::ClearanceConfig scene_only;
  scene_only.self_collision = false;  // the scene figures alone; self-collision is timed below
  const motion::SceneClearance clr(m, field, scene_only);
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
  {
    // Self-collision (motion/self_collision.h) on the same configurations, beside a brute force
    // over every sphere pair of non-neighbouring bodies.
    const motion::SelfCollision self(m);
    const auto& sp = m.collision_spheres();
    std::vector<int> bodies;
    for (const auto& s : sp) bodies.push_back(s.body);
    std::sort(bodies.begin(), bodies.end());
    bodies.erase(std::unique(bodies.begin(), bodies.end()), bodies.end());
    std::vector<long> rank(sp.size());
    for (std::size_t i = 0; i < sp.size(); ++i)
      rank[i] = std::lower_bound(bodies.begin(), bodies.end(), sp[i].body) - bodies.begin();
    auto t1 = Clock::now();
    int self_free = 0;
    for (const auto& q : qs) {
      robot::ForwardKinematics(m, q.data(), ws);
      self_free += self.AtLeast(ws, 0.0);
    }
    const double self_us = 1e6 * Since(t1) / static_cast<double>(qs.size());
    t1 = Clock::now();
    int brute_free = 0, agree_self = 0;
    std::vector<Vec3> c(sp.size());
    for (std::size_t k = 0; k < 2000; ++k) {
      robot::ForwardKinematics(m, qs[k].data(), ws);
      for (std::size_t i = 0; i < sp.size(); ++i) c[i] = robot::SphereCenter(m, ws, sp[i]);
      bool ok = true;
      for (std::size_t i = 0; i < sp.size() && ok; ++i)
        for (std::size_t j = 0; j < sp.size() && ok; ++j)
          if (rank[j] - rank[i] >= 2 && (c[i] - c[j]).norm() < sp[i].radius + sp[j].radius) ok = false;
      brute_free += ok;
      agree_self += ok == self.AtLeast(ws, 0.0);
    }
    const double brute_self_us = 1e6 * Since(t1) / 2000.0;
    std::printf("%-52s %11.2f us %19.2f us %12s\n", "self-collision check (AtLeast, FK incl.)", self_us, brute_self_us,
                "-");
    std::printf("%-52s %12.1f %% %22s %12s\n", "self-collision verdict agrees with brute force", 100.0 * agree_self / 2000,
                "-", "100 %");
    std::printf("%-52s %14zu %22s %12s\n", "self-collision body pairs checked", self.num_pairs(), "-", "-");
    sink += self_free + brute_free;
  }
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
  std::printf("%-16s %8s %12s %12s %14s %14s %12s\n", "planner", "solved", "median s", "max s", "joint length",
              "base length m", "feet in obst.");
  // A foot in an obstacle on the floor: a footprint more than 1 cm into the floor map (the
  // 3-D check leaves the legs out, so the joint-space planners walk them through low things).
  const motion::FloorMap floor(dc);
  auto feet_in = [&](const motion::FloorMap& map, const std::vector<Eigen::VectorXd>& v) {
    for (std::size_t i = 1; i < v.size(); ++i)
      for (int s = 0; s <= 50; ++s) {
        const Eigen::VectorXd q = v[i - 1] + (s / 50.0) * (v[i] - v[i - 1]);
        robot::ForwardKinematics(m, q.data(), ws);
        if (map.Clearance(ws) < -0.01) return true;
      }
    return false;
  };
  nlohmann::json planners = nlohmann::json::object();
  for (const std::string name : {"rrtconnect", "rrtstar", "bitstar", "prm", "se2-rrtconnect"}) {
    motion::CollisionFreeTransitConfig cfg;
    const bool se2 = name.rfind("se2-", 0) == 0;
    cfg.planner = se2 ? name.substr(4) : name;
    cfg.time_budget_s = 2.0;
    cfg.max_checks = 0;  // the planners compared at equal time
    int solved = 0, feet = 0;
    std::vector<double> secs, len, blen;
    for (const auto& [a, b] : pairs) {
      const auto r = se2 ? motion::PlanBaseTransit(dc, &floor, a, b, cfg) : motion::PlanCollisionFreeTransit(dc, a, b, cfg);
      secs.push_back(r.seconds);
      if (!r.solved) continue;
      ++solved;
      feet += feet_in(floor, r.vertices);
      len.push_back(r.length);
      blen.push_back(r.base_length_m);
    }
    std::printf("%-16s %5d/%-2zu %12.3f %12.3f %14.3f %14.3f %12d\n", name.c_str(), solved, pairs.size(),
                Percentile(secs, 0.5), secs.empty() ? 0.0 : *std::max_element(secs.begin(), secs.end()),
                Percentile(len, 0.5), Percentile(blen, 0.5), feet);
    planners[name] = {{"solved", solved},
                      {"transfers", pairs.size()},
                      {"median_s", Percentile(secs, 0.5)},
                      {"median_joint_length", Percentile(len, 0.5)},
                      {"median_base_length_m", Percentile(blen, 0.5)},
                      {"feet_in_obstacles", feet}};
  }
  out["planners"] = planners;

  // ---- 2b. Low obstacles: pipes on the floor, lower than the trunk --------------------------
  // The demo scene with three pipes 0.16 m thick lying on the floor: the 3-D check leaves the
  // legs out, so a joint-space transfer (even the straight line) may walk a leg through one.
  std::vector<Vec3> low = scene.cloud.points;
  for (const auto& [x0, y0, len] : {std::tuple{-1.2, 0.6, 1.0}, std::tuple{0.4, 1.2, 1.0}, std::tuple{-0.2, 0.2, 0.8}})
    for (double t = 0; t <= len; t += 0.01)
      for (int k = 0; k < 24; ++k) {
        const double a = k * 2 * M_PI / 24;
        low.emplace_back(x0 + t, y0 + 0.08 * std::cos(a), 0.08 + 0.08 * std::sin(a));
      }
  const motion::DistanceField low_field = motion::DistanceField::FromPoints(low);
  const motion::SceneClearance lc(m, low_field);
  const motion::FloorMap low_floor(lc);
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> crossing;  // free ends, a pipe between them
  for (int tries = 0; tries < 40000 && crossing.size() < 12; ++tries) {
    Eigen::VectorXd a = Home(m), b = Home(m);
    a[0] = bx(prng), a[1] = by(prng), a[2] = uyaw(prng);
    b[0] = bx(prng), b[1] = by(prng), b[2] = uyaw(prng);
    if ((a.head<2>() - b.head<2>()).norm() < 1.0) continue;
    robot::ForwardKinematics(m, a.data(), ws);
    if (!lc.AtLeast(a.data(), ws, 0.0) || !low_floor.Free(ws)) continue;
    robot::ForwardKinematics(m, b.data(), ws);
    if (!lc.AtLeast(b.data(), ws, 0.0) || !low_floor.Free(ws)) continue;
    if (!feet_in(low_floor, {a, b})) continue;
    crossing.emplace_back(a, b);
  }
  std::printf("\nbase transfers across pipes lying on the floor (%zu, demo scene + 3 pipes 0.16 m thick), 2 s each\n",
              crossing.size());
  std::printf("%-16s %8s %12s %14s %12s\n", "planner", "solved", "median s", "base length m", "feet in pipe");
  nlohmann::json lows = nlohmann::json::object();
  for (const bool se2 : {false, true}) {
    motion::CollisionFreeTransitConfig cfg;
    cfg.time_budget_s = 2.0;
    cfg.max_checks = 0;
    int solved = 0, feet = 0;
    std::vector<double> secs, blen;
    for (const auto& [a, b] : crossing) {
      const auto r = se2 ? motion::PlanBaseTransit(lc, &low_floor, a, b, cfg) : motion::PlanCollisionFreeTransit(lc, a, b, cfg);
      secs.push_back(r.seconds);
      if (!r.solved) continue;
      ++solved;
      feet += feet_in(low_floor, r.vertices);
      blen.push_back(r.base_length_m);
    }
    const char* name = se2 ? "se2-rrtconnect" : "rrtconnect";
    std::printf("%-16s %5d/%-2zu %12.3f %14.3f %12d\n", name, solved, crossing.size(), Percentile(secs, 0.5),
                Percentile(blen, 0.5), feet);
    lows[name] = {{"solved", solved}, {"transfers", crossing.size()}, {"median_s", Percentile(secs, 0.5)},
                  {"median_base_length_m", Percentile(blen, 0.5)}, {"feet_in_obstacles", feet}};
  }
  out["low_obstacles"] = lows;

  // ---- 3. The reachability map and base placement -----------------------------------------
  // The legged robot of the demo (body degrees of freedom), its map built here (no cache).
  robot::RobotModel legged = m;
  legged.AddBodyDofs();
  auto t_map = Clock::now();
  const motion::ReachabilityMap map = motion::ReachabilityMap::Build(legged);
  const double map_s = Since(t_map);
  // Recall: tool poses of random configurations the map never saw. Precision: random targets
  // the map claims, solved by IK with restarts (5 ms) from the base at the origin.
  std::mt19937 rrng(31);
  std::uniform_real_distribution<double> u01(0, 1);
  robot::KinematicsWorkspace lws(legged);
  int recall_hits = 0;
  const int recall_n = 5000;
  for (int i = 0; i < recall_n; ++i) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(legged.num_joints());
    for (int j = 3; j < legged.num_joints(); ++j) {
      const auto& jt = legged.joint(j);
      q[j] = jt.bounded() ? jt.lower + u01(rrng) * (jt.upper - jt.lower) : -M_PI + 2 * M_PI * u01(rrng);
    }
    robot::ForwardKinematics(legged, q.data(), lws);
    recall_hits += map.Reachable(lws.X_WE.translation(), Vec3(lws.X_WE.linear().col(2)));
  }
  motion::IkSolver lik(legged, motion::IkConfig{});
  const motion::JointMask arm_mask = motion::AllJoints(legged.num_joints()) & ~7u;
  int claimed = 0, confirmed = 0;
  for (int tries = 0; tries < 200000 && claimed < 300; ++tries) {
    const double r = map.reach_radius_m() * std::sqrt(u01(rrng)), a = 2 * M_PI * u01(rrng);
    const Vec3 p(r * std::cos(a), r * std::sin(a), 1.8 * u01(rrng));
    const Vec3 ax = Vec3(u01(rrng) - 0.5, u01(rrng) - 0.5, u01(rrng) - 0.5).normalized();
    if (!map.Reachable(p, ax)) continue;
    ++claimed;
    Eigen::VectorXd q = legged.MidConfiguration();
    q.head<3>().setZero();
    confirmed += lik.SolveWithRestarts({p, ax}, q.data(), arm_mask, rrng, 0.005).reached;
  }
  std::printf("\nreachability map of the legged robot: %.2f s for %d samples, %zu bins marked, reach radius %.2f m\n",
              map_s, map.samples(), map.marked_bins(), map.reach_radius_m());
  std::printf("%-52s %12.1f %%\n", "recall (tool poses of unseen configurations)", 100.0 * recall_hits / recall_n);
  std::printf("%-52s %12.1f %%\n", "precision (claimed targets IK reaches in 5 ms)", 100.0 * confirmed / std::max(claimed, 1));
  out["reachability"] = {{"build_s", map_s}, {"samples", map.samples()}, {"bins", map.marked_bins()},
                         {"reach_radius_m", map.reach_radius_m()}, {"recall_percent", 100.0 * recall_hits / recall_n},
                         {"precision_percent", 100.0 * confirmed / std::max(claimed, 1)}};

  // Placement side by side: a wall 3 m wide and 0.2-1.6 m high in the demo scene's frame, lanes
  // 10 cm apart, with the wall and floor as the scene; the map against the facing heuristic.
  sweep::planner::PathInput wall;
  wall.surface = "wall";
  std::vector<Vec3> wall_pts;
  {
    int lane = 0;
    for (double z = 1.6; z >= 0.2 - 1e-9; z -= 0.1, ++lane)
      for (int i = 0; i <= 75; ++i) {
        wall.p.push_back(Vec3(lane % 2 ? 1.5 - i * 0.04 : -1.5 + i * 0.04, 2.2, z));
        wall.n.push_back(Vec3(0, -1, 0));
      }
    for (double x = -1.8; x <= 1.8; x += 0.01)
      for (double z = 0; z <= 1.9; z += 0.01) wall_pts.emplace_back(x, 2.2, z);
    for (double x = -1.8; x <= 1.8; x += 0.02)
      for (double y = -0.5; y <= 2.2; y += 0.02) wall_pts.emplace_back(x, y, 0.0);
  }
  auto wall_field = std::make_shared<const motion::DistanceField>(motion::DistanceField::FromPoints(wall_pts));
  auto shared_map = std::make_shared<const motion::ReachabilityMap>(map);
  std::printf("\nbase placement on a 3 m x 1.4 m wall (%zu waypoints), legged robot, with the scene\n", wall.p.size());
  std::printf("%-22s %10s %10s %12s %12s %10s\n", "placement", "reached", "seconds", "duration s", "transfers %",
              "base moves");
  nlohmann::json placement = nlohmann::json::object();
  for (const bool use_map : {true, false}) {
    sweep::planner::TrajectoryOptions o;
    o.scene = wall_field;
    o.reach_map = use_map;
    o.reachability = use_map ? shared_map : nullptr;
    const auto t0 = Clock::now();
    const auto tr = sweep::planner::PlanTrajectory(legged, {wall}, o, {});
    const double secs = Since(t0);
    if (!tr) {
      std::printf("%s failed: %s\n", use_map ? "map" : "heuristic", tr.message().c_str());
      continue;
    }
    int reached = 0, moves = 0;
    double transfer = 0;
    const auto& P = tr->points;
    for (std::size_t k = 0; k < P.size(); ++k) {
      reached += P[k].waypoint >= 0 && P[k].reached;
      if (k > 0 && P[k].waypoint < 0) transfer += P[k].t - P[k - 1].t;
      if (k > 0 && std::abs(P[k].q[0] - P[k - 1].q[0]) + std::abs(P[k].q[1] - P[k - 1].q[1]) > 1e-6 &&
          P[k - 1].waypoint >= 0)
        ++moves;
    }
    const double dur = P.back().t - P.front().t;
    const char* name = use_map ? "reachability map" : "facing heuristic";
    std::printf("%-22s %5d/%-4zu %10.2f %12.0f %12.1f %10d\n", name, reached, wall.p.size(), secs, dur,
                100.0 * transfer / dur, moves);
    placement[use_map ? "map" : "heuristic"] = {{"reached", reached}, {"waypoints", wall.p.size()}, {"seconds", secs},
                                                {"duration_s", dur}, {"transfer_percent", 100.0 * transfer / dur},
                                                {"base_moves", moves}};
  }
  out["placement"] = placement;
  out["sink"] = sink;
  if (argc > 1) {
    std::ofstream f(argv[1]);
    f << out.dump(2) << "\n";
  }
  return 0;
}
