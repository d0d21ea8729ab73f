// Bridge benchmark: period jitter of the streaming loop at 500 Hz and 1 kHz on the simulator
// backend (the default robot, a 5 s whole-body move), and the loop's compute cost per tick,
// beside the anchor of docs/design.md#figures: ros2_control's joint trajectory controller runs
// 500 Hz-1 kHz (ROS 2 is not installed here, so the anchor is its documented rate, not a
// measured figure). Then the stop latencies of docs/interfaces.md#safety end to end, through the
// real processes on
// loopback (sweepd, sweep-bridge with the sim and the ros2 backend, sweepctl, sweep-fake-robot):
// Ctrl-C -> start of the controlled stop, SIGKILL of sweepd -> heartbeat stop, the robot's
// state going silent -> stop (ros2), and the ros2 backend's loop jitter. Goals: cancel <= 50 ms,
// heartbeat <= 0.25 s + 3 periods, silent state <= 0.1 s + 3 periods (state_timeout_s).
// Usage: bridge_bench [OUT.json] [SECONDS] [TRIALS]   (TRIALS 0 skips the end-to-end part)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <algorithm>
#include <filesystem>
#include <functional>
#include <sstream>
#include <thread>

#include "../tests/daemon_harness.h"

#include "sweep/bridge/backend.h"
#include "sweep/bridge/streamer.h"
#include "sweep/motion/trajectory.h"
#include "sweep/robot/robot_model.h"

