#pragma once
// Helpers shared by the motion benchmarks (motion_bench, scene_bench).
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <vector>

#include "sweep/robot/robot_model.h"

namespace sweep::bench {

using Clock = std::chrono::steady_clock;

inline double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

/// The default robot with its arm folded forward (base at the origin).
inline Eigen::VectorXd Home(const robot::RobotModel& m) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_joints());
  q.tail(6) << 0.0, 0.6, 2.2, 0.0, 1.0, 0.0;
  return q;
}

}  // namespace sweep::bench
