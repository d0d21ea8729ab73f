#include "sweep/motion/trajectory.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace sweep::motion {

double PositionLimitViolation(const robot::RobotModel& model, const std::vector<double>& q) {
  double v = 0;
  for (int i = 0; i < model.num_joints() && i < static_cast<int>(q.size()); ++i) {
    const auto& j = model.joint(i);
    const double qi = q[static_cast<std::size_t>(i)];
    v = std::max({v, qi - j.upper, j.lower - qi});
  }
  return v;
}

std::vector<std::string> ValidateTrajectory(const Trajectory& traj, const robot::RobotModel& model) {
  std::vector<std::string> p;
  const std::size_t n = static_cast<std::size_t>(model.num_joints());
  const bool moves_body = std::find(traj.joints.begin(), traj.joints.end(), "base_z") != traj.joints.end();
  if (moves_body && !model.has_body_dofs())
    p.push_back(fmt::format("the trajectory moves the body (base_z, base_pitch, base_roll) but robot '{}' has no "
                            "body degrees of freedom (robot_body_dofs in its config)", model.name()));
  if (traj.joints.size() != n)
    p.push_back(fmt::format("trajectory has {} joints, robot '{}' has {}", traj.joints.size(),
                            model.name(), n));
  for (std::size_t i = 0; i < traj.joints.size() && i < n; ++i)
    if (traj.joints[i] != model.joint(static_cast<int>(i)).name)
      p.push_back(fmt::format("joints[{}] is '{}', robot has '{}'", i, traj.joints[i],
                              model.joint(static_cast<int>(i)).name));
  constexpr double kTol = 1e-9;
  for (std::size_t k = 0; k < traj.points.size(); ++k) {
    const auto& pt = traj.points[k];
    if (!std::isfinite(pt.t)) p.push_back(fmt::format("points[{}].t is not finite", k));
    if (pt.q.size() != traj.joints.size()) {
      p.push_back(fmt::format("points[{}].q has {} values, expected {}", k, pt.q.size(),
                              traj.joints.size()));
      continue;
    }
    bool finite = true;
    for (double v : pt.q) finite &= std::isfinite(v);
    if (!finite) {
      p.push_back(fmt::format("points[{}].q contains NaN or infinity", k));
      continue;
    }
    if (pt.q.size() == n) {
      for (std::size_t i = 0; i < n; ++i) {
        const auto& j = model.joint(static_cast<int>(i));
        if (pt.q[i] < j.lower - kTol || pt.q[i] > j.upper + kTol)
          p.push_back(fmt::format("points[{}]: {} = {} outside [{}, {}]", k, j.name, pt.q[i],
                                  j.lower, j.upper));
      }
    }
    if (k == 0) continue;
    const auto& prev = traj.points[k - 1];
    const double dt = pt.t - prev.t;
    if (!(dt > 0)) {
      p.push_back(fmt::format("points[{}].t = {} is not after points[{}].t = {}", k, pt.t, k - 1,
                              prev.t));
      continue;
    }
    if (prev.q.size() != n || pt.q.size() != n) continue;
    bool prev_finite = true;
    for (double v : prev.q) prev_finite &= std::isfinite(v);
    if (!prev_finite) continue;  // already reported
    for (std::size_t i = 0; i < n; ++i) {
      const auto& j = model.joint(static_cast<int>(i));
      const double speed = std::abs(pt.q[i] - prev.q[i]) / dt;
      if (!std::isfinite(speed) || speed > j.velocity * (1 + 1e-6) + kTol)
        p.push_back(fmt::format("points[{}]: {} speed {} exceeds its limit {}", k, j.name, speed,
                                j.velocity));
    }
  }
  return p;
}

