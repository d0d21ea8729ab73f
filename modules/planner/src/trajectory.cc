#include "sweep/planner/trajectory.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <cmath>
#include <optional>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/geometry/cloud_io.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/planner/perception.h"
#include "sweep/motion/ik.h"
#include "sweep/motion/onestep.h"
#include "sweep/motion/trajopt.h"
#include "sweep/motion/transit.h"

namespace sweep::planner {

using geometry::Vec3;
using motion::Trajectory;
using motion::TrajectoryPoint;

std::vector<std::string> TrajectoryOptions::Validate() const {
  std::vector<std::string> p;
  if (mode != "onestep" && mode != "trajopt")
    p.push_back(fmt::format("mode must be onestep or trajopt, got '{}'", mode));
  if (!(dt >= 0 && dt <= 60)) p.push_back(fmt::format("dt must be in [0, 60] s, got {}", dt));
  if (max_waypoints < 1) p.push_back(fmt::format("max_waypoints must be >= 1, got {}", max_waypoints));
  if (!(tool_speed > 0) || !std::isfinite(tool_speed))
    p.push_back(fmt::format("tool_speed must be > 0, got {}", tool_speed));
  if (!(position_tolerance_m > 0))
    p.push_back(fmt::format("position_tolerance_m must be > 0, got {}", position_tolerance_m));
  if (!(angle_tolerance_rad > 0))
    p.push_back(fmt::format("angle_tolerance_rad must be > 0, got {}", angle_tolerance_rad));
  if (!(max_joint_step > 0)) p.push_back(fmt::format("max_joint_step must be > 0, got {}", max_joint_step));
  if (!(clearance_margin_m >= 0) || !std::isfinite(clearance_margin_m))
    p.push_back(fmt::format("clearance_margin_m must be >= 0, got {}", clearance_margin_m));
  if (!(normal_smoothing_m >= 0 && normal_smoothing_m <= 1))
    p.push_back(fmt::format("normal_smoothing_m must be in [0, 1], got {}", normal_smoothing_m));
  if (!(transit_budget_s > 0)) p.push_back(fmt::format("transit_budget_s must be > 0, got {}", transit_budget_s));
  for (const auto& e : transit.Validate()) p.push_back("transit." + e);
  for (const auto& e : reach_config.Validate()) p.push_back("reach_config." + e);
  return p;
}

namespace {

struct Planned {
  TrajectoryPoint point;
  std::optional<motion::ToolTarget> target;  ///< pulled on by trajopt (reached waypoints)
  std::optional<motion::ToolTarget> goal;    ///< the waypoint's target, for the errors
  std::string blocked;                       ///< why the robot holds instead (scene)
  std::string unplaced;                      ///< why no base pose serves it (reachability map)
  bool held = false;                         ///< unreached: the robot stays where it was
};

std::vector<motion::ToolTarget> Targets(const PathInput& path, std::size_t index, double smoothing_m) {
  const std::string where = fmt::format("paths[{}] ('{}')", index, path.surface);
  SWEEP_THROW_UNLESS(!path.p.empty(), "{}: the path has no waypoints", where);
  SWEEP_THROW_UNLESS(path.p.size() == path.n.size(), "{}: {} points but {} normals", where,
                     path.p.size(), path.n.size());
  SWEEP_THROW_UNLESS(std::isfinite(path.standoff), "{}: standoff must be finite", where);
  const std::size_t N = path.p.size();
  for (std::size_t i = 0; i < path.lifts.size(); ++i)
    SWEEP_THROW_UNLESS(path.lifts[i] >= 1 && path.lifts[i] < N && (i == 0 || path.lifts[i] > path.lifts[i - 1]),
                       "{}: lifts[{}] = {} is no increasing waypoint index in [1, {})", where, i, path.lifts[i], N);
  std::vector<Vec3> n(N);
  for (std::size_t k = 0; k < N; ++k) {
    SWEEP_THROW_UNLESS(path.p[k].allFinite(), "{}: waypoints[{}].p is not finite", where, k);
    SWEEP_THROW_UNLESS(path.n[k].allFinite() && path.n[k].norm() > 1e-9,
                       "{}: waypoints[{}].n must be a finite non-zero vector", where, k);
    n[k] = path.n[k].normalized();
  }
  // The normals of a scanned surface are noisy (a few degrees from one waypoint to the next,
  // flipped where a mesh folds): the tool follows their average over smoothing_m of path on
  // either side, each neighbour oriented with the majority.
  std::vector<Vec3> axis = n;
  if (smoothing_m > 0 && N > 2) {
    std::vector<double> s(N, 0.0);  // arc length; a lift is farther than any window
    for (std::size_t k = 1; k < N; ++k)
      s[k] = s[k - 1] + (path.p[k] - path.p[k - 1]).norm() +
             (std::binary_search(path.lifts.begin(), path.lifts.end(), k) ? 10.0 : 0.0);  // (smoothing_m <= 1)
    for (std::size_t k = 0; k < N; ++k) {
      // The majority's side from every normal within twice the window, ...
      Vec3 m0 = Vec3::Zero();
      for (std::size_t j = k; j < N && s[j] - s[k] <= 2 * smoothing_m; ++j) m0 += n[j];
      for (std::size_t j = k; j-- > 0 && s[k] - s[j] <= 2 * smoothing_m;) m0 += n[j];
      if (m0.norm() < 1e-9) m0 = n[k];
      // ... then the mean over pairs of neighbours symmetric about k (so that a smooth curved
      // surface keeps its direction), each oriented to the majority's side.
      auto side = [&](const Vec3& v) { return v.dot(m0) >= 0 ? v : Vec3(-v); };
      Vec3 m = side(n[k]);
      for (std::size_t i = 1; i <= k && k + i < N && s[k] - s[k - i] <= smoothing_m && s[k + i] - s[k] <= smoothing_m; ++i)
        m += side(n[k - i]) + side(n[k + i]);
      if (m.norm() > 1e-9) axis[k] = m.normalized();
    }
  }
  std::vector<motion::ToolTarget> t(N);
  for (std::size_t k = 0; k < N; ++k) {
    t[k].p_W = path.p[k] + path.standoff * axis[k];
    t[k].axis_W = -axis[k];
  }
  return t;
}

double StepTime(const robot::RobotModel& model, const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                double nominal) {
  double dt = std::max(nominal, 1e-3);
  for (int j = 0; j < model.num_joints(); ++j)
    dt = std::max(dt, std::abs(b[j] - a[j]) / (0.95 * model.joint(j).velocity));
  return dt;
}

// Appends the transfer through `vertices` (straight joint-space pieces, each time-scaled from
// rest to rest); the last vertex is left for the caller, which adds it as the waypoint point.
void AppendTransit(const robot::RobotModel& model, const std::vector<Eigen::VectorXd>& vertices,
                   const std::string& surface, std::vector<Planned>& out, double& t) {
  // Transfers sampled every 0.25 s: dense enough for the bridge's interpolation, and each
  // sample is a block of the trajectory optimisation.
  motion::TransitConfig tc;
  tc.sample_dt_s = 0.25;
  for (std::size_t v = 1; v < vertices.size(); ++v) {
    const auto pts = motion::JointTransit(model, vertices[v - 1], vertices[v], tc);
    const bool last_piece = v + 1 == vertices.size();
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (last_piece && i + 1 == pts.size()) break;
      Planned p;
      p.point.t = t + pts[i].first;
      p.point.q.assign(pts[i].second.data(), pts[i].second.data() + pts[i].second.size());
      p.point.surface = surface;
      out.push_back(std::move(p));
    }
    t += pts.empty() ? 0.0 : pts.back().first;
  }
}

// From q_prev (serving `from`) to `to` through `steps` targets along the segment between them,
// each solved warm-started from the one before with the null space held there. True when every
// target is reached (and clear, with the solver's scene) and the whole move stays within
// max_step per joint; q_out is then the configuration at `to`.
bool FollowInSteps(motion::IkSolver& ik, const motion::ToolTarget& from, const motion::ToolTarget& to,
                   const Eigen::VectorXd& q_prev, motion::JointMask active, double max_step, Eigen::VectorXd& q_out,
                   int steps = 4) {
  Eigen::VectorXd q = q_prev;
  for (int j = 1; j <= steps; ++j) {
    const double a = static_cast<double>(j) / steps;
    motion::ToolTarget t;
    t.p_W = (1 - a) * from.p_W + a * to.p_W;
    const Vec3 axis = (1 - a) * from.axis_W + a * to.axis_W;
    t.axis_W = axis.norm() > 1e-9 ? Vec3(axis.normalized()) : to.axis_W;
    const Eigen::VectorXd held = q;
    const motion::IkResult r = ik.Solve(t, q.data(), active, held.data());
    if (!r.ok()) return false;
  }
  if ((q - q_prev).cwiseAbs().maxCoeff() > max_step) return false;
  q_out = q;
  return true;
}

std::string DescribeCollision(const motion::SceneClearance& clr, const Eigen::VectorXd& q,
                              const Vec3* served = nullptr) {
  robot::KinematicsWorkspace ws(clr.model());
  if (!clr.SelfFree(q.data(), ws)) return "in self-collision: " + clr.self()->Describe(clr.self()->Evaluate(ws));
  const motion::ClearanceResult c = clr.Evaluate(q.data(), ws);
  if (served) {
    const double tool = clr.ToolClearance(ws, served, 1);
    if (tool < 0 && tool < c.clearance) {
      // Near the floor (z = 0) on a wall, the usual cause is a path lower than the tool's radius.
      const std::string hint =
          served->z() < 0.15 ? fmt::format(" (the waypoint is {:.3f} m above the floor: plan coverage with a floor "
                                           "clearance, e.g. coverage_floor_clearance_m)", served->z())
                             : std::string();
      return fmt::format("in collision: the tool is {:.3f} m inside the scene more than {:.2f} m from the waypoint{}",
                         -tool, clr.tool_exempt_m(), hint);
    }
  }
  const int near = clr.field().NearestPoint(c.at);
  const Vec3 o = near >= 0 ? clr.field().points()[static_cast<std::size_t>(near)] : c.at;
  return fmt::format("in collision: {} has clearance {:.3f} m, scene point ({:.3f}, {:.3f}, {:.3f})",
                     clr.Describe(c.sphere), c.clearance, o.x(), o.y(), o.z());
}

}  // namespace

