// The bridge's safety rules (docs/interfaces.md#ros2 and #safety) through real processes on
// loopback: sweepd, sweep-bridge (sim and ros2 backends), sweepctl, and for ros2 the test robot
// sweep-fake-robot (plain Cyclone DDS + the ROS 2 message types, no sweep transport code),
// whose log of every command it received is checked against the URDF's limits.
//
//   Ctrl-C mid-execution: the controlled stop begins within 0.1 s, the robot is still within
//     1 s of the signal, sweepctl exits 4.
//   SIGKILL of sweepd mid-execution: the stop begins within 0.5 s (heartbeat), the robot is at
//     rest within 1 s, the bridge keeps running and logs "stopped" with the reason.
//   A second execute is refused; the e-stop is latched across a bridge restart and
//     acknowledged (no bridge: exit 5).
//   ros2 only: silent joint_states stops within 0.3 s (exit 4, the message names the topic);
//     NaN from the robot stops it (exit 4, names joint and source).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <time.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "daemon_harness.h"
#include "sweep/robot/robot_model.h"

namespace sweep::testing {
namespace {

using nlohmann::json;

const robot::RobotModel& Model() {
  static const robot::RobotModel m =
      robot::RobotModel::FromUrdfFile(std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf");
  return m;
}

/// One command line of the fake robot's log.
struct Logged {
  char kind = 0;
  std::int64_t t_ns = 0;
  std::vector<double> v;
};

std::vector<Logged> ReadRobotLog(const std::string& path) {
  std::vector<Logged> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    Logged l;
    long long t = 0;
    if (!(ls >> l.kind >> t)) continue;
    l.t_ns = t;
    double x;
    while (ls >> x) l.v.push_back(x);
    out.push_back(std::move(l));
  }
  return out;
}

class ExecutionSafety : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    UseLoopback();
    ASSERT_GE(lock_.domain(), 0) << "no free test domain in 210..229";
    domain_ = lock_.domain();
    dir_ = TempDir("safety_" + GetParam());
    state_dir_ = dir_ + "/bridge-state";
    StartSweepd();
    if (ros2()) StartRobot();
    StartBridge();
    MakePlan();
  }
  void TearDown() override {
    ctl_.Kill();
    bridge_.Signal(SIGTERM, 10);
    sweepd_.Signal(SIGTERM, 10);
    robot_.Signal(SIGTERM, 5);
    if (HasFailure()) {
      std::cerr << "---- sweep-bridge log ----\n" << ReadAll(dir_ + "/bridge.log").substr(0, 20000);
      std::cerr << "---- sweepd log (tail) ----\n" << Tail(ReadAll(dir_ + "/sweepd.log"), 4000);
    }
  }
  static std::string Tail(const std::string& s, std::size_t n) { return s.size() > n ? s.substr(s.size() - n) : s; }
  bool ros2() const { return GetParam() == "ros2"; }

