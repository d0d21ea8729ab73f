#include "sweep/motion/onestep.h"

#include <fmt/format.h>

#include <cmath>

#include "sweep/core/check.h"

namespace sweep::motion {

using geometry::Vec2;
using geometry::Vec3;

std::vector<std::string> OneStepConfig::Validate() const {
  std::vector<std::string> p = ik.Validate();
  if (!(base_lock_cost > 0)) p.push_back(fmt::format("base_lock_cost must be > 0, got {}", base_lock_cost));
  if (!(lookahead_m > 0)) p.push_back(fmt::format("lookahead_m must be > 0, got {}", lookahead_m));
  if (arm_restarts < 0) p.push_back(fmt::format("arm_restarts must be >= 0, got {}", arm_restarts));
  if (lookahead_max < 1) p.push_back(fmt::format("lookahead_max must be >= 1, got {}", lookahead_max));
  if (base_distances_m.empty()) p.push_back("base_distances_m must not be empty");
  for (double d : base_distances_m)
    if (!(d >= 0)) p.push_back(fmt::format("base_distances_m must be >= 0, got {}", d));
  if (!(restart_budget_s >= 0)) p.push_back(fmt::format("restart_budget_s must be >= 0, got {}", restart_budget_s));
  return p;
}

OneStepPlanner::OneStepPlanner(const robot::RobotModel& model, const OneStepConfig& config)
    : model_(model), config_(config), ik_(model, config.ik), rng_(config.seed) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad one-step config: {}", fmt::join(problems, "; "));
  const int n = model.num_joints();
  all_mask_ = AllJoints(n);
  if (config.ignore_last_joint && n > 0) all_mask_ &= ~(1u << (n - 1));
  arm_mask_ = all_mask_;
  if (model.has_planar_base()) arm_mask_ &= ~7u;
}

bool OneStepPlanner::PlaceBase(const std::vector<ToolTarget>& targets, std::size_t i,
                               Eigen::VectorXd& q, IkResult& res) {
  // The next stretch of path: from i until lookahead_m of path length or lookahead_max points.
  std::size_t end = i + 1;
  double len = 0;
  while (end < targets.size() && static_cast<int>(end - i) < config_.lookahead_max) {
    len += (targets[end].p_W - targets[end - 1].p_W).norm();
    if (len > config_.lookahead_m) break;
    ++end;
  }
  Vec3 c = Vec3::Zero(), a = Vec3::Zero();
  for (std::size_t k = i; k < end; ++k) {
    c += targets[k].p_W;
    a += targets[k].axis_W;
  }
  c /= static_cast<double>(end - i);
  // Facing direction: the mean approach axis in the plane; for a surface seen from above
  // (horizontal approach component small) the direction from the base to the stretch.
  Vec2 d = a.head<2>() / static_cast<double>(end - i);
  if (d.norm() < 0.3) {
    const Vec2 to = c.head<2>() - q.head<2>();
    d = to.norm() > 1e-6 ? to : Vec2(std::cos(q[2]), std::sin(q[2]));
  }
  d.normalize();
  const double yaw = std::atan2(d.y(), d.x());
  const double yaw_near = q[2] + std::remainder(yaw - q[2], 2 * M_PI);  // no full turns

  int best_score = 0;
  Eigen::VectorXd best_q;
  IkResult best_res;
  const Eigen::VectorXd q_prev = q;
  for (const Vec3& centre : {c, targets[i].p_W}) {
    for (double dist : config_.base_distances_m) {
      Eigen::VectorXd trial = q_prev;
      trial[0] = centre.x() - dist * d.x();
      trial[1] = centre.y() - dist * d.y();
      trial[2] = yaw_near;
      for (int j = 3; j < model_.num_joints(); ++j) trial[j] = posture_[j];
      model_.Clamp(trial.data());
      IkResult r = ik_.Solve(targets[i], trial.data(), arm_mask_, posture_.data());
      if (!r.ok()) {
        r = ik_.SolveWithRestarts(targets[i], trial.data(), arm_mask_, rng_,
                                  config_.restart_budget_s, posture_.data(), config_.arm_restarts);
      }
      if (!r.ok()) continue;
      // With a scene, a base pose is only taken with the margin around the body: the arm's
      // null-space push cannot move the trunk away later, and a trunk wedged against the scene
      // leaves no room for transfers.
      if (ik_.clearance() && r.clearance < ik_.clearance_margin()) continue;
      // Score: how many consecutive waypoints of the stretch the arm then reaches alone.
      Eigen::VectorXd probe = trial;
      int score = 1;
      for (std::size_t k = i + 1; k < end; ++k) {
        const IkResult rk = ik_.Solve(targets[k], probe.data(), arm_mask_, posture_.data());
        if (!rk.ok() || rk.cost > config_.base_lock_cost) break;
        ++score;
      }
      if (score > best_score) {
        best_score = score;
        best_q = trial;
        best_res = r;
      }
      if (score == static_cast<int>(end - i)) break;
    }
    if (best_score == static_cast<int>(end - i)) break;
  }
  if (best_score == 0) return false;
  q = best_q;
  res = best_res;
  return true;
}

