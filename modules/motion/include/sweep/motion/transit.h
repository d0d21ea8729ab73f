#pragma once
// Transfers between configurations (between surfaces, or around a base re-placement):
// straight lines in joint space with a quintic time scaling (zero velocity and acceleration at
// both ends), slow enough for every joint's velocity limit.

#include <utility>
#include <vector>

#include "sweep/robot/robot_model.h"

namespace sweep::motion {

struct TransitConfig {
  double speed_fraction = 0.9;   ///< peak joint speed as a fraction of its limit
  double sample_dt_s = 0.1;      ///< spacing of the returned points (s)
  double min_duration_s = 0.2;   ///< shortest transfer (s)
  std::vector<std::string> Validate() const;
};

/// Points (time after qa in s, configuration) from qa to qb, qa excluded and qb last. Speeds
/// between consecutive points stay within speed_fraction of the limits. Empty when qa == qb.
std::vector<std::pair<double, Eigen::VectorXd>> JointTransit(const robot::RobotModel& model,
                                                              const Eigen::VectorXd& qa,
                                                              const Eigen::VectorXd& qb,
                                                              const TransitConfig& config = {});

}  // namespace sweep::motion
