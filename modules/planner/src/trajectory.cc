#include "sweep/planner/trajectory.h"

#include <chrono>
#include <cmath>
#include <optional>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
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
  if (!(dt >= 0) || !std::isfinite(dt)) p.push_back(fmt::format("dt must be >= 0, got {}", dt));
  if (!(tool_speed > 0) || !std::isfinite(tool_speed))
    p.push_back(fmt::format("tool_speed must be > 0, got {}", tool_speed));
  if (!(position_tolerance_m > 0))
    p.push_back(fmt::format("position_tolerance_m must be > 0, got {}", position_tolerance_m));
  if (!(angle_tolerance_rad > 0))
    p.push_back(fmt::format("angle_tolerance_rad must be > 0, got {}", angle_tolerance_rad));
  if (!(max_joint_step > 0)) p.push_back(fmt::format("max_joint_step must be > 0, got {}", max_joint_step));
  return p;
}

namespace {

struct Planned {
  TrajectoryPoint point;
  std::optional<motion::ToolTarget> target;  ///< pulled on by trajopt (reached waypoints)
  std::optional<motion::ToolTarget> goal;    ///< the waypoint's target, for the errors
};

std::vector<motion::ToolTarget> Targets(const PathInput& path, std::size_t index) {
  const std::string where = fmt::format("paths[{}] ('{}')", index, path.surface);
  SWEEP_THROW_UNLESS(!path.p.empty(), "{}: the path has no waypoints", where);
  SWEEP_THROW_UNLESS(path.p.size() == path.n.size(), "{}: {} points but {} normals", where,
                     path.p.size(), path.n.size());
  SWEEP_THROW_UNLESS(std::isfinite(path.standoff), "{}: standoff must be finite", where);
  std::vector<motion::ToolTarget> t(path.p.size());
  for (std::size_t k = 0; k < path.p.size(); ++k) {
    SWEEP_THROW_UNLESS(path.p[k].allFinite(), "{}: waypoints[{}].p is not finite", where, k);
    SWEEP_THROW_UNLESS(path.n[k].allFinite() && path.n[k].norm() > 1e-9,
                       "{}: waypoints[{}].n must be a finite non-zero vector", where, k);
    const Vec3 n = path.n[k].normalized();
    t[k].p_W = path.p[k] + path.standoff * n;
    t[k].axis_W = -n;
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

void AppendTransit(const robot::RobotModel& model, const Eigen::VectorXd& qa,
                   const Eigen::VectorXd& qb, const std::string& surface, std::vector<Planned>& out,
                   double& t) {
  // Transfers sampled every 0.25 s: dense enough for the bridge's interpolation, and each
  // sample is a block of the trajectory optimisation.
  motion::TransitConfig tc;
  tc.sample_dt_s = 0.25;
  const auto pts = motion::JointTransit(model, qa, qb, tc);
  // The last transit point is qb itself, which the caller adds as the waypoint point.
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    Planned p;
    p.point.t = t + pts[i].first;
    p.point.q.assign(pts[i].second.data(), pts[i].second.data() + pts[i].second.size());
    p.point.surface = surface;
    out.push_back(std::move(p));
  }
  t += pts.empty() ? 0.0 : pts.back().first;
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
  SWEEP_THROW_UNLESS(options.ee.empty() || options.ee == model.ee_link(),
                     "ee '{}' differs from the robot model's end effector '{}'", options.ee,
                     model.ee_link());
  SWEEP_THROW_UNLESS(!options.planar_base || model.has_planar_base(),
                     "planar_base requested but robot '{}' has no planar base (load it with one)",
                     model.name());
  const int n = model.num_joints();
  std::vector<std::vector<motion::ToolTarget>> targets;
  for (std::size_t s = 0; s < paths.size(); ++s) targets.push_back(Targets(paths[s], s));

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
    return stop.cancel.cancelled() ? Expected<Trajectory>(Status::kCancelled, "trajectory planning cancelled")
                                   : Expected<Trajectory>(Status::kTimeLimit, "trajectory planning hit its deadline");
  };

  motion::OneStepConfig cfg;
  cfg.ik.position_tolerance_m = options.position_tolerance_m;
  cfg.ik.angle_tolerance_rad = options.angle_tolerance_rad;
  cfg.ignore_last_joint = options.ignore_last_joint;
  motion::OneStepPlanner onestep(model, cfg);
  const double onestep_share = options.mode == "trajopt" ? 0.7 : 1.0;
  std::size_t total = 0, done = 0;
  for (const auto& t : targets) total += t.size();

  std::vector<Planned> plan;
  double t = 0;
  Eigen::VectorXd q_prev = q;
  bool have_prev = explicit_start;
  if (explicit_start) {
    Planned p;
    p.point.q = options.q_start;
    plan.push_back(std::move(p));
  }
  for (std::size_t s = 0; s < paths.size(); ++s) {
    const auto sol = onestep.Plan(targets[s], q, stop);
    if (sol.size() < targets[s].size()) return stopped();
    for (std::size_t k = 0; k < sol.size(); ++k) {
      const Eigen::VectorXd& qk = sol[k].q;
      if (have_prev) {
        const bool first = k == 0;
        const bool jump = sol[k].base_moved || (qk - q_prev).cwiseAbs().maxCoeff() > options.max_joint_step;
        if (first || jump) {
          AppendTransit(model, q_prev, qk, first ? std::string() : paths[s].surface, plan, t);
        } else {
          const double spacing = (targets[s][k].p_W - targets[s][k - 1].p_W).norm();
          t += StepTime(model, q_prev, qk, options.dt > 0 ? options.dt : spacing / options.tool_speed);
        }
        // A transfer that found nothing to move still needs time to pass.
        if (!plan.empty() && !(t > plan.back().point.t)) t = plan.back().point.t + 1e-3;
      }
      Planned p;
      p.point.t = t;
      p.point.q.assign(qk.data(), qk.data() + n);
      p.point.waypoint = static_cast<int>(k);
      p.point.surface = paths[s].surface;
      p.target = targets[s][k];
      p.goal = targets[s][k];
      if (!sol[k].ik.reached) p.target.reset();  // not pulled on by trajopt; still reported
      plan.push_back(std::move(p));
      q_prev = qk;
      have_prev = true;
      if (sol[k].ik.reached) q = qk;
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
    motion::TrajOptConfig tc;
    tc.ignore_last_joint = options.ignore_last_joint;
    const motion::TrajOptResult r = motion::OptimizeTrajectory(model, prob, tc, stop);
    if (r.stopped) return stopped();
    for (std::size_t k = 0; k < plan.size(); ++k) {
      plan[k].point.t = r.t[k];
      plan[k].point.q.assign(r.q[k].data(), r.q[k].data() + n);
    }
    log::Debug("trajopt: {} points, {} iterations, cost {} -> {}, retimed {}", plan.size(),
               r.iterations, r.initial_cost, r.final_cost, r.retimed);
  }

  // The project's own errors for every point (CONTRACTS.md section 6).
  Trajectory traj;
  traj.robot = model.name();
  traj.mode = options.mode;
  traj.ee = model.ee_link();
  traj.joints = model.joint_names();
  motion::IkSolver eval(model, cfg.ik);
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
        p.why = fmt::format("{}{}", fmt::join(miss, ", "),
                            plan[k].target ? "" : " (no IK solution within the joint limits)");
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
    traj.points.push_back(p);  // a copy: the next point still reads this one
  }
  traj.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  if (progress) progress(1.0);
  return traj;
}

robot::RobotModel LoadRobot(const std::string& urdf_path, const std::string& ee, bool planar_base) {
  robot::RobotModelConfig cfg;
  cfg.ee_link = ee;
  robot::RobotModel m = robot::RobotModel::FromUrdfFile(urdf_path, cfg);
  if (planar_base) {
    if (m.has_planar_base())
      log::Info("{}: the URDF already has a planar base ({}, {}, {})", urdf_path, m.joint(0).name,
                m.joint(1).name, m.joint(2).name);
    else
      m.AddPlanarBase();
  }
  return m;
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

Json ToJson(const Trajectory& tr) {
  Json points = Json::array();
  for (const auto& p : tr.points) {
    points.push_back({{"t", p.t},
                      {"q", p.q},
                      {"waypoint", p.waypoint},
                      {"surface", p.surface},
                      {"pos_err", p.pos_err},
                      {"ang_err", p.ang_err},
                      {"limit_violation", p.limit_violation},
                      {"reached", p.reached}});
    if (!p.why.empty()) points.back()["why"] = p.why;
  }
  return Json{{"format", "sweep.trajectory.v1"}, {"robot", tr.robot},   {"mode", tr.mode},
              {"ee", tr.ee},                     {"joints", tr.joints}, {"seconds", tr.seconds},
              {"points", std::move(points)}};
}

Trajectory TrajectoryFromJson(const Json& j) {
  SWEEP_THROW_UNLESS(j.is_object(), "trajectory: expected a JSON object");
  const std::string format = StringField(j, "format", "trajectory");
  SWEEP_THROW_UNLESS(format == "sweep.trajectory.v1", "trajectory.format must be sweep.trajectory.v1, got '{}'", format);
  Trajectory tr;
  tr.robot = StringField(j, "robot", "trajectory");
  tr.mode = StringField(j, "mode", "trajectory");
  tr.ee = StringField(j, "ee", "trajectory");
  tr.seconds = NumberField(j, "seconds", "trajectory", 0.0);
  SWEEP_THROW_UNLESS(j.contains("joints") && j["joints"].is_array(), "trajectory.joints must be an array");
  for (std::size_t i = 0; i < j["joints"].size(); ++i) {
    SWEEP_THROW_UNLESS(j["joints"][i].is_string(), "trajectory.joints[{}] must be a string", i);
    tr.joints.push_back(j["joints"][i].get<std::string>());
  }
  SWEEP_THROW_UNLESS(j.contains("points") && j["points"].is_array(), "trajectory.points must be an array");
  for (std::size_t k = 0; k < j["points"].size(); ++k) {
    const Json& pj = j["points"][k];
    const std::string where = fmt::format("trajectory.points[{}]", k);
    TrajectoryPoint p;
    p.t = NumberField(pj, "t", where);
    SWEEP_THROW_UNLESS(pj.contains("q") && pj["q"].is_array(), "{}.q must be an array", where);
    for (std::size_t i = 0; i < pj["q"].size(); ++i) {
      SWEEP_THROW_UNLESS(pj["q"][i].is_number(), "{}.q[{}] must be a number", where, i);
      p.q.push_back(pj["q"][i].get<double>());
    }
    p.waypoint = static_cast<int>(NumberField(pj, "waypoint", where, -1));
    if (pj.contains("surface")) p.surface = StringField(pj, "surface", where);
    p.pos_err = NumberField(pj, "pos_err", where, 0.0);
    p.ang_err = NumberField(pj, "ang_err", where, 0.0);
    p.limit_violation = NumberField(pj, "limit_violation", where, 0.0);
    if (pj.contains("why")) p.why = StringField(pj, "why", where);
    if (pj.contains("reached")) {
      SWEEP_THROW_UNLESS(pj["reached"].is_boolean(), "{}.reached must be true or false", where);
      p.reached = pj["reached"].get<bool>();
    }
    tr.points.push_back(std::move(p));
  }
  return tr;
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
  return in;
}

}  // namespace sweep::planner