  void StartSweepd() {
    sweepd_.Start(Bin("sweepd"), {"--domain", std::to_string(domain_), "--store", dir_ + "/store"}, {},
                  dir_ + "/sweepd.log");
  }
  void StartRobot(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"--domain", std::to_string(domain_), "--log", dir_ + "/robot.log",
                                     "--silent-topic", "joint_states", "--joints"};
    for (const auto& n : Model().joint_names())
      if (n.rfind("base_", 0) != 0) args.push_back(n);
    args.insert(args.end(), extra.begin(), extra.end());
    robot_.Start(Bin("sweep-fake-robot"), args, {}, dir_ + "/robot.err");
  }
  void StartBridge() {
    const std::size_t before = CountOf(ReadAll(dir_ + "/bridge.log"), "bridge for robot");
    bridge_.Start(Bin("sweep-bridge"),
                  {"--domain", std::to_string(domain_), "--backend", GetParam(), "--state-dir", state_dir_}, {},
                  dir_ + "/bridge.log");
    ASSERT_TRUE(WaitFor([&] { return CountOf(ReadAll(dir_ + "/bridge.log"), "bridge for robot") > before; }, 20))
        << ReadAll(dir_ + "/bridge.log");
  }
  /// sweepctl --json ARGS: exit code; stdout parsed into `out` when it is JSON.
  int Ctl(const std::string& args, json* out = nullptr, std::string* err = nullptr, double timeout_s = 120) {
    std::string text;
    std::ostringstream cmd;
    cmd << Bin("sweepctl") << " --domain " << domain_ << " --timeout " << timeout_s << " --json " << args << " 2>"
        << dir_ << "/ctl.err";
    const int rc = RunCommand(cmd.str(), &text);
    if (err) *err = ReadAll(dir_ + "/ctl.err");
    if (out && !text.empty()) {
      try {
        *out = json::parse(text);
      } catch (const std::exception&) {
      }
    }
    return rc;
  }
  /// A wall panel in front of the robot: a short coverage path, so a trajectory of seconds.
  void MakePlan() {
    const std::string inst = dir_ + "/panel.json";
    std::ofstream(inst) << WallPanelMission();
    json plan;
    std::string err;
    ASSERT_EQ(Ctl("mission " + inst, &plan, &err), 0) << err;
    plan_ = plan["plan"];
  }
  /// A trajectory of the plan from where the robot is now.
  std::string NewTrajectory() {
    json t;
    std::string err;
    EXPECT_EQ(Ctl("trajectory --plan " + plan_, &t, &err), 0) << err;
    duration_s_ = t["points"].empty() ? 0.0 : t["points"].back()["t"].get<double>();
    return t.value("trajectory", "");
  }
  /// Starts `sweepctl --json execute` in the background and waits until the bridge streams.
  void StartExecute(const std::string& traj, const std::string& tag) {
    const std::size_t before = CountOf(ReadAll(dir_ + "/bridge.log"), " points over ");
    out_ = dir_ + "/" + tag + ".json";
    ctl_.Start(Bin("sweepctl"),
               {"--domain", std::to_string(domain_), "--timeout", "120", "--json", "execute", "--trajectory", traj}, {},
               dir_ + "/" + tag + ".err", out_);
    ASSERT_TRUE(WaitFor([&] { return CountOf(ReadAll(dir_ + "/bridge.log"), " points over ") > before; }, 30))
        << ReadAll(dir_ + "/" + tag + ".err");
  }
  /// Exit code of the background sweepctl (waits up to `timeout_s`; -1 if still running).
  int CtlExit(double timeout_s) {
    const int st = ctl_.Wait(timeout_s);
    return st >= 0 && WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

  /// Every command the fake robot received: arm positions within the URDF limits, consecutive
  /// commands of one execution no farther apart than the velocity limit allows in one period
  /// (the final hold of an execution excepted: on lost state it is the measured position).
  ::testing::AssertionResult RobotCommandsWithinLimits(std::size_t* checked) {
    const auto log = ReadRobotLog(dir_ + "/robot.log");
    std::vector<int> arm;
    for (int i = 0; i < Model().num_joints(); ++i)
      if (Model().joint(i).name.rfind("base_", 0) != 0) arm.push_back(i);
    std::vector<const Logged*> cmds;
    for (const auto& l : log)
      if (l.kind == 'c') cmds.push_back(&l);
    *checked = cmds.size();
    const double period = 1.0 / 500;
    for (std::size_t k = 0; k < cmds.size(); ++k) {
      const auto& c = *cmds[k];
      if (c.v.size() != arm.size())
        return ::testing::AssertionFailure() << "command " << k << " has " << c.v.size() << " values";
      const bool last_of_execution = k + 1 == cmds.size() || cmds[k + 1]->t_ns - c.t_ns > 300'000'000;
      for (std::size_t a = 0; a < arm.size(); ++a) {
        const auto& j = Model().joint(arm[a]);
        if (!std::isfinite(c.v[a]) || c.v[a] < j.lower - 1e-9 || c.v[a] > j.upper + 1e-9)
          return ::testing::AssertionFailure() << "command " << k << ": " << j.name << " = " << c.v[a]
                                               << " outside [" << j.lower << ", " << j.upper << "]";
        if (k > 0 && !last_of_execution && c.t_ns - cmds[k - 1]->t_ns < 300'000'000) {
          const double step = std::abs(c.v[a] - cmds[k - 1]->v[a]);
          if (step > j.velocity * period * (1 + 1e-6) + 1e-12)
            return ::testing::AssertionFailure() << "command " << k << ": " << j.name << " moved " << step
                                                 << " in one period, limit " << j.velocity * period;
        }
      }
    }
    for (const auto& l : log)
      if (l.kind == 'v' && (std::hypot(l.v[0], l.v[1]) > 0.5 + 1e-9 || std::abs(l.v[2]) > 1.0 + 1e-9))
        return ::testing::AssertionFailure() << "cmd_vel beyond the base limits: " << l.v[0] << " " << l.v[1] << " "
                                             << l.v[2];
    return ::testing::AssertionSuccess();
  }
  /// The last arm command that differed from the one before it, and the last non-zero cmd_vel.
  std::int64_t LastMotionNs(std::int64_t after_ns) {
    const auto log = ReadRobotLog(dir_ + "/robot.log");
    std::int64_t last = 0;
    const Logged* prev = nullptr;
    for (const auto& l : log) {
      if (l.kind == 'c') {
        if (prev && l.t_ns >= after_ns) {
          double d = 0;
          for (std::size_t i = 0; i < l.v.size() && i < prev->v.size(); ++i) d = std::max(d, std::abs(l.v[i] - prev->v[i]));
          if (d > 1e-9) last = l.t_ns;
        }
        prev = &l;
      } else if (l.kind == 'v' && l.t_ns >= after_ns && (l.v[0] != 0 || l.v[1] != 0 || l.v[2] != 0)) {
        last = std::max(last, l.t_ns);
      }
    }
    return last;
  }

  DomainLock lock_;
  int domain_ = 0;
  std::string dir_, state_dir_, plan_, out_;
  double duration_s_ = 0;
  Process sweepd_, bridge_, robot_, ctl_;
};

