#include "sweep/motion/ik.h"

#include <algorithm>
#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "sweep/core/check.h"
#include "sweep/motion/clearance.h"

namespace sweep::motion {

using geometry::Vec3;
using robot::kMaxDof;
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
using Jr = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxDof>;

std::vector<std::string> IkConfig::Validate() const {
  std::vector<std::string> p;
  if (!(position_weight > 0)) p.push_back(fmt::format("position_weight must be > 0, got {}", position_weight));
  if (!(axis_weight >= 0)) p.push_back(fmt::format("axis_weight must be >= 0, got {}", axis_weight));
  if (!(posture_gain >= 0 && posture_gain <= 1))
    p.push_back(fmt::format("posture_gain must be in [0, 1], got {}", posture_gain));
  if (!(damping > 0)) p.push_back(fmt::format("damping must be > 0, got {}", damping));
  if (restart_iterations < 1)
    p.push_back(fmt::format("restart_iterations must be >= 1, got {}", restart_iterations));
  if (max_iterations < 1) p.push_back(fmt::format("max_iterations must be >= 1, got {}", max_iterations));
  if (!(max_step_rad > 0)) p.push_back(fmt::format("max_step_rad must be > 0, got {}", max_step_rad));
  if (!(position_tolerance_m > 0))
    p.push_back(fmt::format("position_tolerance_m must be > 0, got {}", position_tolerance_m));
  if (!(angle_tolerance_rad > 0))
    p.push_back(fmt::format("angle_tolerance_rad must be > 0, got {}", angle_tolerance_rad));
  return p;
}

IkSolver::IkSolver(const robot::RobotModel& model, const IkConfig& config)
    : model_(model), config_(config), ws_(model) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad IK config: {}", fmt::join(problems, "; "));
}

// Weighted residual of eq. (11): [rho_p (p - p*); rho_a (z - a*)], after ForwardKinematics.
double IkSolver::Residual(const ToolTarget& t, Eigen::Matrix<double, 6, 1>& r) const {
  r.head<3>() = config_.position_weight * (ws_.X_WE.translation() - t.p_W);
  r.tail<3>() = config_.axis_weight * (ws_.X_WE.linear().col(2) - t.axis_W);
  return r.squaredNorm();
}

void IkSolver::ResidualAndJacobian(const ToolTarget& target, const double* q,
                                   Eigen::Matrix<double, 6, 1>& r, Eigen::MatrixXd& J) {
  robot::ForwardKinematics(model_, q, ws_);
  Residual(target, r);
  robot::ComputeJacobian(model_, ws_);
  const Vec3 z = ws_.X_WE.linear().col(2);
  J.resize(6, model_.num_joints());
  for (int i = 0; i < model_.num_joints(); ++i) {
    J.block<3, 1>(0, i) = config_.position_weight * ws_.J.block<3, 1>(0, i);
    J.block<3, 1>(3, i) = config_.axis_weight * ws_.J.block<3, 1>(3, i).cross(z);
  }
}

void IkSolver::SetClearance(const SceneClearance* clearance, double margin) {
  SWEEP_THROW_UNLESS(margin >= 0 && std::isfinite(margin), "clearance margin must be >= 0, got {}", margin);
  SWEEP_THROW_UNLESS(clearance == nullptr || &clearance->model() == &model_,
                     "the clearance model belongs to another robot model");
  clearance_ = clearance;
  margin_ = margin;
}

void IkSolver::SetSelfCheck(const SelfCollision* self) {
  SWEEP_THROW_UNLESS(self == nullptr || &self->model() == &model_, "the self-collision check belongs to another robot model");
  self_check_ = self;
}

IkResult IkSolver::Evaluate(const ToolTarget& target, const double* q) {
  robot::ForwardKinematics(model_, q, ws_);
  Eigen::Matrix<double, 6, 1> r;
  IkResult res;
  res.cost = Residual(target, r);
  res.pos_err = (ws_.X_WE.translation() - target.p_W).norm();
  const double c = std::clamp(ws_.X_WE.linear().col(2).dot(target.axis_W), -1.0, 1.0);
  res.ang_err = std::acos(c);
  res.reached = res.pos_err <= config_.position_tolerance_m && res.ang_err <= config_.angle_tolerance_rad;
  Judge(target, res);
  return res;
}

void IkSolver::Judge(const ToolTarget& target, IkResult& res) const {
  if (clearance_) {
    const ClearanceResult c = clearance_->Evaluate(ws_);
    res.clearance = std::min({c.clearance, clearance_->ToolClearance(ws_, &target.p_W, 1), clearance_->SelfDistance(ws_)});
    res.clearance_sphere = c.sphere;
  } else if (self_check_ && !self_check_->AtLeast(ws_, 0.0)) {
    res.clearance = self_check_->Evaluate(ws_).distance;
  }
}

