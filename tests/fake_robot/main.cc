// sweep-fake-robot: plays a ROS 2 robot on DDS for the bridge's ros2 backend
// (docs/interfaces.md#ros2), the way a ros2_control robot with a forward position controller
// and a mobile base driver would, written against the plain Cyclone DDS C API and the ROS 2
// message types only (no sweep transport code: it is a second, independent implementation of
// the wire side).
//
// Subscribes rt/<ns>/<controller>/commands (std_msgs/Float64MultiArray), rt/<ns>/cmd_vel
// (geometry_msgs/Twist) and rt/<ns>/body_pose; simulates the arm joints as first-order lags to
// their commands and integrates the base twist in the base frame; publishes rt/<ns>/joint_states
// (sensor_msgs/JointState) and rt/<ns>/odom (nav_msgs/Odometry) with ROS 2's default QoS
// (RELIABLE, KEEP_LAST 10, VOLATILE), classic CDR. Faults on demand: go silent, publish NaN,
// drop messages (options, or SIGUSR1 to toggle silence and SIGUSR2 to toggle NaN while it
// runs). Every command received is logged (one line each) for the tests' checks:
//   c <CLOCK_MONOTONIC ns> q1 q2 ...      arm command
//   v <ns> vx vy wz                       cmd_vel
//   p <ns> z qx qy qz qw                  body_pose
#include <dds/dds.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "ros2/ros2_interfaces.h"

namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_silent{false}, g_nan{false};
extern "C" void OnSignal(int) { g_stop = true; }
extern "C" void OnUsr1(int) { g_silent = !g_silent; }  // SIGUSR1: go silent / speak again
extern "C" void OnUsr2(int) { g_nan = !g_nan; }        // SIGUSR2: NaN in the first joint / stop

std::int64_t MonoNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

dds_entity_t Must(dds_entity_t e, const char* what) {
  if (e < 0) {
    std::fprintf(stderr, "sweep-fake-robot: %s failed: %s\n", what, dds_strretcode(e));
    std::exit(1);
  }
  return e;
}

