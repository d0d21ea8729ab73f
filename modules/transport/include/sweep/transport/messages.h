#pragma once
// Domain types of the service-level messages that belong to no algorithm module.

#include <cstdint>
#include <string>
#include <vector>

namespace sweep::transport {

/// `sweepctl status`.
struct StatusInfo {
  std::string robot, state, version;
  double uptime_s = 0;
  std::uint32_t scans = 0, scenes = 0, surfaces = 0, plans = 0, trajectories = 0, executions = 0;
  std::uint32_t workers = 0;
  std::uint64_t requests_served = 0;
  std::uint32_t uploads_in_progress = 0;
  std::string store_path;
};

/// One stored plan in `sweepctl plans`.
struct PlanSummary {
  std::string plan, created;
  std::uint32_t surfaces = 0;
  double cost = 0;
  std::string status;
};

/// The fleet topic (one per robot and component).
struct RobotStatusInfo {
  std::string robot, component, state, version, plan, detail;
  double uptime_s = 0;
  double progress = -1;
  std::int64_t stamp_ns = 0;
  bool alive = true;  ///< false once the liveliness lease of its writer expired
};

/// Progress of a long job (action feedback).
struct ProgressUpdate {
  double progress = -1;  ///< 0..1, < 0 unknown
  double elapsed_s = 0;
  double incumbent = 0, lower_bound = 0, gap = 0;
  std::string message;
};

}  // namespace sweep::transport
