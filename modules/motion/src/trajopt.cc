#include "sweep/motion/trajopt.h"

#include <fmt/format.h>

#include <cmath>

#include "sweep/core/check.h"
#include "sweep/motion/banded.h"

namespace sweep::motion {

using geometry::Vec3;

std::vector<std::string> TrajOptConfig::Validate() const {
  std::vector<std::string> p;
  auto pos = [&](double v, const char* name) {
    if (!(v > 0)) p.push_back(fmt::format("{} must be > 0, got {}", name, v));
  };
  auto nonneg = [&](double v, const char* name) {
    if (!(v >= 0)) p.push_back(fmt::format("{} must be >= 0, got {}", name, v));
  };
  pos(position_weight, "position_weight");
  nonneg(axis_weight, "axis_weight");
  nonneg(acceleration_weight, "acceleration_weight");
  nonneg(velocity_weight, "velocity_weight");
  nonneg(base_velocity_weight, "base_velocity_weight");
  pos(limit_weight, "limit_weight");
  nonneg(position_margin, "position_margin");
  if (!(velocity_margin >= 0 && velocity_margin < 0.5))
    p.push_back(fmt::format("velocity_margin must be in [0, 0.5), got {}", velocity_margin));
  if (max_iterations < 1) p.push_back(fmt::format("max_iterations must be >= 1, got {}", max_iterations));
  if (penalty_rounds < 1) p.push_back(fmt::format("penalty_rounds must be >= 1, got {}", penalty_rounds));
  pos(relative_tolerance, "relative_tolerance");
  nonneg(clearance_weight, "clearance_weight");
  nonneg(clearance_margin_m, "clearance_margin_m");
  nonneg(tool_margin_m, "tool_margin_m");
  return p;
}

namespace {

class Problem {
 public:
  Problem(const robot::RobotModel& model, const TrajOptProblem& p, const TrajOptConfig& c)
      : model_(model), p_(p), c_(c), ws_(model), n_(model.num_joints()),
        N_(static_cast<int>(p.q.size())) {
    frozen_.assign(static_cast<std::size_t>(n_), false);
    if (c.ignore_last_joint && n_ > 0) frozen_.back() = true;
    base_ = model.has_planar_base() ? 3 : 0;
  }
  int size() const { return N_ * n_; }
  int bandwidth() const { return 2 * n_; }
  bool Frozen(int var) const {
    return frozen_[static_cast<std::size_t>(var % n_)] ||
           (!p_.fixed.empty() && p_.fixed[static_cast<std::size_t>(var / n_)]);
  }

