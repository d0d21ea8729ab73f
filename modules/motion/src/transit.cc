#include "sweep/motion/transit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sweep/core/check.h"

namespace sweep::motion {

std::vector<std::string> TransitConfig::Validate() const {
  std::vector<std::string> p;
  if (!(speed_fraction > 0 && speed_fraction <= 1))
    p.push_back(fmt::format("speed_fraction must be in (0, 1], got {}", speed_fraction));
  if (!(sample_dt_s > 0)) p.push_back(fmt::format("sample_dt_s must be > 0, got {}", sample_dt_s));
  if (!(min_duration_s >= 0)) p.push_back(fmt::format("min_duration_s must be >= 0, got {}", min_duration_s));
  return p;
}

std::vector<std::pair<double, Eigen::VectorXd>> JointTransit(const robot::RobotModel& model,
                                                              const Eigen::VectorXd& qa,
                                                              const Eigen::VectorXd& qb,
                                                              const TransitConfig& config) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad transit config: {}", fmt::join(problems, "; "));
  const int n = model.num_joints();
  SWEEP_THROW_UNLESS(qa.size() == n && qb.size() == n, "transit configurations must have {} values", n);
  // One path parameter s in [0, 1] for all joints (a straight line in joint space), with a
  // trapezoidal speed profile at speed_fraction of the tightest joint's velocity and
  // acceleration limits: |ds/dt| <= V = min v_j / |dq_j|, |d2s/dt2| <= A = min a_j / |dq_j|.
  double V = std::numeric_limits<double>::infinity(), A = V;
  for (int j = 0; j < n; ++j) {
    const double d = std::abs(qb[j] - qa[j]);
    if (d == 0) continue;
    V = std::min(V, config.speed_fraction * model.joint(j).velocity / d);
    A = std::min(A, config.speed_fraction * model.joint(j).acceleration / d);
  }
  std::vector<std::pair<double, Eigen::VectorXd>> out;
  if (!std::isfinite(V)) return out;
  // Accelerate to V (or to the middle, for a short move), cruise, brake.
  double ta = V / A, T;
  if (V * ta >= 1.0) {  // triangle: never reaches V
    ta = std::sqrt(1.0 / A);
    V = A * ta;
    T = 2 * ta;
  } else {
    T = 1.0 / V + ta;
  }
  const double T_run = T;
  T = std::max(T, config.min_duration_s);
  const double stretch = T / T_run;  // a short move spread over min_duration_s, slower
  auto s_at = [&](double t) {
    const double u = t / stretch;
    if (u <= ta) return 0.5 * A * u * u;
    if (u >= T_run - ta) {
      const double r = T_run - u;
      return 1.0 - 0.5 * A * r * r;
    }
    return 0.5 * A * ta * ta + V * (u - ta);
  };
  const int steps = std::max(2, static_cast<int>(std::ceil(T / config.sample_dt_s)));
  for (int k = 1; k <= steps; ++k) {
    const double t = T * static_cast<double>(k) / steps;
    Eigen::VectorXd q = qa + std::clamp(s_at(t), 0.0, 1.0) * (qb - qa);
    if (k == steps) q = qb;
    out.push_back({t, q});
  }
  return out;
}

}  // namespace sweep::motion