TEST_P(ExecutionSafety, CtrlCStopsTheRobotAtOnce) {
  const std::string traj = NewTrajectory();
  ASSERT_FALSE(traj.empty());
  ASSERT_GT(duration_s_, 4.0) << "the test needs a trajectory of several seconds";
  StartExecute(traj, "ctrl_c");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const std::int64_t t_sig = MonoNs();
  ::kill(ctl_.pid(), SIGINT);
  const int rc = CtlExit(20);
  EXPECT_EQ(rc, 4) << ReadAll(dir_ + "/ctrl_c.err");
  const json doc = json::parse(ReadAll(out_));
  EXPECT_EQ(doc["status"], "cancelled") << doc.dump().substr(0, 2000);
  const std::int64_t stop_ns = doc["stop"]["stamp_ns"];
  EXPECT_GT(stop_ns, t_sig);
  EXPECT_LT(static_cast<double>(stop_ns - t_sig) * 1e-9, 0.1) << "the controlled stop began "
                                                               << (stop_ns - t_sig) * 1e-6 << " ms after Ctrl-C";
  const double stop_s = static_cast<double>(doc["stop"]["ticks"].get<std::int64_t>() - doc["stop"]["tick"].get<std::int64_t>()) / 500;
  EXPECT_LT(static_cast<double>(stop_ns - t_sig) * 1e-9 + stop_s, 1.0);
  if (ros2()) {
    const std::int64_t last = LastMotionNs(t_sig);
    EXPECT_LT(static_cast<double>(last - t_sig) * 1e-9, 1.0) << "the robot was still commanded to move "
                                                             << (last - t_sig) * 1e-6 << " ms after Ctrl-C";
    std::size_t n = 0;
    EXPECT_TRUE(RobotCommandsWithinLimits(&n));
    EXPECT_GT(n, 100u);
  }
}