namespace {

namespace bridge = sweep::bridge;
namespace motion = sweep::motion;
namespace robot = sweep::robot;

/// Out and back: minimum-jerk moves of every joint, `seconds` in all.
motion::Trajectory OutAndBack(const robot::RobotModel& m, double seconds) {
  motion::Trajectory t;
  t.robot = m.name();
  t.joints = m.joint_names();
  const int n = m.num_joints();
  std::vector<double> goal(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    const auto& j = m.joint(i);
    // A move whose min-jerk peak speed (1.875 x amplitude / half time) stays at 60 % of the limit.
    goal[static_cast<std::size_t>(i)] = std::min(0.6 * j.velocity * (seconds / 2) / 1.875, 0.8);
  }
  const int steps = static_cast<int>(std::lround(seconds * 50));
  for (int k = 0; k <= steps; ++k) {
    const double u = static_cast<double>(k) / steps;
    const double s = u < 0.5 ? 2 * u : 2 - 2 * u;
    const double b = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
    motion::TrajectoryPoint p;
    p.t = seconds * u;
    for (int i = 0; i < n; ++i) p.q.push_back(b * goal[static_cast<std::size_t>(i)]);
    t.points.push_back(std::move(p));
  }
  return t;
}

namespace t = sweep::testing;
using nlohmann::json;

using t::CountOf;
using t::MonoNs;
using t::ReadAll;
using t::WaitFor;
struct Stats {
  std::vector<double> v;
  double median() const {
    if (v.empty()) return NAN;
    auto c = v;
    std::sort(c.begin(), c.end());
    return c[c.size() / 2];
  }
  double max() const { return v.empty() ? NAN : *std::max_element(v.begin(), v.end()); }
};

/// One backend's stop latencies through real processes.
json EndToEnd(const std::string& backend, int trials, const robot::RobotModel& model) {
  std::fflush(stdout);  // children must not inherit (and print again) what is buffered
  t::UseLoopback();
  const std::string dir = t::TempDir("bridge_bench_" + backend);
  const int domain = 230 - (backend == "ros2");
  const std::string D = std::to_string(domain);
  t::Process sweepd, bridge, robot, ctl;
  auto start_sweepd = [&] { sweepd.Start(t::Bin("sweepd"), {"--domain", D, "--store", dir + "/store"}, {}, dir + "/sweepd.log"); };
  start_sweepd();
  if (backend == "ros2") {
    std::vector<std::string> a = {"--domain", D, "--joints"};
    for (const auto& n : model.joint_names())
      if (n.rfind("base_", 0) != 0) a.push_back(n);
    robot.Start(t::Bin("sweep-fake-robot"), a, {}, dir + "/robot.err");
  }
  bridge.Start(t::Bin("sweep-bridge"), {"--domain", D, "--backend", backend, "--state-dir", dir + "/state"}, {},
               dir + "/bridge.log");
  WaitFor([&] { return ReadAll(dir + "/bridge.log").find("bridge for robot") != std::string::npos; }, 20);
  auto ctl_json = [&](const std::string& args) {
    std::string out;
    t::RunCommand(t::Bin("sweepctl") + " --domain " + D + " --timeout 60 --json " + args + " 2>>" + dir + "/ctl.err", &out);
    try {
      return json::parse(out);
    } catch (...) {
      return json();
    }
  };
  std::ofstream(dir + "/panel.json") << t::WallPanelMission();
  const std::string plan = ctl_json("mission " + dir + "/panel.json").value("plan", "");
  // Starts an execution of a fresh trajectory and returns once the bridge streams it.
  auto start = [&](const std::string& tag) {
    const std::string traj = ctl_json("trajectory --plan " + plan).value("trajectory", "");
    const std::size_t before = CountOf(ReadAll(dir + "/bridge.log"), " points over ");
    ctl.Start(t::Bin("sweepctl"), {"--domain", D, "--timeout", "120", "--json", "execute", "--trajectory", traj}, {},
              dir + "/" + tag + ".err", dir + "/" + tag + ".json");
    return WaitFor([&] { return CountOf(ReadAll(dir + "/bridge.log"), " points over ") > before; }, 30);
  };
  auto result = [&](const std::string& tag) {
    ctl.Wait(30);
    try {
      return json::parse(ReadAll(dir + "/" + tag + ".json"));
    } catch (...) {
      return json();
    }
  };
  Stats cancel, cancel_rest, heartbeat, silent, period_p99, jitter_p99;
  for (int k = 0; k < trials; ++k) {  // Ctrl-C
    const std::string tag = "cancel" + std::to_string(k);
    if (!start(tag)) continue;
    std::this_thread::sleep_for(std::chrono::milliseconds(k == 0 ? 5000 : 1000));
    const std::int64_t t0 = MonoNs();
    ::kill(ctl.pid(), SIGINT);
    const json r = result(tag);
    if (!r.contains("stop")) continue;
    cancel.v.push_back((r["stop"]["stamp_ns"].get<std::int64_t>() - t0) * 1e-6);
    cancel_rest.v.push_back((r["stop"]["ticks"].get<double>() - r["stop"]["tick"].get<double>()) / 500.0 * 1e3);
    period_p99.v.push_back(r["loop"]["period_p99_us"]);
    jitter_p99.v.push_back(r["loop"]["jitter_p99_us"]);
  }
  for (int k = 0; k < std::max(1, trials / 2); ++k) {  // SIGKILL of sweepd
    const std::string tag = "kill" + std::to_string(k);
    if (!start(tag)) continue;
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    const std::size_t before = CountOf(ReadAll(dir + "/bridge.log"), "heartbeat of");
    const std::int64_t t0 = MonoNs();
    sweepd.Kill();
    WaitFor([&] { return CountOf(ReadAll(dir + "/bridge.log"), "heartbeat of") > before; }, 5);
    const std::string log = ReadAll(dir + "/bridge.log");
    const auto at = log.rfind("stop began at monotonic ");
    if (at != std::string::npos) heartbeat.v.push_back((std::stoll(log.substr(at + 24)) - t0) * 1e-6);
    ctl.Kill();
    start_sweepd();
  }
  if (backend == "ros2") {
    for (int k = 0; k < std::max(1, trials / 2); ++k) {  // the robot goes silent
      const std::string tag = "silent" + std::to_string(k);
      if (!start(tag)) continue;
      std::this_thread::sleep_for(std::chrono::milliseconds(1000));
      const std::int64_t t0 = MonoNs();
      ::kill(robot.pid(), SIGUSR1);
      const json r = result(tag);
      ::kill(robot.pid(), SIGUSR1);  // speaks again
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      if (r.contains("stop")) silent.v.push_back((r["stop"]["stamp_ns"].get<std::int64_t>() - t0) * 1e-6);
    }
  }
  ctl.Kill();
  bridge.Signal(SIGTERM, 10);
  sweepd.Signal(SIGTERM, 10);
  robot.Signal(SIGTERM, 5);
  auto row = [](const char* what, const Stats& s, const char* goal) {
    std::printf("  %-34s n=%-3zu median %8.1f ms   max %8.1f ms   goal %s\n", what, s.v.size(), s.median(), s.max(), goal);
  };
  std::printf("\n%s backend, end to end through sweepd + sweep-bridge%s + sweepctl on loopback:\n", backend.c_str(),
              backend == "ros2" ? " + sweep-fake-robot" : "");
  row("Ctrl-C -> controlled stop begins", cancel, "<= 50 ms");
  row("  ... robot at rest after", cancel_rest, "< 1 s (braking bound)");
  row("SIGKILL sweepd -> stop begins", heartbeat, "<= 250 ms + 3 periods");
  if (backend == "ros2") row("robot state silent -> stop", silent, "<= 100 ms + 3 periods");
  std::printf("  loop period p99 %.0f us, jitter p99 %.0f us (median over the runs; nominal 2000 us)\n",
              period_p99.median(), jitter_p99.median());
  json j = {{"backend", backend},
            {"cancel_ms", cancel.v},
            {"cancel_to_rest_ms", cancel_rest.v},
            {"heartbeat_ms", heartbeat.v},
            {"loop_period_p99_us", period_p99.v},
            {"loop_jitter_p99_us", jitter_p99.v}};
  if (backend == "ros2") j["silent_state_ms"] = silent.v;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 2 ? std::atof(argv[2]) : 5.0;
  const auto model =
      robot::RobotModel::FromUrdfFile(std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf");
  const auto traj = OutAndBack(model, seconds);
  nlohmann::json out;
  out["anchor"] = "ros2_control joint trajectory controller: 500 Hz - 1 kHz (documented rate)";
  out["goal"] = "500 Hz (1 kHz capable), stale input stops within 3 periods";

  std::printf("bridge streaming loop, sim backend, %s (%d joints), %.1f s move per rate\n",
              model.name().c_str(), model.num_joints(), seconds);
  std::printf("anchor: ros2_control joint trajectory controller at 500 Hz - 1 kHz "
              "(documented rate; ROS 2 not installed here)\n\n");
  std::printf("%-8s %7s %9s %9s %9s %9s %9s %9s %8s %8s\n", "rate", "ticks", "med_us",
              "p99_us", "max_us", "jit_med", "jit_p99", "jit_max", "late_p99", "overrun");
  for (double rate : {500.0, 1000.0}) {
    bridge::SimBackend sim(model);
    bridge::StreamerOptions o;
    o.rate_hz = rate;
    bridge::Streamer st(model, sim, o);
    const auto r = st.Run(traj);
    const auto& L = r.loop;
    std::printf("%-5.0f Hz %7lld %9.1f %9.1f %9.1f %9.1f %9.1f %9.1f %8.1f %8lld   %s\n", rate,
                static_cast<long long>(L.ticks), L.period_median_us, L.period_p99_us,
                L.period_max_us, L.jitter_median_us, L.jitter_p99_us, L.jitter_max_us,
                L.wake_late_p99_us, static_cast<long long>(L.overruns),
                std::string(bridge::ToString(r.status)).c_str());
    out["paced"].push_back({{"rate_hz", rate}, {"ticks", L.ticks},
                            {"period_median_us", L.period_median_us},
                            {"period_p99_us", L.period_p99_us}, {"period_max_us", L.period_max_us},
                            {"jitter_median_us", L.jitter_median_us},
                            {"jitter_p99_us", L.jitter_p99_us}, {"jitter_max_us", L.jitter_max_us},
                            {"wake_late_p99_us", L.wake_late_p99_us},
                            {"wake_late_max_us", L.wake_late_max_us}, {"overruns", L.overruns},
                            {"status", bridge::ToString(r.status)},
                            {"max_tracking_error", r.max_tracking_error},
                            {"final_error", r.final_error}});
  }

  // Compute cost: the same loop free-running (no sleep), interpolation + limits + sim per tick.
  {
    bridge::SimBackend sim(model);
    bridge::StreamerOptions o;
    o.rate_hz = 1000;
    o.pace = false;
    bridge::Streamer st(model, sim, o);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = st.Run(traj);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double us = 1e6 * s / static_cast<double>(r.ticks);
    std::printf("\ncompute per tick (free-running, %lld ticks): %.2f us = %.2f %% of a 1 kHz period\n",
                static_cast<long long>(r.ticks), us, us / 10.0);
    out["compute_per_tick_us"] = us;
  }
  const int trials = argc > 3 ? std::atoi(argv[3]) : 5;
  if (trials > 0 && std::filesystem::exists(t::Bin("sweep-fake-robot"))) {
    for (const char* b : {"sim", "ros2"}) out["end_to_end"].push_back(EndToEnd(b, trials, model));
  } else if (trials > 0) {
    std::printf("\nend-to-end stop latencies skipped: %s not built\n", t::Bin("sweep-fake-robot").c_str());
  }
  if (argc > 1 && std::string(argv[1]) != "-") {
    std::ofstream f(argv[1]);
    f << out.dump(2) << "\n";
  }
  return 0;
}
