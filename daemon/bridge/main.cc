// sweep-bridge: the hardware bridge. Joins the domain as the robot's bridge, serves the
// BridgeExecute action of sweepd (streams a trajectory to the backend at a fixed rate through
// bridge::Streamer: limits, watchdog, e-stop, controlled stop on cancel), publishes
// joint_states at 100 Hz and its status on the fleet topic. A (re)started bridge is "idle"
// with the robot holding still; nothing moves unless sweepd sends a trajectory.
#include <CLI/CLI.hpp>

#include <atomic>
#include <iostream>
#include <mutex>
#include <thread>

#include "paths.h"
#include "sweep/bridge/backend.h"
#include "sweep/bridge/streamer.h"
#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/core/version.h"
#include "sweep/planner/trajectory.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/host.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/robot_io.h"
#include "systemd.h"
#include "yaml_config.h"

using namespace sweep;
using planner::Json;

namespace {

struct BridgeConfig {
  std::string robot = "robot1", backend = "sim", log_level = "info", dds_config, robot_urdf, robot_ee;
  int domain = 0;
  double time_scale = 1.0, status_period_s = 1.0, joint_state_rate_hz = 100;
  bridge::StreamerOptions streamer;
  bridge::SimBackendOptions sim;
};

Json ResultJson(const std::string& execution, const bridge::ExecutionResult& r) {
  Json samples = Json::array();
  const std::size_t n = r.joints.size();
  for (const auto& s : r.samples)
    samples.push_back({{"t", s.t}, {"q", std::vector<double>(s.q.begin(), s.q.begin() + static_cast<std::ptrdiff_t>(n))},
                       {"tracking_error", s.tracking_error}});
  return {{"execution", execution},
          {"status", bridge::ToString(r.status)},
          {"message", r.message},
          {"joints", r.joints},
          {"duration_s", r.duration_s},
          {"t_reached", r.t_reached},
          {"max_tracking_error", r.max_tracking_error},
          {"final_error", r.final_error},
          {"max_command_velocity_ratio", r.max_command_velocity_ratio},
          {"max_command_acceleration_ratio", r.max_command_acceleration_ratio},
          {"clamps", {{"position", r.clamps.position}, {"velocity", r.clamps.velocity}, {"acceleration", r.clamps.acceleration}}},
          {"loop", {{"ticks", r.loop.ticks}, {"nominal_period_us", r.loop.nominal_period_us},
                    {"period_median_us", r.loop.period_median_us}, {"period_p99_us", r.loop.period_p99_us},
                    {"period_max_us", r.loop.period_max_us}, {"jitter_p99_us", r.loop.jitter_p99_us},
                    {"overruns", r.loop.overruns}}},
          {"samples", samples}};
}

int Run(int argc, char** argv) {
  CLI::App app{
      "sweep-bridge: the hardware bridge between sweepd and a robot backend. It serves sweepd's\n"
      "trajectory executions (commands at --rate Hz with position, velocity and acceleration\n"
      "limits from the URDF, a watchdog, the emergency stop on rt/<robot>/estop, a controlled\n"
      "stop on cancel), publishes joint_states and its status on the fleet topic. A restarted\n"
      "bridge starts idle, holding still.",
      "sweep-bridge"};
  BridgeConfig c;
  std::string config_file;
  int domain = -1;
  double time_scale = -1, rate = -1;
  std::string backend, robot, log_level;
  app.set_version_flag("--version", std::string(Version()));
  app.add_option("--config", config_file, "YAML config (bridge.yaml)");
  app.add_option("--robot", robot, "Robot id (default robot1)");
  app.add_option("--domain", domain, "DDS domain id (overrides SWEEP_DOMAIN and the config)");
  app.add_option("--backend", backend, "Robot backend: sim (default) | dds")->check(CLI::IsMember({"sim", "dds"}));
  app.add_option("--time-scale", time_scale, "Run the sim backend K times faster than real time (default 1)")
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--rate", rate, "Command rate, Hz (default 500)")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  daemon::BlockTerminationSignals();
  try {
    if (!config_file.empty()) {
      daemon::ConfigReader r(daemon::LoadYamlFile(config_file), config_file);
      r.Read("robot", c.robot);
      r.Read("domain", c.domain);
      r.Read("dds_config", c.dds_config);
      r.Read("backend", c.backend);
      r.Read("log_level", c.log_level);
      r.Read("status_period_s", c.status_period_s);
      r.Read("rate_hz", c.streamer.rate_hz);
      r.Read("watchdog_periods", c.streamer.watchdog_periods);
      r.Read("start_tolerance_rad", c.streamer.start_tolerance);
      r.Read("time_scale", c.time_scale);
      r.Read("robot_urdf", c.robot_urdf);
      r.Read("robot_ee", c.robot_ee);
      r.Read("sim_time_constant_s", c.sim.time_constant_s);
      r.Read("sim_position_noise", c.sim.position_noise);
      r.Finish();
      if (!r.problems().empty()) {
        std::string msg = "invalid configuration:";
        for (const auto& p : r.problems()) msg += "\n  " + p;
        SWEEP_THROW(Status::kInvalidArgument, "{}", msg);
      }
    }
    if (!robot.empty()) c.robot = robot;
    if (!backend.empty()) c.backend = backend;
    if (!log_level.empty()) c.log_level = log_level;
    if (time_scale > 0) c.time_scale = time_scale;
    if (rate > 0) c.streamer.rate_hz = rate;
    c.domain = transport::DomainFromEnv(c.domain);
    if (domain >= 0) c.domain = domain;
    SWEEP_THROW_UNLESS(c.backend == "sim",
                       "backend '{}' is not built yet: only the sim backend exists (see README)", c.backend);
    const auto problems = c.streamer.Validate();
    SWEEP_THROW_UNLESS(problems.empty(), "invalid streamer settings: {}", fmt::join(problems, "; "));
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << e.what() << "\n";
    return 2;
  }
  log::Init("sweep-bridge", log::ParseLevel(c.log_level));

  const std::string urdf = c.robot_urdf.empty() ? daemon::DefaultRobotUrdf() : c.robot_urdf;
  std::unique_ptr<robot::RobotModel> model;
  try {
    SWEEP_THROW_UNLESS(!urdf.empty(), "no robot_urdf configured and no default robot installed");
    model = std::make_unique<robot::RobotModel>(planner::LoadRobot(urdf, c.robot_ee, false));
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: robot model: " << e.what() << "\n";
    return 2;
  }
  c.sim.time_scale = c.time_scale;
  const Eigen::VectorXd mid = model->MidConfiguration();
  c.sim.initial_q.assign(mid.data(), mid.data() + mid.size());  // where sweepd plans from by default
  bridge::SimBackend backend_impl(*model, c.sim);

  transport::ParticipantOptions po;
  po.domain = c.domain;
  po.config = c.dds_config;
  transport::Participant participant(po);
  transport::StatusPublisher status(participant, c.robot, "sweep-bridge", 3.0 * c.status_period_s + 1);
  transport::JointStatePublisher joint_states(participant, c.robot);
  transport::EstopMonitor estop_monitor(participant, c.robot);
  std::atomic<bool> estop{false};
  std::atomic<bool> executing{false};
  std::atomic<double> progress{-1};
  std::mutex exec_mu;
  std::string current;  // execution id in progress

  transport::HostOptions ho;
  ho.robot = c.robot;
  ho.workers = 1;
  transport::ServiceHost host(participant, ho);
  host.OnBridgeExecute([&](const transport::BridgeExecuteArgs& a, transport::CallContext& ctx) {
    if (estop.load()) SWEEP_THROW(Status::kUnavailable, "emergency stop engaged on robot '{}'", c.robot);
    bool expected = false;
    if (!executing.compare_exchange_strong(expected, true))
      SWEEP_THROW(Status::kUnavailable, "bridge of '{}' is already executing", c.robot);
    struct Done {
      std::atomic<bool>& f;
      std::atomic<double>& p;
      ~Done() {
        f = false;
        p = -1;
      }
    } done{executing, progress};
    {
      std::lock_guard<std::mutex> lk(exec_mu);
      current = a.execution;
    }
    const auto traj = planner::TrajectoryFromJson(planner::ParseJson(a.trajectory_json, "trajectory"));
    bridge::Streamer streamer(*model, backend_impl, c.streamer);
    bridge::StreamHooks hooks;
    hooks.cancel = ctx.stop.cancel;
    hooks.estop = &estop;
    const Deadline deadline = ctx.stop.deadline;
    hooks.source_alive = [deadline] { return !deadline.expired(); };
    hooks.on_progress = [&](const bridge::Progress& p) {
      progress = p.fraction;
      transport::ProgressUpdate u;
      u.progress = p.fraction;
      u.message = fmt::format("t {:.2f} s, tracking error {:.4f}", p.t, p.tracking_error);
      ctx.Progress(u);
    };
    log::Info("execution {}: {} points over {:.1f} s", a.execution, traj.points.size(),
              traj.points.empty() ? 0.0 : traj.points.back().t);
    const auto r = streamer.Run(traj, hooks);
    log::Info("execution {}: {} ({}); max tracking error {:.4f}, {} clamps, period p99 {:.0f} us", a.execution,
              bridge::ToString(r.status), r.message, r.max_tracking_error, r.clamps.total(), r.loop.period_p99_us);
    if (r.status == bridge::ExecutionStatus::kRefused) throw Error(r.code, r.message);
    return transport::Document{a.execution, ResultJson(a.execution, r).dump()};
  });
  host.Start();

  // joint_states and the e-stop flag at joint_state_rate_hz, off the streaming loop's thread.
  std::atomic<bool> running{true};
  std::thread io([&] {
    bridge::JointStateSample js;
    transport::JointStateInfo info;
    info.names = model->joint_names();
    const auto period = std::chrono::duration<double>(1.0 / c.joint_state_rate_hz);
    auto next = std::chrono::steady_clock::now();
    while (running) {
      std::string source;
      const bool e = estop_monitor.Engaged(&source);
      if (e != estop.exchange(e)) {
        if (e) log::Warn("EMERGENCY STOP engaged by '{}'", source);
        else log::Info("emergency stop released by '{}'", source);
      }
      if (backend_impl.Read(js)) {
        info.stamp_ns = js.stamp_ns;
        info.position.assign(js.position.begin(), js.position.begin() + js.n);
        info.velocity.assign(js.velocity.begin(), js.velocity.begin() + js.n);
        joint_states.Publish(info);
      }
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
  });

  const auto t0 = std::chrono::steady_clock::now();
  auto publish = [&] {
    transport::RobotStatusInfo s;
    s.state = estop ? "estop" : executing ? "executing" : "idle";
    s.version = std::string(Version());
    s.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.detail = "backend=" + c.backend + " rate_hz=" + std::to_string(static_cast<int>(c.streamer.rate_hz));
    if (executing) {
      std::lock_guard<std::mutex> lk(exec_mu);
      s.plan = current;
      s.progress = progress;
    }
    status.Publish(s);
    return s.state;
  };
  std::string last_state = publish();
  daemon::NotifyReady("bridge for " + c.robot + " (" + c.backend + ")");
  log::Info("bridge for robot '{}' on domain {}: {} backend, {} joints, {:.0f} Hz, time scale {}", c.robot, c.domain,
            c.backend, model->num_joints(), c.streamer.rate_hz, c.time_scale);
  auto next = std::chrono::steady_clock::now();
  const auto wd = daemon::WatchdogInterval();
  auto next_wd = next;
  for (;;) {
    if (daemon::WaitForSignal(std::chrono::milliseconds(50)) != 0) break;
    const auto now = std::chrono::steady_clock::now();
    const std::string state = estop ? "estop" : executing ? "executing" : "idle";
    if (now >= next || state != last_state) {
      last_state = publish();
      next = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(c.status_period_s));
    }
    if (wd.count() > 0 && now >= next_wd) {
      if (host.healthy()) daemon::NotifyWatchdog();
      next_wd = now + wd / 2;
    }
  }
  daemon::NotifyStopping();
  log::Info("stopping: a running execution is brought to a controlled stop");
  host.Stop();  // cancels the running goal: controlled stop, then the reply
  running = false;
  io.join();
  publish();
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << ToString(e.status()) << ": " << e.what() << "\n";
    return ExitCode(e.status());
  } catch (const std::exception& e) {
    std::cerr << "sweep-bridge: internal error: " << e.what() << "\n";
    return 1;
  }
}
