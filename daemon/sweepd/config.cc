#include "config.h"

#include <sstream>

#include "sweep/core/check.h"
#include "sweep/core/ids.h"
#include "yaml_config.h"

namespace sweep::daemon {

namespace {
void Apply(const YAML::Node& n, const std::string& where, SweepdConfig& c,
           std::vector<std::string>& problems) {
  ConfigReader r(n, where);
  r.Read("robot", c.robot);
  r.Read("domain", c.domain);
  r.Read("dds_config", c.dds_config);
  r.Read("store_dir", c.store_dir);
  r.Read("workers", c.workers);
  r.Read("log_level", c.log_level);
  r.Read("status_period_s", c.status_period_s);
  r.Read("liveliness_lease_s", c.liveliness_lease_s);
  r.Read("upload_idle_timeout_s", c.upload_idle_timeout_s);
  r.Read("max_upload_mb", c.max_upload_mb);
  r.Read("max_upload_file_mb", c.max_upload_file_mb);
  r.Read("max_uploads_per_client", c.max_uploads_per_client);
  r.Read("retention_max_mb", c.retention_max_mb);
  r.Read("retention_max_scans", c.retention_max_scans);
  r.Read("retention_max_scenes", c.retention_max_scenes);
  r.Read("retention_max_surfaces", c.retention_max_surfaces);
  r.Read("retention_max_plans", c.retention_max_plans);
  r.Read("retention_max_trajectories", c.retention_max_trajectories);
  r.Read("retention_max_executions", c.retention_max_executions);
  r.Read("retention_min_age_s", c.retention_min_age_s);
  r.Read("retention_period_s", c.retention_period_s);
  r.Read("reply_cache", c.reply_cache);
  r.Read("mission_time_limit_s", c.mission_time_limit_s);
  r.Read("robot_urdf", c.robot_urdf);
  r.Read("robot_ee", c.robot_ee);
  r.Read("robot_body_dofs", c.robot_body_dofs);
  r.Read("robot_body_pivot_height", c.robot_body_pivot_height);
  r.Read("coverage_floor_clearance_m", c.coverage_floor_clearance_m);
  r.Read("robot_planar_base", c.robot_planar_base);
  r.Read("robot_mount_height_m", c.robot_mount_height_m);
  r.Read("trajectory_base_planner", c.trajectory_base_planner);
  r.Finish();
  for (auto& p : r.problems()) problems.push_back(std::move(p));
}
}  // namespace

std::vector<std::string> SweepdConfig::Validate() const {
  std::vector<std::string> p;
  if (!IsValidId(robot)) p.push_back("robot must be 1..64 of [A-Za-z0-9_.-], got '" + robot + "'");
  if (domain < 0 || domain > 230) p.push_back("domain must be in [0, 230], got " + std::to_string(domain));
  if (store_dir.empty()) p.push_back("store_dir must not be empty");
  if (workers < 1 || workers > 256) p.push_back("workers must be in [1, 256], got " + std::to_string(workers));
  if (log_level != "trace" && log_level != "debug" && log_level != "info" && log_level != "warn" &&
      log_level != "error" && log_level != "off")
    p.push_back("log_level must be trace|debug|info|warn|error|off, got '" + log_level + "'");
  if (!(status_period_s >= 0.05 && status_period_s <= 60))
    p.push_back("status_period_s must be in [0.05, 60], got " + std::to_string(status_period_s));
  if (!(liveliness_lease_s > status_period_s))
    p.push_back("liveliness_lease_s must exceed status_period_s, got " + std::to_string(liveliness_lease_s));
  if (!(upload_idle_timeout_s >= 1)) p.push_back("upload_idle_timeout_s must be >= 1, got " + std::to_string(upload_idle_timeout_s));
  if (max_upload_mb < 1 || max_upload_mb > (1u << 20)) p.push_back("max_upload_mb must be in [1, 1048576], got " + std::to_string(max_upload_mb));
  if (!(retention_min_age_s >= 0)) p.push_back("retention_min_age_s must be >= 0, got " + std::to_string(retention_min_age_s));
  if (!(retention_period_s >= 0)) p.push_back("retention_period_s must be >= 0, got " + std::to_string(retention_period_s));
  if (max_uploads_per_client < 1 || max_uploads_per_client > 1024)
    p.push_back("max_uploads_per_client must be in [1, 1024], got " + std::to_string(max_uploads_per_client));
  if (max_upload_file_mb < 1 || max_upload_file_mb > max_upload_mb)
    p.push_back("max_upload_file_mb must be in [1, max_upload_mb], got " + std::to_string(max_upload_file_mb));
  if (reply_cache < 16) p.push_back("reply_cache must be >= 16, got " + std::to_string(reply_cache));
  if (!(mission_time_limit_s > 0)) p.push_back("mission_time_limit_s must be > 0, got " + std::to_string(mission_time_limit_s));
  if (!(robot_mount_height_m >= 0 && robot_mount_height_m <= 3))
    p.push_back("robot_mount_height_m must be in [0, 3] m, got " + std::to_string(robot_mount_height_m));
  if (robot_mount_height_m > 0 && !robot_planar_base)
    p.push_back("robot_mount_height_m needs robot_planar_base: true");
  if (!(coverage_floor_clearance_m >= 0 && coverage_floor_clearance_m <= 1))
    p.push_back("coverage_floor_clearance_m must be in [0, 1] m, got " + std::to_string(coverage_floor_clearance_m));
  return p;
}

SweepdConfig LoadSweepdConfig(const std::string& file) {
  SweepdConfig c;
  std::vector<std::string> problems;
  if (!file.empty()) {
    try {
      Apply(LoadYamlFile(file), file, c, problems);
      for (const auto& d : DropIns(file)) Apply(LoadYamlFile(d), d, c, problems);
    } catch (const Error& e) {
      problems.push_back(e.what());
    }
  }
  for (auto& p : c.Validate()) problems.push_back(std::move(p));
  if (!problems.empty()) {
    std::string msg = fmt::format("invalid configuration ({} problem{}):", problems.size(),
                                  problems.size() == 1 ? "" : "s");
    for (const auto& p : problems) msg += "\n  " + p;
    SWEEP_THROW(Status::kInvalidArgument, "{}", msg);
  }
  return c;
}

std::string ToYaml(const SweepdConfig& c) {
  YAML::Emitter e;
  e << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "robot" << YAML::Value << c.robot;
  e << YAML::Key << "domain" << YAML::Value << c.domain;
  e << YAML::Key << "dds_config" << YAML::Value << c.dds_config;
  e << YAML::Key << "store_dir" << YAML::Value << c.store_dir;
  e << YAML::Key << "workers" << YAML::Value << c.workers;
  e << YAML::Key << "log_level" << YAML::Value << c.log_level;
  e << YAML::Key << "status_period_s" << YAML::Value << c.status_period_s;
  e << YAML::Key << "liveliness_lease_s" << YAML::Value << c.liveliness_lease_s;
  e << YAML::Key << "upload_idle_timeout_s" << YAML::Value << c.upload_idle_timeout_s;
  e << YAML::Key << "max_upload_mb" << YAML::Value << c.max_upload_mb;
  e << YAML::Key << "max_upload_file_mb" << YAML::Value << c.max_upload_file_mb;
  e << YAML::Key << "max_uploads_per_client" << YAML::Value << c.max_uploads_per_client;
  e << YAML::Key << "retention_max_mb" << YAML::Value << c.retention_max_mb;
  e << YAML::Key << "retention_max_scans" << YAML::Value << c.retention_max_scans;
  e << YAML::Key << "retention_max_scenes" << YAML::Value << c.retention_max_scenes;
  e << YAML::Key << "retention_max_surfaces" << YAML::Value << c.retention_max_surfaces;
  e << YAML::Key << "retention_max_plans" << YAML::Value << c.retention_max_plans;
  e << YAML::Key << "retention_max_trajectories" << YAML::Value << c.retention_max_trajectories;
  e << YAML::Key << "retention_max_executions" << YAML::Value << c.retention_max_executions;
  e << YAML::Key << "retention_min_age_s" << YAML::Value << c.retention_min_age_s;
  e << YAML::Key << "retention_period_s" << YAML::Value << c.retention_period_s;
  e << YAML::Key << "reply_cache" << YAML::Value << c.reply_cache;
  e << YAML::Key << "mission_time_limit_s" << YAML::Value << c.mission_time_limit_s;
  e << YAML::Key << "robot_urdf" << YAML::Value << c.robot_urdf;
  e << YAML::Key << "robot_ee" << YAML::Value << c.robot_ee;
  e << YAML::Key << "robot_body_dofs" << YAML::Value << c.robot_body_dofs;
  e << YAML::Key << "robot_body_pivot_height" << YAML::Value << c.robot_body_pivot_height;
  e << YAML::Key << "coverage_floor_clearance_m" << YAML::Value << c.coverage_floor_clearance_m;
  e << YAML::Key << "robot_planar_base" << YAML::Value << c.robot_planar_base;
  e << YAML::Key << "robot_mount_height_m" << YAML::Value << c.robot_mount_height_m;
  e << YAML::Key << "trajectory_base_planner" << YAML::Value << c.trajectory_base_planner;
  e << YAML::EndMap;
  return e.c_str();
}

}  // namespace sweep::daemon