Expected<Trajectory> PlanTrajectory(const robot::RobotModel& model,
                                    const std::vector<PathInput>& paths,
                                    const TrajectoryOptions& options, const StopCondition& stop,
                                    const std::function<void(double)>& progress) {
  const auto t_start = std::chrono::steady_clock::now();
  const auto problems = options.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad trajectory options: {}", fmt::join(problems, "; "));
  SWEEP_THROW_UNLESS(!paths.empty(), "no paths given to plan a trajectory for");
  std::size_t waypoints = 0;
  for (const auto& p : paths) waypoints += p.p.size();
  SWEEP_THROW_UNLESS(waypoints <= static_cast<std::size_t>(options.max_waypoints),
                     "the paths have {} waypoints together, more than the trajectory stage's max_waypoints {} "
                     "(about 1 ms each); plan fewer surfaces per mission or a wider sensor width", waypoints,
                     options.max_waypoints);
  SWEEP_THROW_UNLESS(options.ee.empty() || options.ee == model.ee_link(),
                     "ee '{}' differs from the robot model's end effector '{}'", options.ee,
                     model.ee_link());
  SWEEP_THROW_UNLESS(!options.planar_base || model.has_planar_base(),
                     "planar_base requested but robot '{}' has no planar base (load it with one)",
                     model.name());
  const int n = model.num_joints();
  std::vector<std::vector<motion::ToolTarget>> targets;
  for (std::size_t s = 0; s < paths.size(); ++s) targets.push_back(Targets(paths[s], s, options.normal_smoothing_m));

  Eigen::VectorXd q = model.MidConfiguration();
  if (model.has_planar_base()) q.head<3>().setZero();
  const bool explicit_start = !options.q_start.empty();
  if (explicit_start) {
    SWEEP_THROW_UNLESS(static_cast<int>(options.q_start.size()) == n,
                       "q_start has {} values, robot '{}' has {} joints", options.q_start.size(),
                       model.name(), n);
    q = Eigen::Map<const Eigen::VectorXd>(options.q_start.data(), n);
    SWEEP_THROW_UNLESS(q.allFinite(), "q_start contains NaN or infinity");
    SWEEP_THROW_UNLESS(motion::PositionLimitViolation(model, options.q_start) <= 1e-9,
                       "q_start is outside the joint limits (by {})",
                       motion::PositionLimitViolation(model, options.q_start));
  }
  auto stopped = [&]() -> Expected<Trajectory> {
    return Expected<Trajectory>(stop.reason(), stop.reason() == Status::kCancelled ? "trajectory planning cancelled"
                                                                                 : "trajectory planning hit its deadline");
  };

  motion::OneStepConfig cfg;
  cfg.ik.position_tolerance_m = options.position_tolerance_m;
  cfg.ik.angle_tolerance_rad = options.angle_tolerance_rad;
  cfg.ignore_last_joint = options.ignore_last_joint;
  motion::OneStepPlanner onestep(model, cfg);
  std::shared_ptr<const motion::ReachabilityMap> reach = options.reachability;
  if (!reach && options.reach_map && model.has_planar_base()) {
    const auto t_map = std::chrono::steady_clock::now();
    reach = std::make_shared<const motion::ReachabilityMap>(
        motion::ReachabilityMap::LoadOrBuild(model, options.reach_config, options.reach_cache_dir, stop));
    log::Debug("reachability map of '{}': {} bins marked from {} samples, reach radius {:.2f} m, {:.2f} s",
               model.name(), reach->marked_bins(), reach->samples(), reach->reach_radius_m(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_map).count());
  }
  if (reach && options.reach_map && model.has_planar_base()) onestep.SetReachabilityMap(reach.get());
  std::unique_ptr<motion::SceneClearance> clr;
  if (options.scene && !options.scene->empty()) {
    clr = std::make_unique<motion::SceneClearance>(model, *options.scene, options.clearance);
    if (clr->checked_spheres().empty()) {
      // Nothing to check (a URDF whose collision elements are all meshes): say so rather than
      // report a clearance that measured nothing.
      log::Warn("robot '{}' has no collision geometry to check against the scene ({} mesh collision elements "
                "are not converted to spheres yet): clearance is not checked",
                model.name(), model.skipped_collision_meshes());
      clr.reset();
    }
  }
  // Without a scene the robot's own bodies are still kept apart: checked against an empty
  // field (no floor map, no lift-offs, no clearance reported). The IK judges its results once
  // per solve instead of in every iteration (in its merit the body pairs made planning 5x slower).
  const motion::DistanceField no_scene;
  std::unique_ptr<motion::SceneClearance> selfc;
  if (!clr && options.clearance.self_collision && !model.collision_spheres().empty()) {
    selfc = std::make_unique<motion::SceneClearance>(model, no_scene, options.clearance);
    if (!selfc->self() || selfc->self()->num_pairs() == 0) selfc.reset();
  }
  // What every configuration and step is checked against: the scene (the robot's bodies
  // included), else the robot's bodies alone, else nothing.
  const motion::SceneClearance* chk = clr ? clr.get() : selfc.get();
  if (clr) {
    onestep.ik().SetClearance(clr.get(), options.clearance_margin_m);
  } else {
    if (selfc) onestep.ik().SetSelfCheck(selfc->self());
    if (options.scene && options.scene->empty()) log::Warn("the scene has no points: clearance is not checked");
  }
  if (chk && explicit_start) {
    robot::KinematicsWorkspace ws(model);
    if (chk->Evaluate(q.data(), ws).clearance < 0 || !chk->SelfFree(q.data(), ws))
      return Expected<Trajectory>(Status::kInfeasible,
                                  fmt::format("the start configuration is {}", DescribeCollision(*chk, q)));
  }
  // Base moves are planned on the floor in SE(2) (the legs' footprints checked against the
  // scene's obstacles on the floor), when there is a scene and a planar base.
  std::unique_ptr<motion::FloorMap> floor_map;
  if (clr && model.has_planar_base() && options.base_planner) {
    floor_map = std::make_unique<motion::FloorMap>(*clr);
    log::Debug("floor map: {} obstacle points up to {:.2f} m, {} footprint spheres", floor_map->obstacle_points(),
               floor_map->high_m(), floor_map->footprint_spheres().size());
  }
  // True when the floor map applies to a move from a to b: the base moves.
  auto base_moves_between = [&floor_map](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return floor_map && (b.head<3>() - a.head<3>()).cwiseAbs().maxCoeff() > 1e-9;
  };
  std::vector<motion::TransitRecord> transits;
  double transit_spent = 0, backoff = 1.0, ik_seconds = 0, transfer_seconds = 0;
  // Lift-off: the configuration with the tool backed off its target along the approach axis
  // (10 cm, else 5 cm), reached by the arm alone on a free straight line; q itself when none.
  // One solver for the lift-offs and for FollowInSteps before a reconfiguration.
  motion::IkSolver aux(model, cfg.ik);
  if (clr) aux.SetClearance(clr.get(), options.clearance_margin_m);
  else if (selfc) aux.SetSelfCheck(selfc->self());
  int followed = 0;
  const motion::JointMask arm_only =
      motion::AllJoints(n) & (model.has_planar_base() ? ~7u : ~0u) & (options.ignore_last_joint ? ~(1u << (n - 1)) : ~0u);
  auto lift_off = [&](const Eigen::VectorXd& q, const std::optional<motion::ToolTarget>& t) {
    if (!t || !clr) return q;
    robot::KinematicsWorkspace ws(model);
    const double c0 = clr->Evaluate(q.data(), ws).clearance;
    for (double d : {0.10, 0.05}) {
      motion::ToolTarget back{t->p_W - d * t->axis_W, t->axis_W};
      Eigen::VectorXd qr = q;
      const motion::IkResult r = aux.Solve(back, qr.data(), arm_only, q.data());
      if (r.pos_err < 0.01 && r.clearance > c0 &&
          motion::StraightLineFree(*clr, q, qr, 0.0, options.transit.resolution, nullptr, {t->p_W}))
        return qr;
    }
    return q;
  };
  // A transfer from qa (serving target ta, if any) to qb (serving tb): collision-free through
  // OMPL (against the scene, else against the robot's own bodies), a joint-space line when
  // nothing is checked. The straight line is tried first, then (with a scene) the tool lifts
  // off at both ends and OMPL plans between the lifted configurations. Returns the vertices,
  // empty when no free path was found (recorded).
  auto transfer = [&](const Eigen::VectorXd& qa, const std::optional<motion::ToolTarget>& ta,
                      const Eigen::VectorXd& qb, const std::optional<motion::ToolTarget>& tb,
                      std::size_t arrives_at) -> std::vector<Eigen::VectorXd> {
    if (!chk) return {qa, qb};
    motion::CollisionFreeTransitConfig tc = options.transit;
    // The tool may touch the scene only near the waypoints it leaves and arrives at.
    if (floor_map) tc.stow = model.MidConfiguration();  // the arm to carry on a base move, besides qa's and qb's
    if (ta) tc.served.push_back(ta->p_W);
    if (tb) tc.served.push_back(tb->p_W);
    // Failures in a row halve the next attempt's budget (down to 1/64): the waypoints after an
    // unreachable one usually are unreachable from the same held configuration too.
    // The binding budget is work, not seconds, so that the plan repeats: the checks halve after
    // each failure in a row; the seconds are an outer bound (scaled only when there is no check
    // budget) and the call's total.
    if (tc.max_checks > 0)
      tc.max_checks = std::min(tc.max_checks, std::max<long>(500, static_cast<long>(static_cast<double>(tc.max_checks) * backoff)));
    else
      tc.time_budget_s *= backoff;
    tc.time_budget_s = std::max(1e-3, std::min(tc.time_budget_s, options.transit_budget_s - transit_spent));
    motion::CollisionFreeTransit tr;
    std::vector<Eigen::VectorXd> vertices;
    // A straight line that moves the base keeps the legs' footprints off the floor's obstacles.
    const bool base_shifts = base_moves_between(qa, qb);
    if (motion::StraightLineFree(*chk, qa, qb, tc.clearance_m, tc.resolution, &tr.checks, tc.served) &&
        (!base_shifts || floor_map->LineFree(qa, qb, tc.resolution))) {
      tr.solved = tr.straight = true;
      tr.planner = "straight";
      vertices = {qa, qb};
      tr.length = (qb - qa).norm();
      if (model.has_planar_base()) tr.base_length_m = (qb.head<2>() - qa.head<2>()).norm();
    } else {
      const Eigen::VectorXd la = lift_off(qa, ta), lb = lift_off(qb, tb);
      // A base move: planned in SE(2) on the floor with the arm carried, else (not found, an
      // end's legs in an obstacle, ...) in the whole joint space with what is left of the budget.
      const bool base_moves = base_moves_between(la, lb);
      if (base_moves) {
        tr = motion::PlanBaseTransit(*clr, floor_map.get(), la, lb, tc, stop);
        if (!tr.solved) {
          log::Debug("transfer to point {}: {}; planned in joint space", arrives_at, tr.failure);
          const double spent = tr.seconds;
          const int checks = tr.checks;
          motion::CollisionFreeTransitConfig rest = tc;
          rest.time_budget_s = std::max(1e-3, tc.time_budget_s - spent);
          if (tc.max_checks > 0) rest.max_checks = std::max<long>(1, tc.max_checks - checks);
          const std::string floor_failure = tr.failure;
          tr = motion::PlanCollisionFreeTransit(*clr, la, lb, rest, stop);
          tr.seconds += spent;
          tr.checks += checks;
          // The joint-space planner does not check the footprints: its path is checked
          // afterwards, and one that puts a foot in an obstacle on the floor is not flown.
          for (std::size_t i = 1; tr.solved && i < tr.vertices.size(); ++i)
            if (!floor_map->LineFree(tr.vertices[i - 1], tr.vertices[i], tc.resolution)) {
              tr.solved = false;
              tr.failure = fmt::format("the joint-space path puts a foot in an obstacle on the floor (on the floor: {})",
                                       floor_failure);
            }
        }
      } else {
        tr = motion::PlanCollisionFreeTransit(*chk, la, lb, tc, stop);
      }
      if (tr.solved) {
        if (!la.isApprox(qa)) vertices.push_back(qa);
        vertices.insert(vertices.end(), tr.vertices.begin(), tr.vertices.end());
        if (!lb.isApprox(qb)) vertices.push_back(qb);
      }
    }
    transit_spent += tr.seconds;
    backoff = tr.solved ? 1.0 : std::max(backoff * 0.5, 1.0 / 64);
    motion::TransitRecord rec;
    rec.point = static_cast<int>(arrives_at);
    rec.planner = tr.planner;
    rec.solved = tr.solved;
    rec.seconds = tr.seconds;
    rec.length = tr.length;
    rec.base_length_m = tr.base_length_m;
    rec.vertices = static_cast<int>(vertices.size());
    rec.failure = tr.failure;
    transits.push_back(rec);
    if (!tr.solved)
      log::Debug("transfer to point {} not planned: {}; from [{}] to [{}]", arrives_at, tr.failure,
                 fmt::join(qa.data(), qa.data() + qa.size(), ", "), fmt::join(qb.data(), qb.data() + qb.size(), ", "));
    return vertices;
  };
  const double onestep_share = options.mode == "trajopt" ? 0.7 : 1.0;
  std::size_t total = 0, done = 0;
  for (const auto& t : targets) total += t.size();

  std::vector<Planned> plan;
  double t = 0;
  Eigen::VectorXd q_prev = q;
  bool have_prev = explicit_start;
  // The waypoint q_prev serves (its tool may touch the scene there): the last one reached, also
  // while the robot holds after unreached ones.
  std::optional<motion::ToolTarget> served_prev;
  std::vector<std::size_t> leading;  // unreached waypoints before the first reached one
  if (explicit_start) {
    Planned p;
    p.point.q = options.q_start;
    plan.push_back(std::move(p));
  }
  robot::KinematicsWorkspace self_ws(model);
  for (std::size_t s = 0; s < paths.size(); ++s) {
    // The IK of each waypoint warm-starts from where the robot really is: after a waypoint
    // it had to hold at, from the held configuration (not from a solution it never reached).
    Eigen::VectorXd qw = q;
    model.Clamp(qw.data());
    bool pending_lift = false;
    for (std::size_t k = 0; k < targets[s].size(); ++k) {
      if (stop.should_stop()) return stopped();
      const auto t_ik = std::chrono::steady_clock::now();
      const motion::OneStepPoint sk = onestep.Step(targets[s], k, qw);
      ik_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ik).count();
      Eigen::VectorXd qk = sk.q;
      std::string blocked;
      if (chk && have_prev && (!(sk.ik.clearance >= 0) || !chk->SelfFree(qk.data(), self_ws))) {
        // Never commanded inside the scene or into itself: hold the last free configuration.
        blocked = DescribeCollision(*chk, qk, &targets[s][k].p_W);
        qk = q_prev;
      }
      bool held = !blocked.empty();
      if (!sk.ik.ok() && have_prev && !held) {
        // Not reached: the robot holds where it is rather than travel to a best effort that
        // serves nothing (and back again for the next waypoint).
        qk = q_prev;
        held = true;
      }
      // The first waypoint of a surface, and of each piece after the tool lifted off: the first
      // waypoint served after a lift (the lifted one may be unreached, or held).
      if (std::binary_search(paths[s].lifts.begin(), paths[s].lifts.end(), k)) pending_lift = true;
      const bool lifted = pending_lift;
      if (have_prev && !held) {
        const bool first = k == 0 || lifted;
        bool jump = sk.base_moved || (qk - q_prev).cwiseAbs().maxCoeff() > options.max_joint_step;
        // On a straight step the tool may touch the scene near the waypoint q_prev serves (the
        // last one reached, which is not k-1 after unreached ones) and near k.
        std::vector<Vec3> step_served = {targets[s][k].p_W};
        if (served_prev) step_served.push_back(served_prev->p_W);
        if (!jump && !first && chk)
          jump = !motion::StraightLineFree(*chk, q_prev, qk, 0.0, options.transit.resolution, nullptr, step_served);
        if (jump && !first && !sk.base_moved && sk.ik.ok() && served_prev) {
          // Before a reconfiguration: follow the path from the previous waypoint in small steps
          // from where the arm is (a warm-started solve of the whole step can swing through the
          // null space); kept when it arrives within a step of the limit and clear.
          Eigen::VectorXd qf;
          if (FollowInSteps(aux, *served_prev, targets[s][k], q_prev, arm_only, options.max_joint_step, qf) &&
              (!chk || motion::StraightLineFree(*chk, q_prev, qf, 0.0, options.transit.resolution, nullptr,
                                                step_served))) {
            qk = qf;
            qw = qf;
            jump = false;
            ++followed;
          }
        }
        if (first || jump) {
          std::optional<motion::ToolTarget> from;
          if (served_prev) from = served_prev;
          const auto t_tr = std::chrono::steady_clock::now();
          const auto vertices = transfer(q_prev, from, qk, sk.ik.ok() ? std::optional(targets[s][k]) : std::nullopt, plan.size());
          transfer_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_tr).count();
          if (vertices.empty()) {
            blocked = fmt::format("no collision-free transfer: {}", transits.back().failure);
            qk = q_prev;
          } else {
            const std::size_t before = plan.size();
            AppendTransit(model, vertices, k == 0 ? std::string() : paths[s].surface, plan, t);
            // Between two waypoints of one surface with the base still: the arm reconfigures
            // (docs/formats.md#obstacle-scene), the tool having left the surface first when it could.
            // Between two pieces of a surface: the tool lifts off.
            if (lifted)
              for (std::size_t i = before; i < plan.size(); ++i) plan[i].point.why = "lift";
            else if (!first && !sk.base_moved)
              for (std::size_t i = before; i < plan.size(); ++i) plan[i].point.why = "reconfigure";
          }
        } else {
          const double spacing = (targets[s][k].p_W - targets[s][k - 1].p_W).norm();
          t += StepTime(model, q_prev, qk, options.dt > 0 ? options.dt : spacing / options.tool_speed);
        }
      }
      if (have_prev && !blocked.empty()) t += std::max(options.dt, 1e-2);
      // A transfer that found nothing to move still needs time to pass.
      if (have_prev && !plan.empty() && !(t > plan.back().point.t)) t = plan.back().point.t + 1e-3;
      Planned p;
      p.point.t = t;
      p.point.q.assign(qk.data(), qk.data() + n);
      p.point.waypoint = static_cast<int>(k);
      p.point.surface = paths[s].surface;
      p.target = targets[s][k];
      p.goal = targets[s][k];
      p.blocked = blocked;
      p.unplaced = sk.why;
      p.held = held;
      if (!sk.ik.ok() || !blocked.empty()) p.target.reset();  // not pulled on by trajopt; still reported
      if (!have_prev && !sk.ik.ok()) {
        // Nothing reached yet (no start given): the robot is not commanded to this best effort,
        // which may be inside the scene; it holds where the first reached waypoint puts it.
        p.held = true;
        p.point.q.assign(q.data(), q.data() + n);
        plan.push_back(std::move(p));
        leading.push_back(plan.size() - 1);
        t += std::max(options.dt, 1e-2);
        continue;
      }
      plan.push_back(std::move(p));
      if (!have_prev)
        for (std::size_t j : leading) plan[j].point.q = plan.back().point.q;
      q_prev = qk;
      if (!held && blocked.empty()) {
        served_prev = targets[s][k];
        pending_lift = false;
      }
      have_prev = true;
      if (sk.ik.ok() && blocked.empty()) q = qk;
      if (!blocked.empty()) qw = qk;  // the held configuration
    }
    // Continue from the last reached configuration.
    done += targets[s].size();
    if (progress) progress(onestep_share * static_cast<double>(done) / static_cast<double>(total));
  }

  if (options.mode == "trajopt") {
    motion::TrajOptProblem prob;
    for (const auto& p : plan) {
      prob.t.push_back(p.point.t);
      prob.q.push_back(Eigen::Map<const Eigen::VectorXd>(p.point.q.data(), n));
      prob.target.push_back(p.target);
    }
    if (chk) {
      prob.clearance = chk;  // keeps the scene clear (or the robot's bodies apart), as the IK did
      // The waypoints a point serves: its own, else (a transfer's point) the reached ones the
      // transfer leaves and arrives at, as its checks in the one-step plan had them.
      std::vector<int> before(plan.size(), -1), after(plan.size(), -1);
      for (std::size_t k = 0; k < plan.size(); ++k)
        before[k] = plan[k].target ? static_cast<int>(k) : k > 0 ? before[k - 1] : -1;
      for (std::size_t k = plan.size(); k-- > 0;)
        after[k] = plan[k].target ? static_cast<int>(k) : k + 1 < plan.size() ? after[k + 1] : -1;
      prob.served.resize(plan.size());
      prob.fixed.resize(plan.size());  // transfers planned round the scene stay as planned
      for (std::size_t k = 0; k < plan.size(); ++k) {
        prob.fixed[k] = !plan[k].goal;
        for (int i : {before[k], after[k], k > 0 ? before[k - 1] : -1})
          if (i >= 0) prob.served[k].push_back(plan[static_cast<std::size_t>(i)].target->p_W);
      }
    }
    motion::TrajOptConfig tc;
    tc.ignore_last_joint = options.ignore_last_joint;
    tc.clearance_margin_m = options.clearance_margin_m;
    const motion::TrajOptResult r = motion::OptimizeTrajectory(model, prob, tc, stop);
    if (r.stopped) return stopped();
    // The hinge is a penalty: the optimised points and the steps between them are checked as
    // the one-step plan's were (the scene, the tool away from what it serves, the robot's own
    // bodies); if any fails, the one-step plan is kept. (Without the transfers fixed, the
    // smoothing cut a transfer's long step through the test column's corner.)
    bool bad = false;
    if (chk) {
      robot::KinematicsWorkspace ws(model);
      for (std::size_t k = 0; k < plan.size() && !bad; ++k) {
        const std::vector<Vec3>& served = prob.served[k];
        const double* qk = r.q[k].data();
        bad = !chk->AtLeast(qk, ws, 0.0, served.data(), static_cast<int>(served.size())) ||
              !chk->SelfFree(qk, ws) ||
              (k > 0 && !motion::StraightLineFree(*chk, r.q[k - 1], r.q[k], 0.0, options.transit.resolution, nullptr,
                                                  served)) ||
              (k > 0 && base_moves_between(r.q[k - 1], r.q[k]) &&
               !floor_map->LineFree(r.q[k - 1], r.q[k], options.transit.resolution));
      }
    }
    if (bad) {
      log::Warn("trajopt: the optimised trajectory touches the scene or the robot itself, or puts a foot in an obstacle "
                "on the floor; the one-step plan is kept");
    } else {
      for (std::size_t k = 0; k < plan.size(); ++k) {
        plan[k].point.t = r.t[k];
        plan[k].point.q.assign(r.q[k].data(), r.q[k].data() + n);
      }
    }
    log::Debug("trajopt: {} points, {} iterations, cost {} -> {}, retimed {}{}", plan.size(), r.iterations,
               r.initial_cost, r.final_cost, r.retimed, bad ? ", not kept" : "");
  }

  // The project's own errors for every point (docs/formats.md#trajectory).
  Trajectory traj;
  traj.robot = model.name();
  traj.mode = options.mode;
  traj.ee = model.ee_link();
  traj.joints = model.joint_names();
  motion::IkSolver eval(model, cfg.ik);
  robot::KinematicsWorkspace cws(model);
  for (std::size_t k = 0; k < plan.size(); ++k) {
    TrajectoryPoint& p = plan[k].point;
    if (plan[k].goal) {
      const motion::IkResult e = eval.Evaluate(*plan[k].goal, p.q.data());
      p.pos_err = e.pos_err;
      p.ang_err = e.ang_err;
      p.reached = e.reached;
      if (!p.reached) {
        std::vector<std::string> miss;
        if (e.pos_err > options.position_tolerance_m)
          miss.push_back(fmt::format("position error {:.4g} m > tolerance {:.4g} m", e.pos_err,
                                     options.position_tolerance_m));
        if (e.ang_err > options.angle_tolerance_rad)
          miss.push_back(fmt::format("axis error {:.4g} rad > tolerance {:.4g} rad", e.ang_err,
                                     options.angle_tolerance_rad));
        if (!plan[k].blocked.empty())
          p.why = fmt::format("{}: the robot holds, {}", fmt::join(miss, ", "), plan[k].blocked);
        else
          p.why = fmt::format("{}{}{}", fmt::join(miss, ", "),
                              plan[k].target ? ""
                              : !plan[k].unplaced.empty() ? fmt::format(" ({})", plan[k].unplaced)
                                                          : " (no IK solution within the joint limits)",
                              plan[k].held ? "; the robot holds at the last reached configuration" : "");
      }
    }
    double v = std::max(0.0, motion::PositionLimitViolation(model, p.q));
    if (k > 0) {
      const auto& prev = plan[k - 1].point;
      const double dt = p.t - prev.t;
      for (int j = 0; j < n; ++j)
        v = std::max(v, std::abs(p.q[static_cast<std::size_t>(j)] - prev.q[static_cast<std::size_t>(j)]) / dt -
                            model.joint(j).velocity);
    }
    p.limit_violation = v;
    if (clr) p.clearance = clr->Evaluate(p.q.data(), cws).clearance;
    traj.points.push_back(p);  // a copy: the next point still reads this one
  }
  traj.transits = std::move(transits);
  log::Debug("trajectory: IK {:.2f} s, transfers {:.2f} s (planners {:.2f} s), {} transfers, {} base placements "
             "({} from the reachability map), {} reconfigurations avoided by following in steps", ik_seconds,
             transfer_seconds, transit_spent, traj.transits.size(), onestep.placements(), onestep.map_placements(),
             followed);
  traj.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (progress) progress(1.0);
  return traj;
}