TrajectoryMetrics ComputeMetrics(const Trajectory& traj, const robot::RobotModel& model) {
  TrajectoryMetrics m;
  const auto& P = traj.points;
  m.points = static_cast<int>(P.size());
  if (P.empty()) return m;
  m.duration_s = P.back().t - P.front().t;
  double se_p = 0, se_a = 0;
  for (std::size_t k = 0; k < P.size(); ++k) {
    const auto& pt = P[k];
    m.max_limit_violation = std::max(m.max_limit_violation, pt.limit_violation);
    if (std::isfinite(pt.clearance)) {
      if (!(pt.clearance >= m.min_clearance)) m.min_clearance = pt.clearance;
      if (pt.clearance < 0) ++m.negative_clearance_points;
    }
    if (k > 0 && pt.waypoint < 0) m.transfer_s += pt.t - P[k - 1].t;
    if (k > 0 && pt.waypoint >= 0 && P[k - 1].waypoint == pt.waypoint - 1 && P[k - 1].surface == pt.surface &&
        pt.q.size() == P[k - 1].q.size()) {
      const std::size_t b = static_cast<std::size_t>(model.base_joints());
      for (std::size_t i = b; i < pt.q.size(); ++i)
        m.max_sweep_joint_step = std::max(m.max_sweep_joint_step, std::abs(pt.q[i] - P[k - 1].q[i]));
    }
    if (pt.waypoint < 0) continue;
    ++m.waypoints;
    if (!pt.reached) ++m.unreached;
    m.max_pos_err = std::max(m.max_pos_err, pt.pos_err);
    m.max_ang_err = std::max(m.max_ang_err, pt.ang_err);
    se_p += pt.pos_err * pt.pos_err;
    se_a += pt.ang_err * pt.ang_err;
  }
  if (m.waypoints > 0) {
    m.rms_pos_err = std::sqrt(se_p / m.waypoints);
    m.rms_ang_err = std::sqrt(se_a / m.waypoints);
  }
  const std::size_t n = static_cast<std::size_t>(model.num_joints());
  const int base = model.base_joints();
  // Velocities at step midpoints, accelerations and jerks from their differences.
  std::vector<std::vector<double>> v;
  std::vector<double> tv;
  for (std::size_t k = 1; k < P.size(); ++k) {
    const double dt = P[k].t - P[k - 1].t;
    if (!(dt > 0) || P[k].q.size() != n || P[k - 1].q.size() != n) continue;
    std::vector<double> vk(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double d = P[k].q[i] - P[k - 1].q[i];
      vk[i] = d / dt;
      m.max_speed_ratio = std::max(m.max_speed_ratio, std::abs(vk[i]) / model.joint(static_cast<int>(i)).velocity);
      if (static_cast<int>(i) >= base) m.max_joint_step = std::max(m.max_joint_step, std::abs(d));
    }
    if (base == 3) {
      const double step = std::hypot(P[k].q[0] - P[k - 1].q[0], P[k].q[1] - P[k - 1].q[1]);
      m.base_travel_m += step;
      if (step > 1e-3) ++m.base_moves;
    }
    v.push_back(vk);
    tv.push_back(0.5 * (P[k].t + P[k - 1].t));
  }
  auto diff = [&](const std::vector<std::vector<double>>& x, const std::vector<double>& tx,
                  std::vector<std::vector<double>>& y, std::vector<double>& ty) {
    for (std::size_t k = 1; k < x.size(); ++k) {
      const double dt = tx[k] - tx[k - 1];
      std::vector<double> yk(n);
      for (std::size_t i = 0; i < n; ++i) yk[i] = (x[k][i] - x[k - 1][i]) / dt;
      y.push_back(yk);
      ty.push_back(0.5 * (tx[k] + tx[k - 1]));
    }
  };
  auto rms = [&](const std::vector<std::vector<double>>& x) {
    double s = 0;
    std::size_t c = 0;
    for (const auto& xk : x)
      for (double e : xk) {
        s += e * e;
        ++c;
      }
    return c ? std::sqrt(s / static_cast<double>(c)) : 0.0;
  };
  std::vector<std::vector<double>> a, j;
  std::vector<double> ta, tj;
  diff(v, tv, a, ta);
  diff(a, ta, j, tj);
  m.rms_velocity = rms(v);
  m.rms_acceleration = rms(a);
  m.rms_jerk = rms(j);
  return m;
}

}  // namespace sweep::motion