  /// Cost at x; with H and g non-null also the Gauss-Newton normal equations.
  double Evaluate(const Eigen::VectorXd& x, double wl, BandedSpd* H, Eigen::VectorXd* g) {
    const bool asm_ = H != nullptr;
    if (asm_) {
      H->SetZero();
      g->setZero(size());
    }
    double cost = 0;
    // A residual r with sparse gradient {(var, d)}: cost += r^2, H += d d^T, g += d r.
    auto add = [&](double r, const int* vars, const double* d, int m) {
      cost += r * r;
      if (!asm_) return;
      for (int a = 0; a < m; ++a) {
        if (Frozen(vars[a])) continue;
        (*g)[vars[a]] += d[a] * r;
        for (int b = 0; b <= a; ++b)
          if (!Frozen(vars[b])) H->Add(vars[a], vars[b], d[a] * d[b]);
      }
    };
    // Tool targets.
    Eigen::Matrix<double, 6, robot::kMaxDof> Jr;
    for (int k = 0; k < N_; ++k) {
      const auto& tg = p_.target[static_cast<std::size_t>(k)];
      if (!tg) continue;
      robot::ForwardKinematics(model_, x.data() + k * n_, ws_);
      Eigen::Matrix<double, 6, 1> r;
      const Vec3 z = ws_.X_WE.linear().col(2);
      r.head<3>() = c_.position_weight * (ws_.X_WE.translation() - tg->p_W);
      r.tail<3>() = c_.axis_weight * (z - tg->axis_W);
      cost += r.squaredNorm();
      if (!asm_) continue;
      robot::ComputeJacobian(model_, ws_);
      for (int i = 0; i < n_; ++i) {
        Jr.block<3, 1>(0, i) = c_.position_weight * ws_.J.block<3, 1>(0, i);
        Jr.block<3, 1>(3, i) = c_.axis_weight * ws_.J.block<3, 1>(3, i).cross(z);
      }
      const int o = k * n_;
      for (int a = 0; a < n_; ++a) {
        if (Frozen(o + a)) continue;
        (*g)[o + a] += Jr.col(a).dot(r);
        for (int b = 0; b <= a; ++b)
          if (!Frozen(o + b)) H->Add(o + a, o + b, Jr.col(a).dot(Jr.col(b)));
      }
    }
    // Second-order smoothness: finite-difference accelerations on the non-uniform grid.
    if (c_.acceleration_weight > 0) {
      for (int k = 1; k + 1 < N_; ++k) {
        const double h0 = p_.t[k] - p_.t[k - 1], h1 = p_.t[k + 1] - p_.t[k];
        const double cm = 2 / ((h0 + h1) * h0), cp = 2 / ((h0 + h1) * h1);
        const double d[3] = {c_.acceleration_weight * cm, -c_.acceleration_weight * (cm + cp),
                             c_.acceleration_weight * cp};
        for (int j = 0; j < n_; ++j) {
          const int v[3] = {(k - 1) * n_ + j, k * n_ + j, (k + 1) * n_ + j};
          add(d[0] * x[v[0]] + d[1] * x[v[1]] + d[2] * x[v[2]], v, d, 3);
        }
      }
    }
    // Velocities: a small regulariser on all joints, the base-motion penalty, velocity limits.
    for (int k = 0; k + 1 < N_; ++k) {
      const double h = p_.t[k + 1] - p_.t[k];
      for (int j = 0; j < n_; ++j) {
        const int v[2] = {k * n_ + j, (k + 1) * n_ + j};
        const double vel = (x[v[1]] - x[v[0]]) / h;
        const double w = c_.velocity_weight + (j < base_ ? c_.base_velocity_weight : 0.0);
        if (w > 0) {
          const double d[2] = {-w / h, w / h};
          add(w * vel, v, d, 2);
        }
        const double vmax = model_.joint(j).velocity * (1 - c_.velocity_margin);
        if (std::abs(vel) > vmax) {
          const double s = std::sqrt(wl);
          const double d[2] = {-s / h, s / h};
          add(s * (vel - std::copysign(vmax, vel)), v, d, 2);
        }
      }
    }
    // Position limits.
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < n_; ++j) {
        const auto& jt = model_.joint(j);
        if (!jt.bounded()) continue;
        const double m = std::min(c_.position_margin, 0.25 * (jt.upper - jt.lower));
        const int v = k * n_ + j;
        const double e = x[v] > jt.upper - m ? x[v] - (jt.upper - m)
                         : x[v] < jt.lower + m ? x[v] - (jt.lower + m) : 0.0;
        if (e != 0) {
          const double s = std::sqrt(wl);
          add(s * e, &v, &s, 1);
        }
      }
    // Clearance: R = w sqrt(P) per point, P the sum of (margin - d)^2 over the spheres and
    // body pairs inside the margin (SceneClearance::Penalty) and over the tool's spheres
    // inside tool_margin away from the waypoints served; dR/dq = -w push / sqrt(P), push the
    // sum of (margin - d) J^T grad d (SceneClearance::PushDirection, and the tool's here).
    if (p_.clearance && c_.clearance_weight > 0) {
      const SceneClearance& clr = *p_.clearance;
      const double w = c_.clearance_weight, margin = c_.clearance_margin_m, tm = c_.tool_margin_m;
      const auto& spheres = model_.collision_spheres();
      robot::Jacobian J(6, n_);
      for (int k = 0; k < N_; ++k) {
        robot::ForwardKinematics(model_, x.data() + k * n_, ws_);
        double pen = clr.Penalty(ws_, margin);
        const std::vector<Vec3>* served = p_.served.empty() ? nullptr : &p_.served[static_cast<std::size_t>(k)];
        if (asm_) std::fill(tool_push_.begin(), tool_push_.end(), 0.0);
        for (int i : clr.tool_spheres()) {
          const auto& sp = spheres[static_cast<std::size_t>(i)];
          const Vec3 c = robot::SphereCenter(model_, ws_, sp);
          bool exempt = false;
          if (served)
            for (const Vec3& v : *served) exempt |= (c - v).norm() - sp.radius <= clr.tool_exempt_m();
          if (exempt) continue;
          Vec3 grad;
          const double d = clr.field().Distance(c, &grad) - sp.radius;
          if (d >= tm) continue;
          pen += (tm - d) * (tm - d);
          if (!asm_) continue;
          robot::PointJacobian(model_, ws_, sp.body, c, J);
          const Eigen::VectorXd gi = J.topRows<3>().transpose() * grad;
          for (int j = 0; j < n_; ++j) tool_push_[static_cast<std::size_t>(j)] += (tm - d) * gi[j];
        }
        if (!(pen > 0)) continue;
        const double root = std::sqrt(pen);
        cost += w * w * pen;
        if (!asm_) continue;
        clr.PushDirection(ws_, margin, push_.data());
        for (int j = 0; j < n_; ++j) push_[static_cast<std::size_t>(j)] += tool_push_[static_cast<std::size_t>(j)];
        const int o = k * n_;
        for (int a = 0; a < n_; ++a) grad_[static_cast<std::size_t>(a)] = -w * push_[static_cast<std::size_t>(a)] / root;
        for (int a = 0; a < n_; ++a) {
          if (Frozen(o + a)) continue;
          const double da = grad_[static_cast<std::size_t>(a)];
          (*g)[o + a] += da * w * root;
          for (int b = 0; b <= a; ++b)
            if (!Frozen(o + b)) H->Add(o + a, o + b, da * grad_[static_cast<std::size_t>(b)]);
        }
      }
    }
    if (asm_)
      for (int v = 0; v < size(); ++v)
        if (Frozen(v)) H->at(v, v) = 1.0;
    return cost;
  }