TEST_P(ExecutionSafety, SigkillOfSweepdStopsTheRobotAndTheBridgeKeepsRunning) {
  const std::string traj = NewTrajectory();
  ASSERT_FALSE(traj.empty());
  StartExecute(traj, "kill");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const std::int64_t t_kill = MonoNs();
  sweepd_.Kill();
  // The bridge notices the missing heartbeat, stops the robot and says so.
  ASSERT_TRUE(WaitFor([&] { return ReadAll(dir_ + "/bridge.log").find("heartbeat of") != std::string::npos; }, 5))
      << "no stop logged";
  const std::string log = ReadAll(dir_ + "/bridge.log");
  const auto line_at = log.find("heartbeat of");
  const std::string line = log.substr(log.rfind('\n', line_at) + 1, log.find('\n', line_at) - log.rfind('\n', line_at) - 1);
  EXPECT_NE(line.find("stopped"), std::string::npos) << line;
  EXPECT_NE(line.find("source_lost"), std::string::npos) << line;
  // The stop began within 0.5 s of the kill (heartbeat timeout 0.25 s + 3 ticks) ...
  const auto at = line.find("stop began at monotonic ");
  ASSERT_NE(at, std::string::npos) << line;
  const double began_s = static_cast<double>(std::stoll(line.substr(at + 24)) - t_kill) * 1e-9;
  EXPECT_GT(began_s, 0.2) << line;  // not before the heartbeat timeout
  EXPECT_LT(began_s, 0.5) << line;
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_TRUE(bridge_.running());
  if (ros2()) {
    // ... and the robot was at rest within its braking bound after that.
    const std::int64_t last = LastMotionNs(t_kill);
    EXPECT_LT(static_cast<double>(last - t_kill) * 1e-9, 1.0)
        << "commands still moved the robot " << (last - t_kill) * 1e-6 << " ms after sweepd died";
    std::size_t n = 0;
    EXPECT_TRUE(RobotCommandsWithinLimits(&n));
  }
  ctl_.Kill();
  // A new sweepd drives the same bridge again.
  StartSweepd();
  const std::string again = NewTrajectory();
  ASSERT_FALSE(again.empty());
  StartExecute(again, "after_restart");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(ctl_.pid(), SIGINT);
  EXPECT_EQ(CtlExit(20), 4) << ReadAll(dir_ + "/after_restart.err");
}

TEST_P(ExecutionSafety, SecondExecuteIsRefusedWhileOneRuns) {
  const std::string traj = NewTrajectory();
  StartExecute(traj, "first");
  std::string err;
  json doc;
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = Ctl("execute --trajectory " + traj, &doc, &err, 30);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(rc, 5) << err;
  EXPECT_NE(err.find("already executing"), std::string::npos) << err;
  EXPECT_LT(took, 5.0) << "the refusal must not wait for the running execution";
  // The first is still running and can be cancelled.
  ::kill(ctl_.pid(), SIGINT);
  EXPECT_EQ(CtlExit(20), 4) << ReadAll(dir_ + "/first.err");
}