std::vector<OneStepPoint> OneStepPlanner::Plan(const std::vector<ToolTarget>& targets,
                                               const Eigen::VectorXd& q_start,
                                               const StopCondition& stop) {
  const int n = model_.num_joints();
  SWEEP_THROW_UNLESS(q_start.size() == n, "start configuration has {} values, robot has {} joints",
                     q_start.size(), n);
  SWEEP_THROW_UNLESS(q_start.allFinite(), "start configuration contains NaN or infinity");
  Eigen::VectorXd q = q_start;
  model_.Clamp(q.data());
  if (posture_.size() != n) posture_ = q;
  std::vector<OneStepPoint> out;
  out.reserve(targets.size());
  for (std::size_t i = 0; i < targets.size(); ++i) {
    if (stop.should_stop()) break;
    out.push_back(Step(targets, i, q));
  }
  return out;
}

OneStepPoint OneStepPlanner::Step(const std::vector<ToolTarget>& targets, std::size_t i, Eigen::VectorXd& q) {
  const int n = model_.num_joints();
  SWEEP_THROW_UNLESS(q.size() == n && i < targets.size(), "bad one-step call: {} values, waypoint {} of {}",
                     q.size(), i, targets.size());
  if (posture_.size() != n) posture_ = q;
  {
    const ToolTarget& t = targets[i];
    OneStepPoint pt;
    // 1. The base stays still: the arm alone, warm-started.
    Eigen::VectorXd trial = q;
    IkResult r = ik_.Solve(t, trial.data(), arm_mask_, posture_.data());
    bool ok = r.ok() && r.cost <= config_.base_lock_cost;
    if (!ok && model_.has_planar_base() && config_.arm_restarts > 0) {
      trial = q;
      r = ik_.SolveWithRestarts(t, trial.data(), arm_mask_, rng_, config_.restart_budget_s,
                                posture_.data(), config_.arm_restarts);
      ok = r.ok() && r.cost <= config_.base_lock_cost;
    }
    if (!ok && !model_.has_planar_base()) {
      // A fixed-base arm: random restarts are all there is.
      r = ik_.SolveWithRestarts(t, trial.data(), arm_mask_, rng_, config_.restart_budget_s,
                                posture_.data());
      ok = r.ok();
    }
    if (!ok && model_.has_planar_base()) {
      // 2. Re-place the base behind the next stretch, facing it.
      Eigen::VectorXd placed = q;
      IkResult rp;
      if (PlaceBase(targets, i, placed, rp)) {
        trial = placed;
        r = rp;
        ok = true;
        pt.base_moved = true;
      } else {
        // 3. Free the base: whole-body IK from the arm-only attempt, then with restarts.
        posture_.head<3>() = q.head<3>();
        trial = q;
        r = ik_.Solve(t, trial.data(), all_mask_, posture_.data());
        if (!r.ok())
          r = ik_.SolveWithRestarts(t, trial.data(), all_mask_, rng_, config_.restart_budget_s,
                                    posture_.data());
        ok = r.ok();
        pt.base_moved = ok && (trial.head<3>() - q.head<3>()).norm() > 1e-9;
      }
    }
    pt.q = trial;
    pt.ik = r;
    if (ok) q = trial;  // warm start and base lock from the last reached solution only
    return pt;
  }
}

}  // namespace sweep::motion
