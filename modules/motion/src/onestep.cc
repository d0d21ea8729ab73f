#include "sweep/motion/onestep.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sweep/core/check.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/reachability.h"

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
  if (waypoint_restarts < 0) p.push_back(fmt::format("waypoint_restarts must be >= 0, got {}", waypoint_restarts));
  if (!(map_grid_m >= 0.01)) p.push_back(fmt::format("map_grid_m must be >= 0.01, got {}", map_grid_m));
  if (map_yaws < 1 || map_yaws > 360) p.push_back(fmt::format("map_yaws must be in [1, 360], got {}", map_yaws));
  if (map_lookahead_max < 1) p.push_back(fmt::format("map_lookahead_max must be >= 1, got {}", map_lookahead_max));
  if (placement_seeds < 0) p.push_back(fmt::format("placement_seeds must be >= 0, got {}", placement_seeds));
  if (keep_arm_stretch < 1) p.push_back(fmt::format("keep_arm_stretch must be >= 1, got {}", keep_arm_stretch));
  if (map_candidates < 1) p.push_back(fmt::format("map_candidates must be >= 1, got {}", map_candidates));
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

void OneStepPlanner::NearestTurns(Eigen::VectorXd& q, const Eigen::VectorXd& ref) const {
  for (int j = 0; j < model_.num_joints(); ++j)
    if (model_.joint(j).continuous) q[j] = ref[j] + std::remainder(q[j] - ref[j], 2 * M_PI);
}

IkResult OneStepPlanner::Follow(const ToolTarget& t, Eigen::VectorXd& q) {
  // The arm alone, warm-started, its null space held at the configuration it comes from
  // (least joint motion: a pull towards a distant posture reference would slide the redundant
  // joints along the path, tens of degrees per waypoint). The body's height, pitch and roll
  // drift back towards the middle of their ranges, so that the redundancy they give is there
  // when the arm needs it.
  Eigen::VectorXd ref = q;
  for (int j = 3; j < model_.base_joints(); ++j) ref[j] = 0.5 * (model_.joint(j).lower + model_.joint(j).upper);
  // Arm joints near a limit are pulled back inside: pinned at a limit, a joint leaves the
  // others to make up the motion, tens of degrees per waypoint.
  constexpr double band = 0.1;  // of the range
  for (int j = model_.base_joints(); j < model_.num_joints(); ++j) {
    const auto& jt = model_.joint(j);
    if (!jt.bounded()) continue;
    const double b = band * (jt.upper - jt.lower);
    ref[j] = std::clamp(ref[j], jt.lower + b, jt.upper - b);
  }
  return ik_.Solve(t, q.data(), arm_mask_, ref.data());
}

int OneStepPlanner::Probe(const std::vector<ToolTarget>& targets, std::size_t i, std::size_t end,
                          const Eigen::VectorXd& trial) {
  Eigen::VectorXd probe = trial;
  int score = 1;
  for (std::size_t k = i + 1; k < end; ++k) {
    const IkResult rk = Follow(targets[k], probe);
    if (!rk.ok() || rk.cost > config_.base_lock_cost) break;
    ++score;
  }
  return score;
}

int OneStepPlanner::BestStart(const std::vector<ToolTarget>& targets, std::size_t i, std::size_t end,
                              const Eigen::VectorXd& from, int seeds, bool at_new_base, Eigen::VectorXd& q_out,
                              IkResult& r_out) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int best = 0;
  double best_motion = 0;
  // At a new base pose the arm first tries to keep its configuration (the least to move), then
  // the posture; the same base tries the posture. Then random configurations. Among starts
  // that follow equally far, the one that moves the arm least.
  for (int s = at_new_base ? -1 : 0; s <= seeds; ++s) {
    Eigen::VectorXd trial = from;
    if (s == 0) {
      for (int j = 3; j < model_.num_joints(); ++j) trial[j] = posture_[j];
    } else if (s > 0) {
      for (int j = 3; j < model_.num_joints(); ++j) {
        if (!(arm_mask_ & (1u << j))) continue;
        const auto& jt = model_.joint(j);
        trial[j] = jt.bounded() ? jt.lower + u(rng_) * (jt.upper - jt.lower) : from[j] - M_PI + 2 * M_PI * u(rng_);
      }
    }
    model_.Clamp(trial.data());
    const IkResult r = ik_.Solve(targets[i], trial.data(), arm_mask_, s < 0 ? from.data() : posture_.data());
    if (!r.ok() || (at_new_base && ik_.clearance() && r.clearance < ik_.clearance_margin())) continue;
    NearestTurns(trial, from);
    const int score = Probe(targets, i, end, trial);
    const double motion = (trial.tail(model_.num_joints() - 3) - from.tail(model_.num_joints() - 3)).cwiseAbs().maxCoeff();
    if (score > best || (score == best && motion < best_motion)) {
      best = score;
      best_motion = motion;
      q_out = trial;
      r_out = r;
    }
    if (best >= static_cast<int>(end - i) && s >= 0) break;
  }
  return best;
}

