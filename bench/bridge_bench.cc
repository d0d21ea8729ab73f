// Bridge benchmark: period jitter of the streaming loop at 500 Hz and 1 kHz on the simulator
// backend (the default robot, a 5 s whole-body move), and the loop's compute cost per tick,
// beside the anchor of DESIGN.md: ros2_control's joint trajectory controller runs 500 Hz-1 kHz
// (ROS 2 is not installed here, so the anchor is its documented rate, not a measured figure).
// Usage: bridge_bench [OUT.json] [SECONDS]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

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
  if (argc > 1 && std::string(argv[1]) != "-") {
    std::ofstream f(argv[1]);
    f << out.dump(2) << "\n";
  }
  return 0;
}