  /// Largest limit excess (no margins): position and velocity.
  double Violation(const Eigen::VectorXd& x, const std::vector<double>& t) const {
    double worst = 0;
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < n_; ++j) {
        const auto& jt = model_.joint(j);
        const double q = x[k * n_ + j];
        worst = std::max({worst, q - jt.upper, jt.lower - q});
        if (k + 1 < N_) {
          const double vel = std::abs(x[(k + 1) * n_ + j] - q) / (t[k + 1] - t[k]);
          worst = std::max(worst, vel - jt.velocity);
        }
      }
    return worst;
  }

 private:
  const robot::RobotModel& model_;
  const TrajOptProblem& p_;
  const TrajOptConfig& c_;
  robot::KinematicsWorkspace ws_;
  int n_, N_, base_ = 0;
  std::vector<bool> frozen_;
  std::vector<double> push_ = std::vector<double>(robot::kMaxDof), grad_ = std::vector<double>(robot::kMaxDof),
                      tool_push_ = std::vector<double>(robot::kMaxDof);
};

}  // namespace

double TrajOptCost(const robot::RobotModel& model, const TrajOptProblem& problem,
                   const TrajOptConfig& config, const Eigen::VectorXd& x, double limit_weight,
                   Eigen::VectorXd* gradient) {
  Problem P(model, problem, config);
  SWEEP_THROW_UNLESS(x.size() == P.size(), "x has {} values, expected {}", x.size(), P.size());
  if (!gradient) return P.Evaluate(x, limit_weight, nullptr, nullptr);
  BandedSpd H(P.size(), P.bandwidth());
  const double c = P.Evaluate(x, limit_weight, &H, gradient);
  *gradient *= 2.0;  // g = J^T r and cost = r^T r
  return c;
}

