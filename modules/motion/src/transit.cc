#include "sweep/motion/transit.h"

#include <fmt/format.h>

#include <cmath>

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
  // Quintic s(u) = 10u^3 - 15u^4 + 6u^5 peaks at ds/du = 15/8.
  double T = 0;
  for (int j = 0; j < n; ++j)
    T = std::max(T, 1.875 * std::abs(qb[j] - qa[j]) / (config.speed_fraction * model.joint(j).velocity));
  std::vector<std::pair<double, Eigen::VectorXd>> out;
  if (T == 0) return out;
  T = std::max(T, config.min_duration_s);
  const int steps = std::max(2, static_cast<int>(std::ceil(T / config.sample_dt_s)));
  for (int s = 1; s <= steps; ++s) {
    const double u = static_cast<double>(s) / steps;
    const double w = u * u * u * (10 - 15 * u + 6 * u * u);
    Eigen::VectorXd q = qa + w * (qb - qa);
    if (s == steps) q = qb;
    out.push_back({T * u, q});
  }
  return out;
}

}  // namespace sweep::motion