IkResult IkSolver::Solve(const ToolTarget& target, double* q, JointMask active,
                         const double* q_posture) {
  return Solve(target, q, active, q_posture, config_.max_iterations);
}

IkResult IkSolver::Solve(const ToolTarget& target, double* q, JointMask active,
                         const double* q_posture, int max_iterations) {
  const int n = model_.num_joints();
  int idx[kMaxDof];
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (active & (1u << i)) idx[m++] = i;
  IkResult res = Evaluate(target, q);
  if (m == 0) return res;
  // Converge well below the tolerance so that "reached" is robust.
  const double pos_goal = 0.05 * config_.position_tolerance_m;
  const double ang_goal = 0.05 * config_.angle_tolerance_rad;
  double lambda = config_.damping;
  Eigen::Matrix<double, 6, 1> r;
  double cost = Residual(target, r);
  // With a scene the step is judged on the task cost plus the squared penetration into the
  // scene, and the null space is also used to push the spheres closer than the margin away
  // (gain per m^2). The margin itself is not in the merit: it is kept where the task leaves
  // room, and must not stop the tool from reaching a waypoint close to the scene.
  constexpr double kClearanceGain = 5.0;
  // Within this of the scene the merit already counts: a solution converging onto the scene's
  // surface would otherwise end a fraction of a millimetre inside it, and be refused.
  constexpr double kContactBand = 0.002;
  // The tool is in the merit too, away from the waypoint it serves (docs/formats.md#obstacle-scene).
  auto penalty = [&]() {
    return clearance_ ? clearance_->Penalty(ws_, kContactBand) + clearance_->ToolPenalty(ws_, &target.p_W, 1) : 0.0;
  };
  auto deficit = [&]() { return clearance_ && margin_ > 0 ? clearance_->Penalty(ws_, margin_) : 0.0; };
  double pen = penalty(), def = deficit();
  double gc[kMaxDof];
  Jr J(6, m);
  Mat H(m, m);
  Vec g(m), dq(m), dn(m);
  double qn[kMaxDof];
  bool blocked[kMaxDof];
  int it = 0;
  for (; it < max_iterations; ++it) {
    // Converged: the task met and nothing inside the scene; a deficit within the margin gets a
    // few more iterations of null-space push.
    if (res.pos_err <= pos_goal && res.ang_err <= ang_goal && pen <= 0 && (def <= 0 || it >= 10)) break;
    const bool push = def > 0;
    if (push) clearance_->PushDirection(ws_, margin_, gc);
    robot::ComputeJacobian(model_, ws_);
    const Vec3 z = ws_.X_WE.linear().col(2);
    for (int c = 0; c < m; ++c) {
      const int i = idx[c];
      J.block<3, 1>(0, c) = config_.position_weight * ws_.J.block<3, 1>(0, i);
      // d(z)/dq = w x z for the tool axis z (docs/design.md#facts: the 3-vector residual keeps a gradient).
      J.block<3, 1>(3, c) = config_.axis_weight * ws_.J.block<3, 1>(3, i).cross(z);
      blocked[c] = false;
    }
    bool accepted = false;
    // The null-space terms ride on the first attempt only: with the damping raised, the
    // projection no longer keeps them out of the task, and they would stop the solver short.
    bool null_space = true;
    for (int attempt = 0; attempt < 8 && !accepted; ++attempt) {
      // Projected damped least squares: joints at a limit that the step pushes outwards are
      // frozen and the step recomputed (a small active-set loop).
      for (int pass = 0; pass < 3; ++pass) {
        H.noalias() = J.transpose() * J;
        g.noalias() = J.transpose() * r;
        for (int c = 0; c < m; ++c) {
          H(c, c) += lambda;
          if (blocked[c]) {
            H.row(c).setZero();
            H.col(c).setZero();
            H(c, c) = 1;
            g[c] = 0;
          }
        }
        Eigen::LLT<Mat> llt(H);
        dq = -llt.solve(g);
        if (null_space && ((q_posture && config_.posture_gain > 0) || push)) {
          // Null-space posture and clearance: dn = (I - H^-1 J^T J) (k (q_ref - q) + k_c g).
          for (int c = 0; c < m; ++c) {
            double v = q_posture ? config_.posture_gain * (q_posture[idx[c]] - q[idx[c]]) : 0.0;
            if (push) v += kClearanceGain * gc[idx[c]];
            dn[c] = blocked[c] ? 0.0 : v;
          }
          Vec jj = J.transpose() * (J * dn);
          for (int c = 0; c < m; ++c)
            if (blocked[c]) jj[c] = 0;
          dq += dn - llt.solve(jj);
        }
        bool changed = false;
        for (int c = 0; c < m; ++c) {
          const auto& jt = model_.joint(idx[c]);
          const double v = q[idx[c]] + dq[c];
          if (!blocked[c] && ((v > jt.upper && q[idx[c]] >= jt.upper - 1e-12) ||
                              (v < jt.lower && q[idx[c]] <= jt.lower + 1e-12))) {
            blocked[c] = true;
            changed = true;
          }
        }
        if (!changed) break;
      }
      const double step = dq.cwiseAbs().maxCoeff();
      const double scale = step > config_.max_step_rad ? config_.max_step_rad / step : 1.0;
      for (int i = 0; i < n; ++i) qn[i] = q[i];
      for (int c = 0; c < m; ++c) qn[idx[c]] = q[idx[c]] + scale * dq[c];
      model_.Clamp(qn);
      robot::ForwardKinematics(model_, qn, ws_);
      Eigen::Matrix<double, 6, 1> rn;
      const double cn = Residual(target, rn);
      const double pn = penalty(), dfn = deficit();
      const double merit = cost + pen, mn = cn + pn;
      const double pos_n = (ws_.X_WE.translation() - target.p_W).norm();
      const double ang_n = std::acos(std::clamp(ws_.X_WE.linear().col(2).dot(target.axis_W), -1.0, 1.0));
      // A push step is also taken when it keeps the task met and the penetration no worse.
      const bool kept = push && dfn < def && pn <= pen && pos_n <= pos_goal && ang_n <= ang_goal;
      if (mn < merit || (mn <= merit * (1 + 1e-12) && q_posture) || kept) {
        accepted = true;
        for (int i = 0; i < n; ++i) q[i] = qn[i];
        cost = cn;
        pen = pn;
        def = dfn;
        r = rn;
        lambda = std::max(lambda * 0.1, 1e-9);
        res.pos_err = pos_n;
        res.ang_err = ang_n;
      } else if (null_space && ((q_posture && config_.posture_gain > 0) || push)) {
        null_space = false;  // the task step alone, at the same damping
      } else {
        lambda *= 10;
      }
    }
    if (!accepted) {
      robot::ForwardKinematics(model_, q, ws_);  // restore the workspace to q
      break;                                      // a local minimum (or the limits) stop us
    }
  }
  res.iterations = it;
  res.cost = cost;
  res.reached = res.pos_err <= config_.position_tolerance_m && res.ang_err <= config_.angle_tolerance_rad;
  if (clearance_ || self_check_) {
    robot::ForwardKinematics(model_, q, ws_);
    Judge(target, res);
  }
  return res;
}