TEST_P(ExecutionSafety, EstopIsAcknowledgedLatchedAcrossRestartsAndReleasedOnlyByRelease) {
  json ack;
  std::string err;
  // Mid-execution: the robot holds at once, sweepctl execute exits 1.
  const std::string traj = NewTrajectory();
  StartExecute(traj, "estopped");
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  ASSERT_EQ(Ctl("estop", &ack, &err, 5), 0) << err;
  EXPECT_EQ(ack["engaged"], true);
  EXPECT_EQ(ack["acknowledged"], true);
  EXPECT_EQ(ack["persisted"], true);
  EXPECT_EQ(CtlExit(20), 1) << ReadAll(dir_ + "/estopped.err");
  EXPECT_EQ(json::parse(ReadAll(out_))["status"], "estopped");

  // Restart the bridge (and sweepd): still engaged, an execute is refused.
  bridge_.Signal(SIGTERM, 10);
  sweepd_.Signal(SIGTERM, 10);
  StartSweepd();
  StartBridge();
  EXPECT_NE(ReadAll(dir_ + "/bridge.log").find("EMERGENCY STOP latched"), std::string::npos);
  const std::string t2 = NewTrajectory();
  json doc;
  EXPECT_EQ(Ctl("execute --trajectory " + t2, &doc, &err, 30), 5) << err;
  EXPECT_NE(err.find("latched"), std::string::npos) << err;

  // Released only by a release, acknowledged; then it runs again.
  ASSERT_EQ(Ctl("estop --release", &ack, &err, 5), 0) << err;
  EXPECT_EQ(ack["engaged"], false);
  StartExecute(t2, "released");
  ::kill(ctl_.pid(), SIGINT);
  EXPECT_EQ(CtlExit(20), 4) << ReadAll(dir_ + "/released.err");

  // No bridge: no acknowledgement, exit 5.
  bridge_.Signal(SIGTERM, 10);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(Ctl("estop", &ack, &err, 2), 5) << err;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 6.0);
  EXPECT_NE(err.find("acknowledged"), std::string::npos) << err;
}

/// ros2 only: what the robot itself does wrong.
class Ros2RobotFaults : public ExecutionSafety {};

TEST_P(Ros2RobotFaults, SilentJointStatesStopWithinThreeTenthsAndNameTheTopic) {
  const std::string traj = NewTrajectory();
  StartExecute(traj, "silent");
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::int64_t t_silent = MonoNs();
  ::kill(robot_.pid(), SIGUSR1);
  EXPECT_EQ(CtlExit(20), 4) << ReadAll(dir_ + "/silent.err");
  const std::string err = ReadAll(dir_ + "/silent.err");
  EXPECT_NE(err.find("rt/joint_states"), std::string::npos) << err;
  const json doc = json::parse(ReadAll(out_));
  EXPECT_EQ(doc["status"], "backend_lost");
  const std::int64_t stop_ns = doc["stop"]["stamp_ns"];
  EXPECT_LT(static_cast<double>(stop_ns - t_silent) * 1e-9, 0.3) << (stop_ns - t_silent) * 1e-6 << " ms";
  const std::int64_t last = LastMotionNs(t_silent);
  EXPECT_LT(static_cast<double>(last - t_silent) * 1e-9, 0.3);
  std::size_t n = 0;
  EXPECT_TRUE(RobotCommandsWithinLimits(&n));
  // cmd_vel is zero from the stop on.
  for (const auto& l : ReadRobotLog(dir_ + "/robot.log"))
    if (l.kind == 'v' && l.t_ns > stop_ns + 20'000'000) {
      EXPECT_EQ(std::hypot(l.v[0], l.v[1]) + std::abs(l.v[2]), 0.0);
    }
}

TEST_P(Ros2RobotFaults, NanFromTheRobotStopsItAndNamesJointAndSource) {
  const std::string traj = NewTrajectory();
  StartExecute(traj, "nan");
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::int64_t t_nan = MonoNs();
  ::kill(robot_.pid(), SIGUSR2);
  EXPECT_EQ(CtlExit(20), 4) << ReadAll(dir_ + "/nan.err");
  const std::string err = ReadAll(dir_ + "/nan.err");
  EXPECT_NE(err.find("non-finite"), std::string::npos) << err;
  EXPECT_NE(err.find(Model().joint(3).name), std::string::npos) << err;  // the first arm joint
  EXPECT_NE(err.find("backend 'ros2'"), std::string::npos) << err;
  const std::int64_t last = LastMotionNs(t_nan);
  EXPECT_LT(static_cast<double>(last - t_nan) * 1e-9, 0.1);
  std::size_t n = 0;
  EXPECT_TRUE(RobotCommandsWithinLimits(&n));
  // While the robot reports NaN, sweepd refuses to plan from it and names it.
  json doc;
  std::string e2;
  EXPECT_EQ(Ctl("trajectory --plan " + plan_, &doc, &e2, 30), 3) << e2;
  EXPECT_NE(e2.find("non-finite"), std::string::npos) << e2;
}