std::vector<Vec3> SampleMeshSurface(const geometry::TriangleMesh& mesh, double spacing) {
  SWEEP_THROW_UNLESS(spacing > 0 && std::isfinite(spacing), "mesh sampling spacing must be > 0, got {}", spacing);
  std::vector<Vec3> out(mesh.vertices.begin(), mesh.vertices.end());
  for (const auto& f : mesh.faces) {
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(f[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(f[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(f[2])];
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int k = static_cast<int>(std::ceil(longest / spacing));
    if (k <= 1) continue;
    SWEEP_THROW_UNLESS(k <= 100000, "a mesh triangle of {:.4g} m is too large to sample every {:.4g} m "
                       "(is the mesh in millimetres?)", longest, spacing);
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) {
        if ((i == 0 && j == 0) || (i == k) || (j == k)) continue;  // corners are vertices
        const double u = static_cast<double>(i) / k, v = static_cast<double>(j) / k;
        out.push_back(a + u * (b - a) + v * (c - a));
      }
  }
  return out;
}

std::shared_ptr<const motion::DistanceField> SceneFromPoints(const std::vector<Vec3>& points,
                                                             const motion::DistanceFieldConfig& config) {
  auto f = std::make_shared<motion::DistanceField>(motion::DistanceField::FromPoints(points, config));
  if (f->invalid_points() > 0) log::Warn("scene: {} points with NaN or infinity dropped", f->invalid_points());
  return f;
}

std::shared_ptr<const motion::DistanceField> LoadScene(const std::string& path,
                                                       const motion::DistanceFieldConfig& config) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  SWEEP_THROW_UNLESS(std::filesystem::is_regular_file(path), "scene '{}': no such file", path);
  std::vector<Vec3> pts;
  if (ext != ".pcd" && ext != ".ply" && ext != ".obj" && ext != ".stl") {
    // A scene saved by `reconstruct --save-scene`: its cloud, exactly as sweepd stores it.
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Scene scene;
    try {
      scene = DeserializeScene(bytes, path);
    } catch (const Error& e) {
      SWEEP_THROW(Status::kInvalidArgument,
                  "scene '{}': expected a .pcd or .ply point cloud, an .obj, .ply or .stl mesh, or a "
                  "scene saved by `sweep-plan reconstruct --save-scene` ({})", path, e.what());
    }
    pts = std::move(scene.cloud.points);
  } else if (ext == ".obj" || ext == ".stl" || (ext == ".ply" && geometry::PlyHasFaces(path))) {
    pts = SampleMeshSurface(geometry::LoadMesh(path), 0.5 * config.voxel_m);
  } else {
    std::size_t invalid = 0;
    geometry::CloudLoadOptions o;
    o.invalid_points = &invalid;
    pts = geometry::LoadCloud(path, o).points;
    if (invalid > 0) log::Warn("scene '{}': {} points with NaN or infinity dropped", path, invalid);
  }
  SWEEP_THROW_UNLESS(pts.size() <= 50'000'000, "scene '{}' has {} points; at most 50 million", path, pts.size());
  return SceneFromPoints(pts, config);
}

int CountUnreached(const Trajectory& trajectory) {
  int c = 0;
  for (const auto& p : trajectory.points) c += p.waypoint >= 0 && !p.reached;
  return c;
}

std::string DescribeUnreached(const Trajectory& trajectory) {
  int total = 0;
  const TrajectoryPoint* first = nullptr;
  for (const auto& p : trajectory.points) {
    if (p.waypoint < 0) continue;
    ++total;
    if (!p.reached && !first) first = &p;
  }
  if (!first) return fmt::format("all {} waypoints reached", total);
  return fmt::format("{} of {} waypoints not reached; first: surface '{}' waypoint {}: {}",
                     CountUnreached(trajectory), total, first->surface, first->waypoint, first->why);
}

PathInput PathInputFromJson(const Json& j) {
  SWEEP_THROW_UNLESS(j.is_object(), "path: expected a sweep.path.v1 JSON object");
  if (j.contains("format")) {
    const std::string format = StringField(j, "format", "path");
    SWEEP_THROW_UNLESS(format == "sweep.path.v1", "path.format must be sweep.path.v1, got '{}'", format);
  }
  PathInput in;
  if (j.contains("surface")) in.surface = StringField(j, "surface", "path");
  in.standoff = NumberField(j, "standoff", "path", 0.0);
  SWEEP_THROW_UNLESS(j.contains("waypoints") && j["waypoints"].is_array(),
                     "path.waypoints must be an array");
  SWEEP_THROW_UNLESS(!j["waypoints"].empty(), "path.waypoints is empty");
  for (std::size_t k = 0; k < j["waypoints"].size(); ++k) {
    const Json& w = j["waypoints"][k];
    const std::string where = fmt::format("path.waypoints[{}]", k);
    SWEEP_THROW_UNLESS(w.is_object() && w.contains("p") && w.contains("n"), "{} needs p and n", where);
    in.p.push_back(Vec3FromJson(w["p"], where + ".p"));
    const Vec3 n = Vec3FromJson(w["n"], where + ".n");
    SWEEP_THROW_UNLESS(n.norm() > 1e-9, "{}.n must be non-zero", where);
    in.n.push_back(n);
  }
  in.lifts = LiftsFromJson(j, in.p.size(), "path");
  return in;
}

}  // namespace sweep::planner
