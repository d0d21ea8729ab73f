// sweep-bridge: the hardware bridge. Joins the domain as the robot's bridge and publishes its
// status on the fleet topic. Trajectory streaming (issue 7) is not built yet: the bridge
// reports state "stopped" and accepts no trajectories.
#include <CLI/CLI.hpp>

#include <iostream>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/core/version.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/participant.h"
#include "systemd.h"
#include "yaml_config.h"

using namespace sweep;

namespace {
int Run(int argc, char** argv) {
  CLI::App app{
      "sweep-bridge: the hardware bridge between sweepd and a robot backend. It joins the\n"
      "domain as --robot's bridge and publishes its status on the fleet topic. A restarted\n"
      "bridge always starts in the stopped state.",
      "sweep-bridge"};
  std::string config_file, robot = "robot1", backend = "sim", log_level = "info";
  int domain = -1;
  double time_scale = 1.0, status_period_s = 1.0;
  app.set_version_flag("--version", std::string(Version()));
  app.add_option("--config", config_file, "YAML config (bridge.yaml)");
  app.add_option("--robot", robot, "Robot id")->capture_default_str();
  app.add_option("--domain", domain, "DDS domain id (overrides SWEEP_DOMAIN and the config)");
  app.add_option("--backend", backend, "Robot backend: sim|dds")->capture_default_str()
      ->check(CLI::IsMember({"sim", "dds"}));
  app.add_option("--time-scale", time_scale, "Run the sim backend K times faster than real time")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  daemon::BlockTerminationSignals();
  int cfg_domain = 0;
  std::string dds_config;
  try {
    if (!config_file.empty()) {
      daemon::ConfigReader r(daemon::LoadYamlFile(config_file), config_file);
      std::string cfg_robot = robot, cfg_backend = backend;
      double rate_hz = 500, watchdog_periods = 3, start_tolerance_rad = 0.05;
      r.Read("robot", cfg_robot);
      r.Read("domain", cfg_domain);
      r.Read("dds_config", dds_config);
      r.Read("backend", cfg_backend);
      r.Read("log_level", log_level);
      r.Read("status_period_s", status_period_s);
      r.Read("rate_hz", rate_hz);
      r.Read("watchdog_periods", watchdog_periods);
      r.Read("start_tolerance_rad", start_tolerance_rad);
      r.Finish();
      if (!r.problems().empty()) {
        std::string msg = "invalid configuration:";
        for (const auto& p : r.problems()) msg += "\n  " + p;
        SWEEP_THROW(Status::kInvalidArgument, "{}", msg);
      }
    }
    cfg_domain = transport::DomainFromEnv(cfg_domain);
    if (domain >= 0) cfg_domain = domain;
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << e.what() << "\n";
    return 2;
  }
  log::Init("sweep-bridge", log::ParseLevel(log_level));
  transport::ParticipantOptions po;
  po.domain = cfg_domain;
  po.config = dds_config;
  transport::Participant participant(po);
  transport::StatusPublisher status(participant, robot, "sweep-bridge", 3.0 * status_period_s + 1);
  const auto t0 = std::chrono::steady_clock::now();
  auto publish = [&](const std::string& state) {
    transport::RobotStatusInfo s;
    s.state = state;
    s.version = std::string(Version());
    s.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.detail = "backend=" + backend;
    status.Publish(s);
  };
  publish("stopped");
  daemon::NotifyReady("bridge for " + robot + " (" + backend + ")");
  log::Info("bridge for robot '{}' on domain {} with backend {}", robot, cfg_domain, backend);
  auto next = std::chrono::steady_clock::now();
  const auto wd = daemon::WatchdogInterval();
  auto next_wd = next;
  for (;;) {
    if (daemon::WaitForSignal(std::chrono::milliseconds(100)) != 0) break;
    const auto now = std::chrono::steady_clock::now();
    if (now >= next) {
      publish("stopped");
      next = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(status_period_s));
    }
    if (wd.count() > 0 && now >= next_wd) {
      daemon::NotifyWatchdog();
      next_wd = now + wd / 2;
    }
  }
  daemon::NotifyStopping();
  publish("stopped");
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << ToString(e.status()) << ": " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "sweep-bridge: internal error: " << e.what() << "\n";
    return 1;
  }
}