TEST(BridgeConfig, EveryBadNumberAndUnknownKeyIsReportedAtOnce) {
  const std::string dir = TempDir("bridge_config");
  std::ofstream(dir + "/bridge.yaml") << R"(rate_hz: .nan
heartbeat_timeout_s: .inf
default_acceleration: -1
acceleration_limits: {joint_9: 2.0, joint_1: .nan}
base_limits: {linear_velocity: .nan, linear_accel: 1}
ros2: {state_timeout_s: .nan, arm_joints: [joint_1, base_x], base_gains: {k_xy: .inf}}
)";
  std::string out;
  const int rc = RunCommand(Bin("sweep-bridge") + " --config " + dir + "/bridge.yaml --backend ros2 --state-dir " + dir +
                                "/state 2>&1",
                            &out);
  EXPECT_EQ(rc, 2) << out;
  for (const char* w : {"rate_hz", "heartbeat_timeout_s", "default_acceleration", "joint_9", "acceleration_limits.joint_1",
                        "linear_velocity", "linear_accel", "state_timeout_s", "base_x", "k_xy"})
    EXPECT_NE(out.find(w), std::string::npos) << w << " not named in:\n" << out;
}

TEST(BridgeEstop, AStateFileThatCannotBeReadCountsAsEngaged) {
  UseLoopback();
  DomainLock lock;
  ASSERT_GE(lock.domain(), 0);
  const std::string dir = TempDir("bridge_corrupt");
  std::filesystem::create_directories(dir + "/state");
  std::ofstream(dir + "/state/estop.state") << "garbage\n";
  Process bridge;
  bridge.Start(Bin("sweep-bridge"), {"--domain", std::to_string(lock.domain()), "--state-dir", dir + "/state"}, {},
               dir + "/bridge.log");
  std::string out;
  // The bridge announces its state once it serves; a release sent before that line would be
  // applied first and the line would say "released" (a race seen in CI): wait for it.
  for (int i = 0; i < 100 && ReadAll(dir + "/bridge.log").find("bridge for robot") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // The latched state is on estop_ack (TRANSIENT_LOCAL): a release is acknowledged and applied.
  bool released = false;
  for (int i = 0; i < 50 && !released; ++i) {
    released = RunCommand(Bin("sweepctl") + " --domain " + std::to_string(lock.domain()) +
                              " --timeout 3 --json estop --release 2>/dev/null",
                          &out) == 0;
    if (!released) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const std::string log = ReadAll(dir + "/bridge.log");
  EXPECT_NE(log.find("counts as ENGAGED"), std::string::npos) << log;
  EXPECT_NE(log.find("e-stop engaged by corrupt state file"), std::string::npos) << log;
  ASSERT_TRUE(released) << out << log;
  EXPECT_EQ(json::parse(out)["engaged"], false);
  EXPECT_NE(ReadAll(dir + "/state/estop.state").find("engaged 0"), std::string::npos);
  bridge.Signal(SIGTERM, 10);
}

INSTANTIATE_TEST_SUITE_P(Ros2, Ros2RobotFaults, ::testing::Values("ros2"), [](const auto& info) { return info.param; });

INSTANTIATE_TEST_SUITE_P(Backends, ExecutionSafety, ::testing::Values("sim", "ros2"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sweep::testing