IkResult IkSolver::SolveWithRestarts(const ToolTarget& target, double* q, JointMask active,
                                     std::mt19937& rng, double time_budget_s,
                                     const double* q_posture, int max_restarts) {
  if (max_restarts < 0) max_restarts = config_.max_restarts;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const int n = model_.num_joints();
  double best[kMaxDof], trial[kMaxDof];
  for (int i = 0; i < n; ++i) best[i] = trial[i] = q[i];
  IkResult best_res = Solve(target, best, active, q_posture);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int restarts = 0;
  while (!best_res.ok() && restarts < max_restarts &&
         (time_budget_s <= 0 || std::chrono::duration<double>(Clock::now() - t0).count() < time_budget_s)) {
    for (int i = 0; i < n; ++i) {
      trial[i] = q[i];
      if (!(active & (1u << i))) continue;
      const auto& j = model_.joint(i);
      if (j.bounded() && (j.type == robot::JointType::kRevolute || j.upper - j.lower <= 2.0)) {
        trial[i] = j.lower + u(rng) * (j.upper - j.lower);
      } else if (j.type == robot::JointType::kRevolute) {
        trial[i] = -M_PI + 2 * M_PI * u(rng);
      }
    }
    ++restarts;
    IkResult r = Solve(target, trial, active, q_posture, config_.restart_iterations);
    if (!r.reached && r.cost < 1e-4) r = Solve(target, trial, active, q_posture);  // nearly there
    // Better: collision-free beats in collision, then reached beats not, then lower cost.
    auto rank = [](const IkResult& x) { return (x.clearance >= 0 ? 2 : 0) + (x.reached ? 1 : 0); };
    if (rank(r) > rank(best_res) || (rank(r) == rank(best_res) && r.cost < best_res.cost)) {
      best_res = r;
      for (int i = 0; i < n; ++i) best[i] = trial[i];
    }
  }
  for (int i = 0; i < n; ++i) q[i] = best[i];
  best_res.restarts = restarts;
  return best_res;
}

}  // namespace sweep::motion
