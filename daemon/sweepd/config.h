#pragma once
// sweepd's configuration: defaults, then the file, then conf.d/*.yaml beside it, then flags.

#include <cstdint>
#include <string>
#include <vector>

namespace sweep::daemon {

struct SweepdConfig {
  std::string robot = "robot1";         ///< this daemon's robot id (topics rq/<robot>/...)
  int domain = 0;                       ///< DDS domain id; SWEEP_DOMAIN overrides, --domain wins
  std::string dds_config;               ///< Cyclone config (file URI/XML); "" = CYCLONEDDS_URI
  std::string store_dir = "/var/lib/sweep";  ///< SQLite store and blobs
  int workers = 4;                      ///< request handler threads
  std::string log_level = "info";
  double status_period_s = 1.0;         ///< robot_status publication period
  double liveliness_lease_s = 3.0;      ///< robot_status liveliness lease
  double upload_idle_timeout_s = 60.0;  ///< discard an upload with no chunk for this long
  std::uint64_t max_upload_mb = 4096;   ///< largest accepted scan bundle
  std::uint64_t max_upload_file_mb = 64;  ///< largest file inside a scan bundle
  int max_uploads_per_client = 4;         ///< uploads one client may have in progress at once
  // Retention (sweepctl store): the oldest items nothing keeps go when a bound is exceeded.
  std::uint64_t retention_max_mb = 20480;  ///< all stored items together (0: no bound)
  std::uint64_t retention_max_scans = 0, retention_max_scenes = 0, retention_max_surfaces = 0,
                retention_max_plans = 0, retention_max_trajectories = 0, retention_max_executions = 0;
  double retention_min_age_s = 600;   ///< younger items are never removed
  double retention_period_s = 300;    ///< automatic collection every this often (0: only on request)
  int reply_cache = 512;                ///< answered requests kept per service for retries
  double mission_time_limit_s = 10.0;   ///< default for mission requests that give none
  std::string robot_urdf;               ///< whole-body model; "" = the default robot
  std::string robot_ee;                 ///< end-effector link of robot_urdf; "" = the model's default (probe_tip)
  bool robot_body_dofs = false;         ///< a legged base that moves its body (base_z, pitch, roll); the bridge must agree
  double robot_body_pivot_height = 0.5; ///< the body's pivot (trunk centre) above the floor, m
  bool robot_planar_base = false;       ///< add base_x, base_y, base_yaw to a fixed-base arm URDF (sweep-bridge must agree)
  double robot_mount_height_m = 0.0;    ///< with robot_planar_base: the arm's root this high above the floor, m
  /// Coverage paths keep this high above the floor z = 0 on steep surfaces (the tool's radius;
  /// planner::CoverageOptions::floor_clearance), stored with each plan; 0: off.
  double coverage_floor_clearance_m = 0.0;
  /// Base moves of trajectories planned in SE(2) on the floor with the arm carried, the legs'
  /// footprints checked (planner::TrajectoryOptions::base_planner); false: in the joint space.
  bool trajectory_base_planner = true;

  /// Every problem at once, one line each; empty when valid.
  std::vector<std::string> Validate() const;
};

/// Loads `file` (may be empty: defaults only) and its conf.d drop-ins over the defaults.
/// Collects all problems of all files; throws sweep::Error listing them.
SweepdConfig LoadSweepdConfig(const std::string& file);

/// The effective configuration as YAML, for the start-up log.
std::string ToYaml(const SweepdConfig& c);

}  // namespace sweep::daemon