bool OneStepPlanner::PlaceBaseFromMap(const std::vector<ToolTarget>& targets, std::size_t i,
                                      Eigen::VectorXd& q, IkResult& res) {
  const std::size_t end = std::min(targets.size(), i + static_cast<std::size_t>(config_.map_lookahead_max));
  return PlaceFromMap(targets, i, end, q, res);
}

bool OneStepPlanner::PlaceFromMap(const std::vector<ToolTarget>& targets, std::size_t i, std::size_t end,
                                  Eigen::VectorXd& q, IkResult& res, int* score) {
  const ReachabilityMap& map = *map_;
  const int yaws = config_.map_yaws;
  // Per heading: the stretch's targets rotated into the base frame (the base's own position is
  // subtracted per candidate) and their axes' direction bins.
  std::vector<Vec3> rotated(static_cast<std::size_t>(yaws) * (end - i));
  std::vector<int> bins(rotated.size());
  std::vector<double> yaw_of(static_cast<std::size_t>(yaws)), cos_of(yaw_of.size()), sin_of(yaw_of.size());
  for (int h = 0; h < yaws; ++h) {
    const double yaw = q[2] + 2 * M_PI * h / yaws;  // headings relative to the current one: no full turns
    yaw_of[static_cast<std::size_t>(h)] = h <= yaws / 2 ? yaw : yaw - 2 * M_PI;
    const double c = std::cos(yaw), sn = std::sin(yaw);
    cos_of[static_cast<std::size_t>(h)] = c;
    sin_of[static_cast<std::size_t>(h)] = sn;
    for (std::size_t k = i; k < end; ++k) {
      const Vec3& p = targets[k].p_W;
      const Vec3& a = targets[k].axis_W;
      const std::size_t at = static_cast<std::size_t>(h) * (end - i) + (k - i);
      rotated[at] = Vec3(c * p.x() + sn * p.y(), -sn * p.x() + c * p.y(), p.z());
      bins[at] = ReachabilityMap::DirectionBin(Vec3(c * a.x() + sn * a.y(), -sn * a.x() + c * a.y(), a.z()));
    }
  }
  struct Candidate {
    double x, y, yaw;
    int score;
    double travel;
  };
  std::vector<Candidate> cands;
  const Vec3& p0 = targets[i].p_W;
  const double R = map.reach_radius_m(), g = config_.map_grid_m;
  const int steps = static_cast<int>(std::ceil(R / g));
  for (int gx = -steps; gx <= steps; ++gx)
    for (int gy = -steps; gy <= steps; ++gy) {
      if (std::hypot(gx * g, gy * g) > R) continue;
      const double x = p0.x() + gx * g, y = p0.y() + gy * g;
      for (int h = 0; h < yaws; ++h) {
        const double c = cos_of[static_cast<std::size_t>(h)], sn = sin_of[static_cast<std::size_t>(h)];
        const Vec3 b(c * x + sn * y, -sn * x + c * y, 0.0);  // the base origin in the rotated frame
        const std::size_t row = static_cast<std::size_t>(h) * (end - i);
        int score = 0;
        for (std::size_t k = 0; k < end - i; ++k) {
          if (!map.Reachable(rotated[row + k] - b, bins[row + k])) break;
          ++score;
        }
        if (score == 0) continue;
        const double travel = std::hypot(x - q[0], y - q[1]) + 0.3 * std::abs(yaw_of[static_cast<std::size_t>(h)] - q[2]);
        cands.push_back({x, y, yaw_of[static_cast<std::size_t>(h)], score, travel});
      }
    }
  map_unreachable_ = cands.empty();
  if (cands.empty()) {
    why_ = fmt::format("no base pose within {:.2f} m reaches it (reachability map)", R);
    return false;
  }
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
    return a.score != b.score ? a.score > b.score : a.travel < b.travel;
  });
  // The best candidates whose trunk is clear of the scene, a grid cell and a heading apart.
  robot::KinematicsWorkspace ws(model_);
  const SceneClearance* clr = ik_.clearance();
  std::vector<const Candidate*> chosen;
  for (const auto& cd : cands) {
    if (static_cast<int>(chosen.size()) >= config_.map_candidates) break;
    bool near = false;
    for (const Candidate* o : chosen)
      near |= std::hypot(o->x - cd.x, o->y - cd.y) < 1.5 * g && std::abs(o->yaw - cd.yaw) < 3.0 * M_PI / yaws;
    if (near) continue;
    if (clr) {
      Eigen::VectorXd probe = posture_;
      probe[0] = cd.x;
      probe[1] = cd.y;
      probe[2] = cd.yaw;
      robot::ForwardKinematics(model_, probe.data(), ws);
      if (clr->BaseClearance(ws) < ik_.clearance_margin()) continue;
    }
    chosen.push_back(&cd);
  }
  int best_score = 0;
  Eigen::VectorXd best_q;
  IkResult best_res;
  for (const Candidate* cd : chosen) {
    if (best_score >= cd->score) break;  // sorted: no later candidate is predicted to do better
    Eigen::VectorXd base = q;
    base[0] = cd->x;
    base[1] = cd->y;
    base[2] = cd->yaw;
    Eigen::VectorXd trial;
    IkResult r;
    const int score = BestStart(targets, i, i + static_cast<std::size_t>(cd->score), base,
                                config_.placement_seeds, true, trial, r);
    if (score > best_score) {
      best_score = score;
      best_q = trial;
      best_res = r;
    }
  }
  if (best_score == 0) {
    why_ = chosen.empty()
               ? fmt::format("every base pose that reaches it ({} on the map) puts the trunk within {:.3f} m of the scene",
                             cands.size(), ik_.clearance_margin())
               : fmt::format("no IK solution clear of the scene from the {} best base poses of the reachability map",
                             chosen.size());
    return false;
  }
  q = best_q;
  res = best_res;
  if (score) *score = best_score;
  return true;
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
      const int score = Probe(targets, i, end, trial);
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
    // 1. The base stays still: the arm follows from where it is.
    Eigen::VectorXd trial = q;
    IkResult r = Follow(t, trial);
    bool ok = r.ok() && r.cost <= config_.base_lock_cost;
    int arm_score = 0;
    bool map_tried = false;
    map_unreachable_ = false;
    if (!ok && model_.has_planar_base() && config_.arm_restarts > 0) {
      // The arm must reconfigure, or the base move: first the arm's best new start from here
      // (the one that then follows the path longest), ...
      const std::size_t end = std::min(targets.size(), i + static_cast<std::size_t>(config_.map_lookahead_max));
      Eigen::VectorXd qa;
      IkResult ra;
      arm_score = BestStart(targets, i, end, q, config_.arm_restarts, false, qa, ra);
      // ... kept unless it gives out soon and a base pose does better.
      if (arm_score >= static_cast<int>(end - i) || arm_score >= config_.keep_arm_stretch || !map_) {
        if (arm_score > 0) {
          trial = qa;
          r = ra;
          ok = true;
        }
      } else {
        Eigen::VectorXd placed = q;
        IkResult rp;
        why_.clear();
        map_tried = true;
        int placed_score = 0;
        if (PlaceFromMap(targets, i, end, placed, rp, &placed_score) && placed_score > 2 * arm_score) {
          ++map_placements_;
          ++placements_;
          trial = placed;
          r = rp;
          ok = true;
          pt.base_moved = true;
        } else if (arm_score > 0) {
          trial = qa;
          r = ra;
          ok = true;
        }
      }
    }
    if (!ok && !model_.has_planar_base()) {
      // A fixed-base arm: random restarts are all there is.
      r = ik_.SolveWithRestarts(t, trial.data(), arm_mask_, rng_, config_.restart_budget_s,
                                posture_.data(), config_.waypoint_restarts);
      ok = r.ok();
    }
    if (!ok && model_.has_planar_base()) {
      // 2. Re-place the base behind the next stretch, facing it.
      Eigen::VectorXd placed = q;
      IkResult rp;
      bool placed_ok = false;
      if (map_ && !map_tried) {
        why_.clear();
        map_tried = true;
        placed_ok = PlaceBaseFromMap(targets, i, placed, rp);
        if (placed_ok) ++map_placements_;
        else placed = q;
      }
      // The facing heuristic only without a map (the map's candidates include its poses).
      if (!placed_ok && !map_tried) placed_ok = PlaceBase(targets, i, placed, rp);
      if (placed_ok) {
        ++placements_;
        trial = placed;
        r = rp;
        ok = true;
        pt.base_moved = true;
      } else if (map_unreachable_) {
        // No base pose puts the waypoint within the arm's reach: nothing more to try.
        trial = q;
        r = ik_.Evaluate(t, trial.data());
        r.reached = false;
        pt.why = why_;
      } else {
        // 3. Free the base: whole-body IK from the arm-only attempt, then with restarts.
        posture_.head<3>() = q.head<3>();
        trial = q;
        r = ik_.Solve(t, trial.data(), all_mask_, posture_.data());
        if (!r.ok())
          r = ik_.SolveWithRestarts(t, trial.data(), all_mask_, rng_, config_.restart_budget_s,
                                    posture_.data(), config_.waypoint_restarts);
        ok = r.ok();
        pt.base_moved = ok && (trial.head<3>() - q.head<3>()).norm() > 1e-9;
        if (!ok) pt.why = why_;
      }
    }
    // Continuous joints (and the base's heading) take the turn nearest to where they come
    // from: a restart may land a full turn away, which the robot would otherwise unwind.
    NearestTurns(trial, q);
    pt.q = trial;
    pt.ik = r;
    if (ok) q = trial;  // warm start and base lock from the last reached solution only
    return pt;
  }
}

}  // namespace sweep::motion