TrajOptResult OptimizeTrajectory(const robot::RobotModel& model, const TrajOptProblem& problem,
                                 const TrajOptConfig& config, const StopCondition& stop) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad trajectory optimisation config: {}",
                     fmt::join(problems, "; "));
  const int n = model.num_joints();
  const std::size_t N = problem.q.size();
  SWEEP_THROW_UNLESS(problem.t.size() == N && problem.target.size() == N,
                     "trajectory problem sizes disagree: {} times, {} configurations, {} targets",
                     problem.t.size(), N, problem.target.size());
  SWEEP_THROW_UNLESS(N >= 1, "trajectory problem has no points");
  SWEEP_THROW_UNLESS(problem.fixed.empty() || problem.fixed.size() == N, "trajectory problem: {} fixed flags for {} points",
                     problem.fixed.size(), N);
  SWEEP_THROW_UNLESS(problem.served.empty() || problem.served.size() == N,
                     "trajectory problem: {} served lists for {} points", problem.served.size(), N);
  for (std::size_t k = 0; k < N; ++k) {
    SWEEP_THROW_UNLESS(problem.q[k].size() == n && problem.q[k].allFinite(),
                       "trajectory point {}: configuration must have {} finite values", k, n);
    SWEEP_THROW_UNLESS(std::isfinite(problem.t[k]) && (k == 0 || problem.t[k] > problem.t[k - 1]),
                       "trajectory point {}: t = {} is not strictly increasing", k, problem.t[k]);
  }
  Problem P(model, problem, config);
  Eigen::VectorXd x(P.size());
  for (std::size_t k = 0; k < N; ++k) x.segment(static_cast<int>(k) * n, n) = problem.q[k];

  TrajOptResult res;
  BandedSpd H(P.size(), P.bandwidth());
  Eigen::VectorXd g, dx;
  double wl = config.limit_weight;
  res.initial_cost = P.Evaluate(x, wl, nullptr, nullptr);
  for (int round = 0; round < config.penalty_rounds && !res.stopped; ++round) {
    double lambda = 1e-6;
    double cost = P.Evaluate(x, wl, &H, &g);
    for (int it = 0; it < config.max_iterations; ++it) {
      if (stop.should_stop()) {
        res.stopped = true;
        break;
      }
      ++res.iterations;
      BandedSpd A = H;
      for (int v = 0; v < P.size(); ++v) A.at(v, v) += lambda * std::max(H.at(v, v), 1e-6);
      bool improved = false;
      double new_cost = cost;
      Eigen::VectorXd xn;
      for (int attempt = 0; attempt < 10; ++attempt) {
        if (A.Factor()) {
          dx = -g;
          A.Solve(dx);
          xn = x + dx;
          new_cost = P.Evaluate(xn, wl, nullptr, nullptr);
          if (new_cost < cost) {
            improved = true;
            break;
          }
        }
        lambda *= 10;
        A = H;
        for (int v = 0; v < P.size(); ++v) A.at(v, v) += lambda * std::max(H.at(v, v), 1e-6);
      }
      if (!improved) break;
      const double rel = (cost - new_cost) / std::max(cost, 1e-300);
      x = xn;
      cost = P.Evaluate(x, wl, &H, &g);
      lambda = std::max(lambda * 0.2, 1e-9);
      if (rel < config.relative_tolerance) break;
    }
    res.final_cost = cost;
    if (P.Violation(x, problem.t) <= 0) break;
    wl *= 10;
  }
  // Polish: the penalties leave small tracking errors; a few projected damped least-squares
  // iterations per target point remove them (each moves its point by about its error only).
  if (config.polish_position_tolerance_m > 0 && config.polish_angle_tolerance_rad > 0 && !res.stopped) {
    IkConfig pc;
    pc.position_tolerance_m = config.polish_position_tolerance_m;
    pc.angle_tolerance_rad = config.polish_angle_tolerance_rad;
    pc.max_iterations = 30;
    IkSolver ik(model, pc);
    // Without a scene (a self-only check against an empty field) the solves are judged, not
    // steered: in the merit the body pairs cost 5x (ik.h, SetSelfCheck).
    if (problem.clearance && problem.clearance->field().empty()) ik.SetSelfCheck(problem.clearance->self());
    else if (problem.clearance) ik.SetClearance(problem.clearance, config.clearance_margin_m);
    JointMask all = AllJoints(n);
    if (config.ignore_last_joint && n > 0) all &= ~(1u << (n - 1));
    const JointMask arm = model.has_planar_base() ? all & ~7u : all;
    Eigen::VectorXd qk(n);
    for (std::size_t k = 0; k < N; ++k) {
      const auto& tg = problem.target[k];
      if (!tg) continue;
      qk = x.segment(static_cast<int>(k) * n, n);
      model.Clamp(qk.data());
      const IkResult before = ik.Evaluate(*tg, qk.data());
      if (before.reached) continue;
      IkResult r = ik.Solve(*tg, qk.data(), arm);
      if (!r.reached && arm != all) r = ik.Solve(*tg, qk.data(), all);
      if (r.cost < before.cost) {
        x.segment(static_cast<int>(k) * n, n) = qk;
        ++res.polished;
      }
    }
  }
  res.max_violation_before_projection = std::max(0.0, P.Violation(x, problem.t));

  // Verified feasibility: clamp positions, then lengthen any step still too fast.
  res.q.resize(N);
  res.t = problem.t;
  for (std::size_t k = 0; k < N; ++k) {
    res.q[k] = x.segment(static_cast<int>(k) * n, n);
    model.Clamp(res.q[k].data());
  }
  std::vector<double> dt(N, 0.0);
  for (std::size_t k = 1; k < N; ++k) {
    dt[k] = problem.t[k] - problem.t[k - 1];
    for (int j = 0; j < n; ++j) {
      const double need = std::abs(res.q[k][j] - res.q[k - 1][j]) / model.joint(j).velocity;
      if (need > dt[k]) {
        dt[k] = need * (1 + 1e-9);
        res.retimed = true;
      }
    }
    res.t[k] = res.t[k - 1] + dt[k];
  }
  return res;
}

}  // namespace sweep::motion