dds_qos_t* RosQos(bool reliable, int depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_data_representation_id_t rep[1] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, rep);
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sweep-fake-robot: a ROS 2 robot on DDS for testing sweep-bridge --backend ros2 (a forward\n"
      "position controller for the arm, a velocity-controlled base with odometry).",
      "sweep-fake-robot"};
  int domain = 0;
  std::string ns, controller = "forward_position_controller", log_file, silent_topic = "all", keystore, enclave;
  std::vector<std::string> joints;
  std::vector<double> initial, base{0, 0, 0};
  double rate_hz = 100, odom_rate_hz = 50, tau = 0.02, silent_after = -1, nan_after = -1, drop = 0, duration = -1;
  bool no_base = false;
  unsigned seed = 1;
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--namespace", ns, "ROS namespace (topics rt/<ns>/...)");
  app.add_option("--controller", controller, "Forward position controller name");
  app.add_option("--joints", joints, "Arm joint names, in the controller's order")->required();
  app.add_option("--initial", initial, "Initial arm joint positions (default 0)");
  app.add_option("--base", base, "Initial base pose x y yaw (default 0 0 0)")->expected(3);
  app.add_flag("--no-base", no_base, "A fixed-base arm: no cmd_vel, no odom");
  app.add_option("--rate", rate_hz, "joint_states rate, Hz");
  app.add_option("--odom-rate", odom_rate_hz, "odom rate, Hz");
  app.add_option("--tau", tau, "Arm tracking lag (first-order time constant), s");
  app.add_option("--silent-after", silent_after, "Stop publishing state after this many seconds (< 0: never)");
  app.add_option("--silent-topic", silent_topic, "What goes silent (option or SIGUSR1): joint_states | odom | all")
      ->check(CLI::IsMember({"joint_states", "odom", "all"}));
  app.add_option("--nan-after", nan_after, "Publish NaN as the first arm joint's position after this many seconds");
  app.add_option("--drop", drop, "Drop this fraction of the state messages (seeded)");
  app.add_option("--seed", seed, "Seed of the drop generator");
  app.add_option("--log", log_file, "Log every command received to this file");
  app.add_option("--duration", duration, "Exit after this many seconds (< 0: on SIGTERM/SIGINT)");
  app.add_option("--keystore", keystore, "DDS Security: an SROS2-layout keystore (with --enclave)");
  app.add_option("--enclave", enclave, "DDS Security: the enclave to run as, e.g. /sweep/robot2/robot");
  CLI11_PARSE(app, argc, argv);
  const std::size_t n = joints.size();
  if (initial.empty()) initial.assign(n, 0.0);
  if (initial.size() != n) {
    std::fprintf(stderr, "sweep-fake-robot: --initial has %zu values for %zu joints\n", initial.size(), n);
    return 2;
  }
  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);
  signal(SIGUSR1, OnUsr1);
  signal(SIGUSR2, OnUsr2);
  FILE* log = log_file.empty() ? nullptr : std::fopen(log_file.c_str(), "w");
  if (log) std::setvbuf(log, nullptr, _IOLBF, 1 << 16);  // whole lines: tests read it while it runs
  if (!log_file.empty() && !log) {
    std::fprintf(stderr, "sweep-fake-robot: cannot write %s\n", log_file.c_str());
    return 2;
  }
  const std::string p = ns.empty() ? "rt/" : "rt/" + ns + "/";
  // DDS Security as any ROS 2 node would set it (the spec's participant properties), if asked.
  dds_qos_t* pq = dds_create_qos();
  if (!keystore.empty()) {
    const std::string e = "file:" + keystore + "/enclaves" + enclave + "/";
    const char* plugins[][3] = {{"auth", "dds_security_auth", "authentication"},
                                {"crypto", "dds_security_crypto", "crypto"},
                                {"access", "dds_security_ac", "access_control"}};
    for (const auto& pl : plugins) {
      const std::string k = std::string("dds.sec.") + pl[0] + ".library.";
      dds_qset_prop(pq, (k + "path").c_str(), pl[1]);
      dds_qset_prop(pq, (k + "init").c_str(), (std::string("init_") + pl[2]).c_str());
      dds_qset_prop(pq, (k + "finalize").c_str(), (std::string("finalize_") + pl[2]).c_str());
    }
    dds_qset_prop(pq, "dds.sec.auth.identity_ca", (e + "identity_ca.cert.pem").c_str());
    dds_qset_prop(pq, "dds.sec.auth.identity_certificate", (e + "cert.pem").c_str());
    dds_qset_prop(pq, "dds.sec.auth.private_key", (e + "key.pem").c_str());
    dds_qset_prop(pq, "dds.sec.access.permissions_ca", (e + "permissions_ca.cert.pem").c_str());
    dds_qset_prop(pq, "dds.sec.access.governance", (e + "governance.p7s").c_str());
    dds_qset_prop(pq, "dds.sec.access.permissions", (e + "permissions.p7s").c_str());
  }
  const dds_entity_t dp = Must(dds_create_participant(static_cast<dds_domainid_t>(domain), pq, nullptr), "participant");
  dds_delete_qos(pq);
  dds_qos_t* rq = RosQos(true, 64);  // commands: keep all we can, to log every one
  dds_qos_t* wq = RosQos(true, 10);  // ROS 2 default publisher QoS
  const dds_entity_t t_cmd = Must(dds_create_topic(dp, &std_msgs_msg_dds__Float64MultiArray__desc,
                                                   (p + controller + "/commands").c_str(), nullptr, nullptr), "topic commands");
  const dds_entity_t r_cmd = Must(dds_create_reader(dp, t_cmd, rq, nullptr), "reader commands");
  const dds_entity_t t_js = Must(dds_create_topic(dp, &sensor_msgs_msg_dds__JointState__desc, (p + "joint_states").c_str(),
                                                  nullptr, nullptr), "topic joint_states");
  const dds_entity_t w_js = Must(dds_create_writer(dp, t_js, wq, nullptr), "writer joint_states");
  dds_entity_t r_vel = 0, r_pose = 0, w_odom = 0;
  if (!no_base) {
    const dds_entity_t t_vel = Must(dds_create_topic(dp, &geometry_msgs_msg_dds__Twist__desc, (p + "cmd_vel").c_str(),
                                                     nullptr, nullptr), "topic cmd_vel");
    r_vel = Must(dds_create_reader(dp, t_vel, rq, nullptr), "reader cmd_vel");
    const dds_entity_t t_pose = Must(dds_create_topic(dp, &geometry_msgs_msg_dds__Pose__desc, (p + "body_pose").c_str(),
                                                      nullptr, nullptr), "topic body_pose");
    r_pose = Must(dds_create_reader(dp, t_pose, rq, nullptr), "reader body_pose");
    const dds_entity_t t_odom = Must(dds_create_topic(dp, &nav_msgs_msg_dds__Odometry__desc, (p + "odom").c_str(),
                                                      nullptr, nullptr), "topic odom");
    w_odom = Must(dds_create_writer(dp, t_odom, wq, nullptr), "writer odom");
  }
  dds_delete_qos(rq);
  dds_delete_qos(wq);

  std::vector<double> q = initial, qc = initial, v(n, 0.0);
  double x = base[0], y = base[1], yaw = base[2], vx = 0, vy = 0, wz = 0;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<char*> names(n);
  for (std::size_t i = 0; i < n; ++i) names[i] = const_cast<char*>(joints[i].c_str());
  std::uint64_t commands = 0, bad_commands = 0;

  const double step = 0.002;
  const std::int64_t t0 = MonoNs();
  std::int64_t next = t0, next_js = t0, next_odom = t0;
  while (!g_stop) {
    const double elapsed = static_cast<double>(MonoNs() - t0) * 1e-9;
    if (duration >= 0 && elapsed > duration) break;
    // Commands.
    for (;;) {
      void* buf[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t got = dds_take(r_cmd, buf, &info, 1, 1);
      if (got <= 0) break;
      if (info.valid_data) {
        const auto& m = *static_cast<const std_msgs_msg_dds__Float64MultiArray_*>(buf[0]);
        ++commands;
        if (m.data._length == n) {
          for (std::size_t i = 0; i < n; ++i) qc[i] = m.data._buffer[i];
        } else {
          ++bad_commands;
        }
        if (log) {
          std::fprintf(log, "c %lld", static_cast<long long>(MonoNs()));
          for (std::uint32_t i = 0; i < m.data._length; ++i) std::fprintf(log, " %.17g", m.data._buffer[i]);
          std::fputc('\n', log);
        }
      }
      dds_return_loan(r_cmd, buf, got);
    }
    if (r_vel) {
      for (;;) {
        void* buf[1] = {nullptr};
        dds_sample_info_t info;
        const dds_return_t got = dds_take(r_vel, buf, &info, 1, 1);
        if (got <= 0) break;
        if (info.valid_data) {
          const auto& t = *static_cast<const geometry_msgs_msg_dds__Twist_*>(buf[0]);
          vx = t.linear.x;
          vy = t.linear.y;
          wz = t.angular.z;
          if (log) std::fprintf(log, "v %lld %.17g %.17g %.17g\n", static_cast<long long>(MonoNs()), vx, vy, wz);
        }
        dds_return_loan(r_vel, buf, got);
      }
      for (;;) {
        void* buf[1] = {nullptr};
        dds_sample_info_t info;
        const dds_return_t got = dds_take(r_pose, buf, &info, 1, 1);
        if (got <= 0) break;
        if (info.valid_data && log) {
          const auto& ps = *static_cast<const geometry_msgs_msg_dds__Pose_*>(buf[0]);
          std::fprintf(log, "p %lld %.17g %.17g %.17g %.17g %.17g\n", static_cast<long long>(MonoNs()), ps.position.z,
                       ps.orientation.x, ps.orientation.y, ps.orientation.z, ps.orientation.w);
        }
        dds_return_loan(r_pose, buf, got);
      }
    }
    // Simulation step.
    const double a = 1 - std::exp(-step / tau);
    for (std::size_t i = 0; i < n; ++i) {
      const double dq = (qc[i] - q[i]) * a;
      q[i] += dq;
      v[i] = dq / step;
    }
    if (std::isfinite(vx) && std::isfinite(vy) && std::isfinite(wz)) {
      const double c = std::cos(yaw), s = std::sin(yaw);
      x += (c * vx - s * vy) * step;
      y += (s * vx + c * vy) * step;
      yaw += wz * step;
    }
    // State out.
    const std::int64_t now = MonoNs();
    const bool silent = (silent_after >= 0 && elapsed >= silent_after) || g_silent;
    const bool js_silent = silent && (silent_topic == "all" || silent_topic == "joint_states");
    const bool odom_silent = silent && (silent_topic == "all" || silent_topic == "odom");
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    const auto wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count();
    if (now >= next_js) {
      next_js += static_cast<std::int64_t>(1e9 / rate_hz);
      if (!js_silent && !(drop > 0 && uni(rng) < drop)) {
        sensor_msgs_msg_dds__JointState_ js;
        std::memset(&js, 0, sizeof(js));
        js.header.stamp.sec = static_cast<std::int32_t>(wall_ns / 1000000000);
        js.header.stamp.nanosec = static_cast<std::uint32_t>(wall_ns % 1000000000);
        js.header.frame_id = const_cast<char*>("");
        std::vector<double> qp = q;
        if (((nan_after >= 0 && elapsed >= nan_after) || g_nan) && n > 0) qp[0] = std::nan("");
        js.name._buffer = names.data();
        js.name._length = js.name._maximum = static_cast<std::uint32_t>(n);
        js.position._buffer = qp.data();
        js.position._length = js.position._maximum = static_cast<std::uint32_t>(n);
        js.velocity._buffer = v.data();
        js.velocity._length = js.velocity._maximum = static_cast<std::uint32_t>(n);
        dds_write(w_js, &js);
      }
    }
    if (w_odom && now >= next_odom) {
      next_odom += static_cast<std::int64_t>(1e9 / odom_rate_hz);
      if (!odom_silent && !(drop > 0 && uni(rng) < drop)) {
        nav_msgs_msg_dds__Odometry_ o;
        std::memset(&o, 0, sizeof(o));
        o.header.stamp.sec = static_cast<std::int32_t>(wall_ns / 1000000000);
        o.header.stamp.nanosec = static_cast<std::uint32_t>(wall_ns % 1000000000);
        o.header.frame_id = const_cast<char*>("odom");
        o.child_frame_id = const_cast<char*>("base_link");
        o.pose.pose.position.x = x;
        o.pose.pose.position.y = y;
        o.pose.pose.orientation.z = std::sin(yaw / 2);
        o.pose.pose.orientation.w = std::cos(yaw / 2);
        o.twist.twist.linear.x = vx;
        o.twist.twist.linear.y = vy;
        o.twist.twist.angular.z = wz;
        dds_write(w_odom, &o);
      }
    }
    next += static_cast<std::int64_t>(step * 1e9);
    const std::int64_t sleep = next - MonoNs();
    if (sleep > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(sleep));
  }
  if (log) std::fclose(log);
  std::fprintf(stderr, "sweep-fake-robot: %llu commands received (%llu with the wrong joint count)\n",
               static_cast<unsigned long long>(commands), static_cast<unsigned long long>(bad_commands));
  dds_delete(dp);
  return 0;
}
