// sweep-bridge: the hardware bridge. Joins the domain as the robot's bridge, serves the
// BridgeExecute action of sweepd under rq/<robot>/bridge/... (streams a trajectory to the
// backend at a fixed rate through bridge::Streamer: per-joint limits, controlled stop on cancel
// or when sweepd's heartbeat stops, the latched e-stop, no non-finite number to a motor),
// publishes joint_states at 100 Hz and its status on the fleet topic. Cancel and the e-stop
// are served on threads of their own, never behind a running execution
// (docs/interfaces.md#safety). A (re)started bridge is "idle" with the robot holding still,
// or "estop" when the latched e-stop in its state directory is engaged; nothing moves unless
// sweepd asks.
#include <CLI/CLI.hpp>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include "config.h"
#include "estop_latch.h"
#include "paths.h"
#include "ros2_backend.h"
#include "sweep/robot/load.h"
#include "sweep/bridge/backend.h"
#include "sweep/bridge/limits.h"
#include "sweep/bridge/streamer.h"
#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/core/version.h"
#include "sweep/contracts/execution.h"
#include "sweep/contracts/trajectory.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/host.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/robot_io.h"
#include "systemd.h"
#include "yaml_config.h"

using namespace sweep;
using contracts::Json;

namespace {

// The typed answer to sweepd (sweep.bridge_result.v1).
contracts::BridgeResult Result(const std::string& execution, const std::string& backend, const bridge::ExecutionResult& r) {
  contracts::BridgeResult out;
  out.execution = execution;
  out.status = std::string(bridge::ToString(r.status));
  out.message = r.message;
  out.backend = backend;
  out.joints = r.joints;
  out.duration_s = r.duration_s;
  out.t_reached = r.t_reached;
  out.max_tracking_error = r.max_tracking_error;
  out.final_error = r.final_error;
  out.max_command_velocity_ratio = r.max_command_velocity_ratio;
  out.max_command_acceleration_ratio = r.max_command_acceleration_ratio;
  out.clamps = {r.clamps.position, r.clamps.velocity, r.clamps.acceleration};
  out.stop = {r.stop_tick, r.stop_stamp_ns, r.start_stamp_ns, r.ticks};
  out.loop.ticks = r.loop.ticks;
  out.loop.nominal_period_us = r.loop.nominal_period_us;
  out.loop.period_median_us = r.loop.period_median_us;
  out.loop.period_p99_us = r.loop.period_p99_us;
  out.loop.period_max_us = r.loop.period_max_us;
  out.loop.jitter_p99_us = r.loop.jitter_p99_us;
  out.loop.jitter_max_us = r.loop.jitter_max_us;
  out.loop.overruns = r.loop.overruns;
  const auto n = static_cast<std::ptrdiff_t>(r.joints.size());
  out.samples.reserve(r.samples.size());
  for (const auto& s : r.samples) out.samples.push_back({s.t, std::vector<double>(s.q.begin(), s.q.begin() + n), s.tracking_error});
  return out;
}

int Run(int argc, char** argv) {
  CLI::App app{
      "sweep-bridge: the hardware bridge between sweepd and a robot. It serves sweepd's trajectory\n"
      "executions: joint commands at --rate Hz within per-joint position, velocity and acceleration\n"
      "limits (URDF + bridge.yaml), a controlled stop on cancel or when sweepd's heartbeat stops\n"
      "(heartbeat_timeout_s), a latched emergency stop kept in --state-dir (survives restarts;\n"
      "released only by `sweepctl estop --release`), and a stop on any non-finite number.\n"
      "Backends: sim (kinematic simulator) or ros2 (a ROS 2 robot over DDS: forward position\n"
      "controller commands, cmd_vel, joint_states, odom; see docs/interfaces.md#ros2).\n"
      "A restarted bridge starts idle (or latched in e-stop), holding still.",
      "sweep-bridge"};
  daemon::BridgeConfig c;
  std::string config_file, backend, robot, log_level, state_dir, ros2_ns, keystore, enclave;
  int domain = -1;
  double time_scale = -1, rate = -1, heartbeat = -1;
  app.set_version_flag("--version", std::string(Version()));
  app.add_option("--config", config_file, "YAML config (bridge.yaml)");
  app.add_option("--robot", robot, "Robot id (default robot1)");
  app.add_option("--domain", domain, "DDS domain id (overrides SWEEP_DOMAIN and the config)");
  app.add_option("--backend", backend, "Robot backend: sim (default) | ros2")->check(CLI::IsMember({"sim", "ros2"}));
  app.add_option("--time-scale", time_scale, "Run the sim backend K times faster than real time (default 1)")
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--rate", rate, "Command rate, Hz (default 500)")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--heartbeat-timeout", heartbeat, "Stop when sweepd's heartbeat is absent this long, s (default 0.25)");
  app.add_option("--state-dir", state_dir,
                 "Where the latched e-stop is kept (default $STATE_DIRECTORY, else ~/.local/state/sweep/bridge-<robot>)");
  app.add_option("--ros2-namespace", ros2_ns, "ros2 backend: the robot's ROS namespace (topics rt/<ns>/...)");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off");
  app.add_option("--keystore", keystore,
                 "DDS Security keystore made by scripts/sweep-keys (or SWEEP_KEYSTORE); with --enclave, "
                 "only the operator's enclave may engage or release the e-stop");
  app.add_option("--enclave", enclave, "Enclave to run as (or SWEEP_ENCLAVE; default with a keystore: /sweep/<robot>/bridge)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  daemon::BlockTerminationSignals();
  std::unique_ptr<robot::RobotModel> model;
  try {
    std::vector<std::string> read_problems;
    if (!config_file.empty()) read_problems = daemon::ReadBridgeConfig(config_file, c);
    if (!robot.empty()) c.robot = robot;
    if (!backend.empty()) c.backend = backend;
    if (!log_level.empty()) c.log_level = log_level;
    if (time_scale > 0) c.time_scale = time_scale;
    if (rate > 0) c.streamer.rate_hz = rate;
    if (heartbeat >= 0) c.heartbeat_timeout_s = heartbeat;
    if (!state_dir.empty()) c.state_dir = state_dir;
    if (!ros2_ns.empty()) c.ros2.ns = ros2_ns;
    if (c.state_dir.empty()) c.state_dir = daemon::DefaultBridgeStateDir(c.robot);
    c.domain = transport::DomainFromEnv(c.domain);
    if (domain >= 0) c.domain = domain;
    auto problems = read_problems;
    const auto vp = c.Validate();
    problems.insert(problems.end(), vp.begin(), vp.end());
    const std::string urdf = c.robot_urdf.empty() ? daemon::DefaultRobotUrdf() : c.robot_urdf;
    if (urdf.empty()) {
      problems.push_back("no robot_urdf configured and no default robot installed");
    } else {
      try {
        robot::BodyDofConfig body;
        body.pivot_height_m = c.robot_body_pivot_height;
        robot::RobotLoad how;
        how.ee = c.robot_ee;
        how.planar_base = c.robot_planar_base;
        how.mount_height_m = c.robot_mount_height_m;
        if (c.robot_body_dofs) how.body = body;
        model = std::make_unique<robot::RobotModel>(robot::LoadRobot(urdf, how));
      } catch (const Error& e) {
        problems.push_back(std::string("robot model: ") + e.what());
      }
    }
    if (model) {
      auto mp = daemon::ValidateForRobot(c, *model);
      problems.insert(problems.end(), mp.begin(), mp.end());
    }
    if (!problems.empty()) {
      std::string msg = "invalid configuration:";
      for (const auto& p : problems) msg += "\n  " + p;
      SWEEP_THROW(Status::kInvalidArgument, "{}", msg);
    }
    c.streamer.limits = bridge::ResolveLimits(*model, c.limits);
    c.ros2.base_limits = c.limits.base;
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << e.what() << "\n";
    return 2;
  }
  log::Init("sweep-bridge", log::ParseLevel(c.log_level));

  std::unique_ptr<daemon::EstopLatch> latch;
  try {
    latch = std::make_unique<daemon::EstopLatch>(c.state_dir);
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << e.what() << "\n";
    return 2;
  }

  transport::ParticipantOptions po;
  po.domain = c.domain;
  po.config = c.dds_config;
  po.keystore = keystore;
  po.enclave = enclave;
  transport::UseServiceEnclave(po, c.robot, "bridge");
  std::unique_ptr<transport::Participant> participant_owner;
  try {
    participant_owner = std::make_unique<transport::Participant>(po);
  } catch (const Error& e) {
    std::cerr << "sweep-bridge: " << e.what() << "\n";
    return e.status() == Status::kInvalidArgument ? 2 : 1;
  }
  transport::Participant& participant = *participant_owner;

  std::unique_ptr<bridge::RobotBackend> backend_impl;
  if (c.backend == "sim") {
    c.sim.time_scale = c.time_scale;
    const Eigen::VectorXd mid = model->MidConfiguration();
    c.sim.initial_q.assign(mid.data(), mid.data() + mid.size());  // where sweepd plans from by default
    backend_impl = std::make_unique<bridge::SimBackend>(*model, c.sim);
  } else {
    try {
      backend_impl = std::make_unique<daemon::Ros2Backend>(participant, *model, c.ros2);
    } catch (const Error& e) {
      std::cerr << "sweep-bridge: ros2 backend: " << e.what() << "\n";
      return 2;
    }
  }

  transport::StatusPublisher status(participant, c.robot, "sweep-bridge", 3.0 * c.status_period_s + 1);
  transport::JointStatePublisher joint_states(participant, c.robot);
  transport::EstopMonitor estop_monitor(participant, c.robot);
  transport::EstopAckPublisher estop_ack(participant, c.robot);
  transport::HeartbeatMonitor heartbeats(participant, c.robot);
  estop_ack.Publish(latch->Current());  // TRANSIENT_LOCAL: anyone who looks sees the latch
  std::atomic<bool> executing{false};
  std::atomic<double> progress{-1};
  std::mutex exec_mu;
  std::string current;  // execution id in progress

  transport::HostOptions ho;
  ho.robot = c.robot;
  ho.ns = c.robot + "/bridge";
  ho.workers = 2;  // an execution, and room to refuse a second one at once
  transport::ServiceHost host(participant, ho);
  host.OnBridgeExecute([&](const transport::BridgeExecuteArgs& a, transport::CallContext& ctx) {
    if (latch->engaged())
      SWEEP_THROW(Status::kUnavailable, "emergency stop of robot '{}' is latched ({}): release it with `sweepctl estop "
                  "--release`", c.robot, latch->Describe());
    bool expected = false;
    if (!executing.compare_exchange_strong(expected, true)) {
      std::lock_guard<std::mutex> lk(exec_mu);
      SWEEP_THROW(Status::kUnavailable, "bridge of '{}' is already executing {}: a second execution is refused",
                  c.robot, current);
    }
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
    const auto traj = contracts::TrajectoryFromJson(contracts::ParseJson(a.trajectory_json, "trajectory"));
    bridge::Streamer streamer(*model, *backend_impl, c.streamer);
    bridge::StreamHooks hooks;
    hooks.cancel = ctx.stop.cancel;
    hooks.estop = &latch->flag();
    const std::string exec_id = a.execution;
    const double hb_timeout = c.heartbeat_timeout_s;
    hooks.source_alive = [&heartbeats, exec_id, hb_timeout] { return heartbeats.Age(exec_id) <= hb_timeout; };
    hooks.on_progress = [&](const bridge::Progress& p) {
      progress = p.fraction;
      transport::ProgressUpdate u;
      u.progress = p.fraction;
      u.message = fmt::format("t {:.2f} s, tracking error {:.4f}", p.t, p.tracking_error);
      ctx.Progress(u);
    };
    log::Info("execution {}: {} points over {:.1f} s on the {} backend", a.execution, traj.points.size(),
              traj.points.empty() ? 0.0 : traj.points.back().t, backend_impl->name());
    auto r = streamer.Run(traj, hooks);
    if (r.status == bridge::ExecutionStatus::kSourceLost)
      r.message = fmt::format("stopped: sweepd's heartbeat of {} absent for more than {} s (sweepd died or went "
                              "silent): controlled stop in {} ticks",
                              a.execution, c.heartbeat_timeout_s, r.ticks - r.stop_tick);
    const bool problem = r.status != bridge::ExecutionStatus::kCompleted;
    log::Write(problem ? log::Level::kWarn : log::Level::kInfo,
               fmt::format("execution {}: {} ({}); max tracking error {:.4f}, {} clamps, period p99 {:.0f} us, "
                           "jitter p99 {:.0f} us{}",
                           a.execution, bridge::ToString(r.status), r.message, r.max_tracking_error, r.clamps.total(),
                           r.loop.period_p99_us, r.loop.jitter_p99_us,
                           r.stop_stamp_ns ? fmt::format(", stop began at monotonic {} ns", r.stop_stamp_ns) : ""));
    if (r.status == bridge::ExecutionStatus::kRefused) throw Error(r.code, r.message);
    return transport::Document{a.execution, contracts::ToJson(Result(a.execution, std::string(backend_impl->name()), r)).dump()};
  });
  host.Start();

  std::atomic<bool> running{true};
  // The e-stop: commands taken every 2 ms on a thread of its own, latched on disk, acknowledged.
  // A DDS failure in these threads is logged, never allowed to end the process mid-motion.
  std::thread safety([&] {
    auto next_retry = std::chrono::steady_clock::now();
    while (running) {
      try {
        for (const auto& cmd : estop_monitor.Take()) {
          const bool was = latch->engaged();
          const auto ack = latch->Apply(cmd);
          estop_ack.Publish(ack);
          if (ack.engaged && !was) log::Warn("EMERGENCY STOP engaged by '{}': {}", cmd.source, ack.detail);
          else if (!ack.engaged && was) log::Info("emergency stop released by '{}'", cmd.source);
          else log::Info("e-stop command from '{}' ({}): {}", cmd.source, cmd.engaged ? "engage" : "release", ack.detail);
        }
        // An engage that could not be written to disk is retried every second until it is.
        if (std::chrono::steady_clock::now() >= next_retry) {
          next_retry = std::chrono::steady_clock::now() + std::chrono::seconds(1);
          if (latch->RetryPersist()) {
            log::Info("e-stop now latched on disk in {}", latch->path());
            estop_ack.Publish(latch->Current());
          }
        }
      } catch (const std::exception& e) {
        log::Error("e-stop thread: {}", e.what());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  // joint_states at joint_state_rate_hz, off the streaming loop's thread.
  std::thread io([&] {
    bridge::JointStateSample js;
    transport::JointStateInfo info;
    info.names = model->joint_names();
    const auto period = std::chrono::duration<double>(1.0 / c.joint_state_rate_hz);
    auto next = std::chrono::steady_clock::now();
    while (running) {
      try {
        if (backend_impl->Read(js)) {
          info.stamp_ns = js.stamp_ns;
          info.position.assign(js.position.begin(), js.position.begin() + js.n);
          info.velocity.assign(js.velocity.begin(), js.velocity.begin() + js.n);
          joint_states.Publish(info);
        }
        if (!executing) backend_impl->Idle();
      } catch (const std::exception& e) {
        log::Error("joint_states thread: {}", e.what());
      }
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
    }
  });

  const auto t0 = std::chrono::steady_clock::now();
  auto state_now = [&] { return latch->engaged() ? "estop" : executing ? "executing" : "idle"; };
  auto publish = [&] {
    transport::RobotStatusInfo s;
    s.state = state_now();
    s.version = std::string(Version());
    s.uptime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    s.detail = "backend=" + c.backend + " rate_hz=" + std::to_string(static_cast<int>(c.streamer.rate_hz)) +
               " estop=" + latch->Describe();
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
  log::Info("bridge for robot '{}' on domain {}: {} backend, {} joints, {:.0f} Hz, time scale {}, heartbeat timeout "
            "{} s, e-stop {} ({})",
            c.robot, c.domain, c.backend, model->num_joints(), c.streamer.rate_hz, c.time_scale,
            c.heartbeat_timeout_s, latch->Describe(), latch->path());
  auto next = std::chrono::steady_clock::now();
  const auto wd = daemon::WatchdogInterval();
  auto next_wd = next;
  for (;;) {
    if (daemon::WaitForSignal(std::chrono::milliseconds(50)) != 0) break;
    const auto now = std::chrono::steady_clock::now();
    const std::string state = state_now();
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
  safety.join();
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
