// sweepd: the sweep planning daemon, one per robot, serving its requests over DDS.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <memory>

#include "config.h"
#include "daemon.h"
#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/core/version.h"
#include "sweep/store/store.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/host.h"
#include "sweep/transport/participant.h"
#include "systemd.h"

using namespace sweep;

namespace {

int Run(int argc, char** argv) {
  CLI::App app{
      "sweepd: the sweep planning daemon. Serves scan upload, surface selection, coverage,\n"
      "mission planning and whole-body trajectories for one robot over DDS (topics\n"
      "rq/<robot>/<Service>Request, rr/<robot>/<Service>Reply), stores what it makes under\n"
      "store_dir, and publishes its status on the fleet topic. Under systemd it notifies\n"
      "READY, pings the watchdog while healthy, and drains on SIGTERM.",
      "sweepd"};
  std::string config_file;
  std::string robot, store_dir, log_level, keystore, enclave;
  int domain = -1, workers = 0;
  bool check_only = false;
  app.set_version_flag("--version", std::string(Version()));
  app.add_option("--config", config_file, "YAML config (drop-ins: conf.d/*.yaml beside it)");
  app.add_option("--robot", robot, "Robot id (overrides the config)");
  app.add_option("--domain", domain, "DDS domain id (overrides SWEEP_DOMAIN and the config)");
  app.add_option("--store", store_dir, "Store directory (overrides the config)");
  app.add_option("--workers", workers, "Request handler threads (overrides the config)");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off");
  app.add_option("--keystore", keystore,
                 "DDS Security keystore made by scripts/sweep-keys (or SWEEP_KEYSTORE); with --enclave, "
                 "only participants with an identity from its CA see or command this daemon");
  app.add_option("--enclave", enclave, "Enclave to run as (or SWEEP_ENCLAVE; default with a keystore: /sweep/<robot>/sweepd)");
  app.add_flag("--check-config", check_only, "Validate the configuration, print it, and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  // Before any thread exists, so that DDS's threads never take SIGTERM.
  daemon::BlockTerminationSignals();

  daemon::SweepdConfig cfg;
  try {
    cfg = daemon::LoadSweepdConfig(config_file);
    cfg.domain = transport::DomainFromEnv(cfg.domain);
    if (domain >= 0) cfg.domain = domain;
    if (!robot.empty()) cfg.robot = robot;
    if (!store_dir.empty()) cfg.store_dir = store_dir;
    if (workers > 0) cfg.workers = workers;
    if (!log_level.empty()) cfg.log_level = log_level;
    const auto problems = cfg.Validate();
    if (!problems.empty()) {
      std::string msg = "invalid configuration:";
      for (const auto& p : problems) msg += "\n  " + p;
      SWEEP_THROW(Status::kInvalidArgument, "{}", msg);
    }
  } catch (const Error& e) {
    std::cerr << "sweepd: " << e.what() << "\n";
    return 2;
  }
  log::Init("sweepd", log::ParseLevel(cfg.log_level));
  if (check_only) {
    std::cout << daemon::ToYaml(cfg) << "\n";
    return 0;
  }
  log::Info("sweepd {} starting: {}", Version(), daemon::ToYaml(cfg));

  std::unique_ptr<store::Store> store;
  try {
    store = std::make_unique<store::Store>(cfg.store_dir);
  } catch (const Error& e) {
    log::Error("{}", e.what());
    return 1;
  }

  daemon::Daemon d;
  d.config = cfg;
  d.store = store.get();

  transport::ParticipantOptions po;
  po.domain = cfg.domain;
  po.config = cfg.dds_config;
  po.keystore = keystore;
  po.enclave = enclave;
  transport::UseServiceEnclave(po, cfg.robot, "sweepd");
  std::unique_ptr<transport::Participant> participant;
  try {
    participant = std::make_unique<transport::Participant>(po);
  } catch (const Error& e) {
    log::Error("{}", e.what());
    std::cerr << "sweepd: " << e.what() << "\n";
    return e.status() == Status::kInvalidArgument ? 2 : 1;
  }

  d.participant = participant.get();
  // One long-lived heartbeat writer: the bridge matches it at start-up, so the first beat of
  // an execution is never lost to discovery (docs/interfaces.md#safety).
  transport::HeartbeatPublisher heartbeat(*participant, cfg.robot);
  d.heartbeat = &heartbeat;
  transport::HostOptions ho;
  ho.robot = cfg.robot;
  ho.workers = cfg.workers;
  ho.reply_cache = static_cast<std::size_t>(cfg.reply_cache);
  ho.spool_dir = cfg.store_dir + "/spool";
  ho.upload_idle_timeout_s = cfg.upload_idle_timeout_s;
  ho.max_upload_bytes = cfg.max_upload_mb << 20;
  ho.max_uploads_per_client = cfg.max_uploads_per_client;
  transport::ServiceHost host(*participant, ho);
  for (auto& r : daemon::HandlerRegistry()) r(d, host);
  host.Start();

  transport::StatusPublisher status(*participant, cfg.robot, "sweepd", cfg.liveliness_lease_s);
  auto publish = [&](const std::string& state) {
    transport::RobotStatusInfo s;
    s.state = state;
    s.version = std::string(Version());
    s.uptime_s = d.uptime_s();
    {
      std::lock_guard<std::mutex> lk(d.job_mu);
      s.plan = d.job_name;
      s.progress = d.job_progress;
    }
    status.Publish(s);
  };
  publish(d.state());
  daemon::NotifyReady(fmt::format("serving robot {} on domain {}", cfg.robot, cfg.domain));
  log::Info("ready: robot '{}' on domain {}, store {}", cfg.robot, cfg.domain, cfg.store_dir);

  const auto wd = daemon::WatchdogInterval();
  auto next_status = std::chrono::steady_clock::now();
  auto next_wd = std::chrono::steady_clock::now();
  auto next_gc = std::chrono::steady_clock::now();
  std::string last_state = d.state();
  std::string last_job;
  for (;;) {
    const int sig = daemon::WaitForSignal(std::chrono::milliseconds(100));
    if (sig != 0) {
      log::Info("signal {}: draining", sig);
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    std::string job;
    {
      std::lock_guard<std::mutex> lk(d.job_mu);
      job = d.job_name;
    }
    const std::string st = d.state();
    if (now >= next_status || st != last_state || job != last_job) {
      publish(st);
      last_state = st;
      last_job = job;
      next_status = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(cfg.status_period_s));
    }
    if (cfg.retention_period_s > 0 && now >= next_gc) {
      try {
        (void)daemon::CollectStore(d, false);
      } catch (const std::exception& e) {
        log::Warn("store: retention failed: {}", e.what());
      }
      next_gc = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(cfg.retention_period_s));
    }
    if (wd.count() > 0 && now >= next_wd) {
      if (host.healthy()) {
        daemon::NotifyWatchdog();
      } else {
        log::Warn("workers unhealthy: withholding the watchdog ping");
      }
      next_wd = now + wd / 2;
    }
  }
  daemon::NotifyStopping();
  publish("stopping");
  host.Stop();
  publish("stopped");
  log::Info("stopped cleanly after {} requests", host.requests_served());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const Error& e) {
    std::cerr << "sweepd: " << ToString(e.status()) << ": " << e.what() << "\n";
    return ExitCode(e.status()) == 0 ? 1 : ExitCode(e.status());
  } catch (const std::exception& e) {
    std::cerr << "sweepd: internal error: " << e.what() << "\n";
    return 1;
  }
}
