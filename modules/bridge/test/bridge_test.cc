// Tests of the bridge's streaming loop and simulator backend on the default robot.
// This binary replaces operator new/delete with counting malloc/free wrappers; GCC 12 then
// warns wrongly about new/free mismatches in inlined std code (GCC bug 103993).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "sweep/bridge/backend.h"
#include "sweep/bridge/base_tracking.h"
#include "sweep/bridge/limits.h"
#include "sweep/bridge/streamer.h"
#include "sweep/core/check.h"
#include "sweep/motion/trajectory.h"
#include "sweep/robot/robot_model.h"

// Counts heap allocations of this binary (the loop must make none).
namespace {
std::atomic<long> g_allocs{0};
}  // namespace
void* operator new(std::size_t size) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace sweep::bridge {
namespace {

const std::string kUrdf = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

const robot::RobotModel& Model() {
  static const robot::RobotModel m = robot::RobotModel::FromUrdfFile(kUrdf);
  return m;
}

int J(const std::string& name) {
  const int i = Model().JointIndex(name);
  SWEEP_CHECK(i >= 0);
  return i;
}

/// A minimum-jerk move from q0 to q1 in `duration` s, sampled at `hz`.
motion::Trajectory MinJerk(const std::vector<double>& q0, const std::vector<double>& q1,
                           double duration, double hz = 20) {
  motion::Trajectory t;
  t.robot = Model().name();
  t.joints = Model().joint_names();
  const int steps = static_cast<int>(std::lround(duration * hz));
  for (int k = 0; k <= steps; ++k) {
    const double s = static_cast<double>(k) / steps;
    const double b = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
    motion::TrajectoryPoint p;
    p.t = duration * s;
    for (std::size_t i = 0; i < q0.size(); ++i) p.q.push_back(q0[i] + b * (q1[i] - q0[i]));
    t.points.push_back(p);
  }
  return t;
}

std::vector<double> Zeros() { return std::vector<double>(Model().joint_names().size(), 0.0); }

std::vector<double> Goal() {
  auto q = Zeros();
  q[J("base_x")] = 0.2;
  q[J("base_yaw")] = 0.3;
  q[J("joint_1")] = 0.5;
  q[J("joint_2")] = -0.4;
  q[J("joint_3")] = 0.6;
  q[J("joint_4")] = -0.3;
  q[J("joint_5")] = 0.7;
  q[J("joint_6")] = 0.2;
  return q;
}

/// Wraps a backend and keeps every command sent (storage reserved up front) and can fail reads.
class Recording final : public RobotBackend {
 public:
  explicit Recording(RobotBackend& inner, std::size_t capacity = 200000) : inner_(inner) {
    cmds.reserve(capacity);
  }
  std::string_view name() const override { return inner_.name(); }
  const std::vector<std::string>& joint_names() const override { return inner_.joint_names(); }
  bool Read(JointStateSample& out) override {
    ++reads;
    if (fail_reads_from >= 0 && reads > fail_reads_from) return false;
    const bool ok = inner_.Read(out);
    if (ok && nan_from >= 0 && reads > nan_from) out.position[nan_joint] = std::nan("");
    return ok;
  }
  void Write(const JointCommandSample& cmd) override {
    if (cmds.size() < cmds.capacity()) cmds.push_back(cmd);
    if (on_write) on_write(cmds.size());
    inner_.Write(cmd);
  }
  double time_scale() const override { return inner_.time_scale(); }

  std::vector<JointCommandSample> cmds;
  long reads = 0;
  long fail_reads_from = -1;  ///< Read fails once `reads` exceeds this (-1: never)
  long nan_from = -1;         ///< Read gives NaN for joint nan_joint once `reads` exceeds this
  int nan_joint = 0;
  std::function<void(std::size_t)> on_write;

 private:
  RobotBackend& inner_;
};

/// Every command within the velocity and acceleration limits (up to `a_skip_last` final
/// commands that may be immediate holds).
::testing::AssertionResult WithinLimits(const std::vector<JointCommandSample>& cmds,
                                        std::size_t a_skip_last = 0) {
  const auto& m = Model();
  for (std::size_t k = 0; k < cmds.size(); ++k)
    for (int i = 0; i < m.num_joints(); ++i) {
      const auto& j = m.joint(i);
      const double tol = 1e-9;
      if (std::abs(cmds[k].velocity[i]) > j.velocity * (1 + tol))
        return ::testing::AssertionFailure() << "cmd " << k << " " << j.name << " velocity "
                                             << cmds[k].velocity[i] << " > " << j.velocity;
      if (k + a_skip_last < cmds.size() &&
          std::abs(cmds[k].acceleration[i]) > j.acceleration * (1 + 1e-6))
        return ::testing::AssertionFailure() << "cmd " << k << " " << j.name << " acceleration "
                                             << cmds[k].acceleration[i] << " > "
                                             << j.acceleration;
      if (cmds[k].position[i] < j.lower || cmds[k].position[i] > j.upper)
        return ::testing::AssertionFailure() << "cmd " << k << " " << j.name << " position "
                                             << cmds[k].position[i] << " outside limits";
    }
  return ::testing::AssertionSuccess();
}

StreamerOptions Fast() {
  StreamerOptions o;
  o.pace = false;  // deterministic and quick; the paced loop is tested in FollowsTrajectory
  return o;
}

// ---------------------------------------------------------------------------------------------

TEST(SimBackend, FirstOrderLagLatencyAndNoise) {
  SimBackendOptions o;
  o.time_constant_s = 0.05;
  o.latency_periods = 2;
  SimBackend sim(Model(), o);
  JointCommandSample c;
  c.n = Model().num_joints();
  c.dt_s = 0.01;
  const int j = J("joint_2");
  c.position[j] = 1.0;
  JointStateSample s;
  for (int w = 0; w < 2; ++w) {  // held back by the latency
    sim.Write(c);
    ASSERT_TRUE(sim.Read(s));
    EXPECT_EQ(s.position[j], 0.0);
  }
  sim.Write(c);
  ASSERT_TRUE(sim.Read(s));
  EXPECT_NEAR(s.position[j], 1.0 - std::exp(-0.01 / 0.05), 1e-12);
  EXPECT_NEAR(s.velocity[j], (1.0 - std::exp(-0.01 / 0.05)) / 0.01, 1e-9);
  EXPECT_NEAR(sim.sim_time_s(), 0.03, 1e-12);

  SimBackendOptions on;
  on.position_noise = 1e-3;
  on.seed = 7;
  SimBackend a(Model(), on), b(Model(), on);
  JointStateSample sa, sb;
  double sum2 = 0;
  for (int k = 0; k < 2000; ++k) {
    a.Read(sa);
    b.Read(sb);
    EXPECT_EQ(sa.position[j], sb.position[j]);  // seeded: reproducible
    sum2 += sa.position[j] * sa.position[j];
  }
  EXPECT_NEAR(std::sqrt(sum2 / 2000), 1e-3, 1e-4);
  EXPECT_EQ(a.true_position(j), 0.0);
}

TEST(SimBackend, OptionsValidateListsEveryProblem) {
  SimBackendOptions o;
  o.time_constant_s = 0;
  o.position_noise = -1;
  o.latency_periods = 1000;
  o.time_scale = 0.5;
  o.initial_q = {1, 2};
  const auto p = o.Validate(Model().num_joints());
  EXPECT_EQ(p.size(), 5u);
  EXPECT_THROW(SimBackend(Model(), o), Error);
  StreamerOptions so;
  so.rate_hz = 0;
  so.watchdog_periods = 0;
  EXPECT_EQ(so.Validate().size(), 3u);  // rate, watchdog, record rate > rate
}

TEST(Streamer, FollowsTrajectoryAndEndsAtLastPoint) {
  SimBackendOptions so;
  so.time_scale = 4;  // 2 s of trajectory in 0.5 s of wall time
  SimBackend sim(Model(), so);
  Recording rec(sim);
  const auto traj = MinJerk(Zeros(), Goal(), 2.0);
  StreamerOptions opt;  // paced, 500 Hz
  Streamer st(Model(), rec, opt);
  std::vector<double> fractions;
  fractions.reserve(1000);
  StreamHooks hooks;
  hooks.on_progress = [&](const Progress& p) { fractions.push_back(p.fraction); };
  const auto r = st.Run(traj, hooks);
  EXPECT_EQ(r.status, ExecutionStatus::kCompleted) << r.message;
  EXPECT_EQ(r.code, Status::kOk);
  EXPECT_LT(r.final_error, opt.goal_tolerance);
  for (int i = 0; i < Model().num_joints(); ++i)
    EXPECT_NEAR(sim.true_position(i), Goal()[static_cast<std::size_t>(i)], opt.goal_tolerance);
  // Trajectory time advanced 4 x period per tick.
  const double dt = 4.0 / 500;
  EXPECT_GE(r.ticks, static_cast<std::int64_t>(2.0 / dt));
  EXPECT_EQ(static_cast<std::int64_t>(rec.cmds.size()), r.ticks);
  EXPECT_NEAR(rec.cmds.front().dt_s, dt, 1e-15);
  EXPECT_TRUE(WithinLimits(rec.cmds));
  EXPECT_LE(r.max_command_velocity_ratio, 1 + 1e-9);
  EXPECT_LE(r.max_command_acceleration_ratio, 1 + 1e-6);
  EXPECT_EQ(r.clamps.total(), 0);  // a feasible, smooth trajectory needs no clamping
  EXPECT_GT(r.max_tracking_error, 1e-4);  // the sim lags: performed differs from planned
  EXPECT_LT(r.max_tracking_error, 0.05);
  // Progress: about 10 Hz of wall time, increasing, ending at 1.
  ASSERT_GE(fractions.size(), 3u);
  for (std::size_t k = 1; k < fractions.size(); ++k) EXPECT_GE(fractions[k], fractions[k - 1]);
  EXPECT_EQ(fractions.back(), 1.0);
  // Performed samples at 100 Hz of robot time, close to the plan.
  ASSERT_GE(r.samples.size(), 150u);
  for (std::size_t k = 1; k < r.samples.size(); ++k) EXPECT_GT(r.samples[k].t, r.samples[k - 1].t);
  for (std::size_t k = 1; k + 1 < r.samples.size(); ++k)  // 8 ms ticks: 8 or 16 ms apart
    EXPECT_LT(r.samples[k].t - r.samples[k - 1].t, 2 * 0.01);
  const double span = r.samples[r.samples.size() - 2].t - r.samples.front().t;
  EXPECT_NEAR(static_cast<double>(r.samples.size() - 2) / span, 100.0, 5.0);  // ~100 Hz
  const auto perf = PerformedTrajectory(r, traj);
  EXPECT_EQ(perf.joints, traj.joints);
  EXPECT_EQ(perf.points.size(), r.samples.size());
  EXPECT_TRUE(motion::ValidateTrajectory(perf, Model()).empty());
  // Loop statistics are filled in.
  EXPECT_EQ(r.loop.ticks, r.ticks);
  EXPECT_GT(r.loop.period_median_us, 0);
  EXPECT_GE(r.loop.period_max_us, r.loop.period_p99_us);
}

TEST(Streamer, NoisyLaggingSimStillEndsAtLastPoint) {
  SimBackendOptions so;
  so.position_noise = 1e-4;
  so.latency_periods = 3;
  so.time_constant_s = 0.05;
  SimBackend sim(Model(), so);
  Streamer st(Model(), sim, Fast());
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r.status, ExecutionStatus::kCompleted) << r.message;
  EXPECT_LT(r.final_error, 2e-3);
  EXPECT_GT(r.max_tracking_error, 5e-3);  // 50 ms lag + 3 periods latency
}

TEST(Streamer, OverFastCommandIsClampedAndCounted) {
  SimBackend sim(Model());
  Recording rec(sim);
  // Two points 0.1 s apart: the secant speed 1.2 rad/s is within joint_2's 1.3963 rad/s, but the
  // interpolant from rest to rest peaks at 1.8 rad/s and needs 72 rad/s^2 (limit 5).
  auto goal = Zeros();
  goal[J("joint_2")] = 0.12;
  motion::Trajectory t = MinJerk(Zeros(), goal, 0.1, 10);
  ASSERT_EQ(t.points.size(), 2u);
  Streamer st(Model(), rec, Fast());
  const auto r = st.Run(t);
  EXPECT_EQ(r.status, ExecutionStatus::kCompleted) << r.message;
  EXPECT_GT(r.clamps.velocity, 0);
  EXPECT_GT(r.clamps.acceleration, 0);
  EXPECT_EQ(r.clamps.position, 0);
  EXPECT_TRUE(WithinLimits(rec.cmds));
  EXPECT_LE(r.max_command_acceleration_ratio, 1 + 1e-6);
  EXPECT_GT(r.max_command_acceleration_ratio, 0.99);  // it did use the full acceleration
  EXPECT_LT(r.final_error, 2e-3);  // and still got there, late
  // No overshoot past the goal despite the acceleration limit (braking bound; its discrete
  // form leaves at most a few urad).
  for (const auto& c : rec.cmds) EXPECT_LE(c.position[J("joint_2")], 0.12 + 1e-5);
}

TEST(Streamer, CancelDeceleratesWithinLimitsAndStops) {
  SimBackend sim(Model());
  Recording rec(sim);
  const auto traj = MinJerk(Zeros(), Goal(), 2.0);
  Streamer st(Model(), rec, Fast());
  StreamHooks hooks;
  const std::size_t cancel_at = 400;  // mid-move (0.8 s of 2 s at 500 Hz)
  CancelToken cancel = hooks.cancel;
  rec.on_write = [&](std::size_t n) {
    if (n == cancel_at) cancel.Cancel();
  };
  // The source goes silent with the cancel: the controlled stop must still run to rest.
  hooks.source_alive = [&] { return !cancel.cancelled(); };
  const auto r = st.Run(traj, hooks);
  EXPECT_EQ(r.status, ExecutionStatus::kCancelled) << r.message;
  EXPECT_EQ(r.code, Status::kCancelled);
  EXPECT_EQ(r.stop_tick, static_cast<std::int64_t>(cancel_at));
  EXPECT_LT(r.t_reached, traj.points.back().t);
  EXPECT_TRUE(WithinLimits(rec.cmds));
  EXPECT_LE(r.max_command_acceleration_ratio, 1 + 1e-6);
  // Speed just before the cancel, and the time a stop at the acceleration limit needs.
  const auto& before = rec.cmds[cancel_at - 1];
  double need_s = 0, speed = 0;
  for (int i = 0; i < Model().num_joints(); ++i) {
    need_s = std::max(need_s, std::abs(before.velocity[i]) / Model().joint(i).acceleration);
    speed = std::max(speed, std::abs(before.velocity[i]));
  }
  ASSERT_GT(speed, 0.1);
  const double dt = 1.0 / 500;
  const auto decel_ticks = static_cast<double>(r.ticks - r.stop_tick);
  EXPECT_GE(decel_ticks, need_s / dt - 1);  // not faster than the limit allows
  EXPECT_LE(decel_ticks, need_s / dt + 2);  // and no slower
  // Speed decreases monotonically to exactly zero.
  for (std::size_t k = cancel_at + 1; k < rec.cmds.size(); ++k)
    for (int i = 0; i < Model().num_joints(); ++i)
      EXPECT_LE(std::abs(rec.cmds[k].velocity[i]), std::abs(rec.cmds[k - 1].velocity[i]) + 1e-12);
  for (int i = 0; i < Model().num_joints(); ++i) EXPECT_EQ(rec.cmds.back().velocity[i], 0.0);
}

TEST(Streamer, EstopHoldsAtOnceAndWinsOverCancel) {
  SimBackend sim(Model());
  Recording rec(sim);
  Streamer st(Model(), rec, Fast());
  std::atomic<bool> estop{false};
  StreamHooks hooks;
  hooks.estop = &estop;
  CancelToken cancel = hooks.cancel;
  const std::size_t at = 300;
  std::vector<double> q_at(static_cast<std::size_t>(Model().num_joints()));
  rec.on_write = [&](std::size_t n) {
    if (n == at - 1) cancel.Cancel();  // a controlled stop is under way ...
    if (n == at) estop = true;         // ... when the e-stop comes
  };
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0), hooks);
  EXPECT_EQ(r.status, ExecutionStatus::kEstopped) << r.message;
  EXPECT_EQ(r.stop_tick, static_cast<std::int64_t>(at));  // the very next tick
  EXPECT_EQ(r.ticks, r.stop_tick + 1);
  ASSERT_EQ(rec.cmds.size(), at + 1);
  // The hold: the measured position (noise-free sim: the true one), zero velocity; the robot
  // does not move after it.
  const auto& hold = rec.cmds.back();
  for (int i = 0; i < Model().num_joints(); ++i) {
    EXPECT_EQ(hold.velocity[i], 0.0);
    EXPECT_EQ(hold.position[i], sim.true_position(i));
  }
  JointStateSample s;
  sim.Read(s);
  for (int w = 0; w < 10; ++w) sim.Write(hold);
  for (int i = 0; i < Model().num_joints(); ++i) EXPECT_EQ(sim.true_position(i), s.position[i]);

  // Engaged before the start: nothing is sent.
  Recording rec2(sim);
  Streamer st2(Model(), rec2, Fast());
  const auto r2 = st2.Run(MinJerk(Zeros(), Goal(), 2.0), hooks);
  EXPECT_EQ(r2.status, ExecutionStatus::kEstopped);
  EXPECT_TRUE(rec2.cmds.empty());
}

TEST(Streamer, WatchdogStartsControlledStopWithinThreePeriods) {
  SimBackend sim(Model());
  Recording rec(sim);
  Streamer st(Model(), rec, Fast());
  StreamHooks hooks;
  long calls = 0;  // one call per tick: the loop's own tick counter
  const long silent_from = 250;
  hooks.source_alive = [&] { return calls++ < silent_from; };
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0), hooks);
  EXPECT_EQ(r.status, ExecutionStatus::kSourceLost) << r.message;
  EXPECT_EQ(r.code, Status::kCancelled);
  ASSERT_GE(r.stop_tick, silent_from);
  EXPECT_LE(r.stop_tick - silent_from, 2);  // the stop began on the 3rd silent tick at the latest
  EXPECT_GT(r.stop_stamp_ns, 0);
  // A controlled stop: within the acceleration limits down to rest, then still.
  EXPECT_TRUE(WithinLimits(rec.cmds));
  EXPECT_GT(r.ticks, r.stop_tick + 1);
  const auto& last = rec.cmds.back();
  for (int i = 0; i < Model().num_joints(); ++i) EXPECT_EQ(last.velocity[i], 0.0);
  // Its braking bound: no longer than the slowest joint needs from its limit speed.
  double bound = 0;
  for (const auto& j : Model().joints()) bound = std::max(bound, j.velocity / j.acceleration);
  EXPECT_LE(static_cast<double>(r.ticks - r.stop_tick) / 500.0, bound + 0.01);

  // A source that misses fewer than watchdog_periods beats in a row does not trip it.
  SimBackend sim2(Model());
  Streamer st2(Model(), sim2, Fast());
  long c2 = 0;
  hooks.source_alive = [&] { return (c2++ % 10) >= 2; };
  const auto r2 = st2.Run(MinJerk(Zeros(), Goal(), 1.5), hooks);
  EXPECT_EQ(r2.status, ExecutionStatus::kCompleted) << r2.message;
}

TEST(Streamer, BackendSilentStopsWithinThreePeriods) {
  SimBackend sim(Model());
  Recording rec(sim);
  rec.fail_reads_from = 101;  // the start check's read + 100 ticks
  Streamer st(Model(), rec, Fast());
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r.status, ExecutionStatus::kBackendLost) << r.message;
  EXPECT_EQ(r.stop_tick, 102);  // ticks 100, 101, 102 without state
  EXPECT_EQ(r.missed_reads, 3);
}

TEST(Streamer, RefusesFarStartState) {
  SimBackendOptions so;
  so.initial_q = Zeros();
  so.initial_q[static_cast<std::size_t>(J("joint_3"))] = 0.2;
  SimBackend sim(Model(), so);
  Recording rec(sim);
  Streamer st(Model(), rec, Fast());
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r.status, ExecutionStatus::kRefused);
  EXPECT_EQ(r.code, Status::kInvalidArgument);
  EXPECT_NE(r.message.find("joint_3"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("0.2000 rad apart"), std::string::npos) << r.message;
  EXPECT_TRUE(rec.cmds.empty());
  // Within the tolerance it starts.
  so.initial_q[static_cast<std::size_t>(J("joint_3"))] = 0.02;
  SimBackend near(Model(), so);
  Streamer st2(Model(), near, Fast());
  EXPECT_EQ(st2.Run(MinJerk(Zeros(), Goal(), 2.0)).status, ExecutionStatus::kCompleted);
}

TEST(Streamer, RefusesMalformedTrajectories) {
  SimBackend sim(Model());
  Recording rec(sim);
  Streamer st(Model(), rec, Fast());
  const auto good = MinJerk(Zeros(), Goal(), 2.0);
  const auto expect_refused = [&](motion::Trajectory t, const std::string& what) {
    try {
      (void)st.Run(t);
      ADD_FAILURE() << "not refused: " << what;
    } catch (const Error& e) {
      EXPECT_EQ(e.status(), Status::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto t = good;
  t.points[5].q[J("joint_4")] = std::nan("");
  expect_refused(t, "points[5].q contains NaN");
  t = good;
  t.points[7].t = t.points[6].t;
  expect_refused(t, "points[7].t = ");
  t = good;
  t.joints.pop_back();
  expect_refused(t, "trajectory has 8 joints");
  t = good;
  std::swap(t.joints[3], t.joints[4]);
  expect_refused(t, "joints[3] is 'joint_2'");
  t = good;
  for (auto& p : t.points) p.t *= 0.1;  // ten times too fast
  expect_refused(t, "speed");
  t = good;
  t.points.clear();
  expect_refused(t, "no points");
  t = good;
  t.points.back().q[J("joint_2")] = 3.0;  // beyond its 2.24 rad limit
  expect_refused(t, "joint_2 = 3 outside");
  EXPECT_TRUE(rec.cmds.empty());
  EXPECT_TRUE(st.Check(good).empty());
}

TEST(Streamer, LoopAllocatesNothing) {
  SimBackend sim(Model());
  Streamer st(Model(), sim, Fast());
  std::vector<long> allocs;
  allocs.reserve(1000);
  StreamHooks hooks;
  hooks.on_progress = [&](const Progress&) {
    allocs.push_back(g_allocs.load(std::memory_order_relaxed));
  };
  long ticks = 0;
  hooks.source_alive = [&] { return ++ticks > 0; };
  const auto traj = MinJerk(Zeros(), Goal(), 2.0);
  const long before = g_allocs.load();
  const auto r = st.Run(traj, hooks);
  EXPECT_EQ(r.status, ExecutionStatus::kCompleted);
  ASSERT_GE(allocs.size(), 10u);
  EXPECT_GT(allocs.front(), before);  // the counter works: Run's set-up allocates
  EXPECT_EQ(allocs.back(), allocs.front()) << "heap allocations inside the streaming loop";
}

TEST(Streamer, OneKilohertzPaced) {
  SimBackend sim(Model());
  StreamerOptions o;
  o.rate_hz = 1000;
  Streamer st(Model(), sim, o);
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r.status, ExecutionStatus::kCompleted) << r.message;
  EXPECT_GE(r.ticks, 2000);
  EXPECT_LE(r.max_command_acceleration_ratio, 1 + 1e-6);
  EXPECT_NEAR(r.loop.nominal_period_us, 1000, 1e-9);
}

TEST(Streamer, RejectsBackendWithOtherJoints) {
  SimBackend sim(Model());
  robot::RobotModel other = robot::RobotModel::FromUrdfFile(kUrdf, [] {
    robot::RobotModelConfig c;
    c.root_link = "arm_base_link";
    return c;
  }());
  EXPECT_THROW(Streamer(other, sim), Error);
}

}  // namespace
}  // namespace sweep::bridge

namespace sweep::bridge {
namespace {

TEST(Streamer, NonFiniteBackendStateStopsAndNamesJointAndSource) {
  SimBackend sim(Model());
  Recording rec(sim);
  rec.nan_from = 51;
  rec.nan_joint = J("joint_4");
  Streamer st(Model(), rec, Fast());
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r.status, ExecutionStatus::kFault) << r.message;
  EXPECT_EQ(r.stop_tick, 50);
  EXPECT_NE(r.message.find("joint_4"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("backend 'sim'"), std::string::npos) << r.message;
  for (const auto& c : rec.cmds)
    for (int i = 0; i < Model().num_joints(); ++i) ASSERT_TRUE(std::isfinite(c.position[i]));
  EXPECT_TRUE(rec.cmds.back().hold);
  // NaN before the start: refused, nothing sent.
  SimBackend sim2(Model());
  Recording rec2(sim2);
  rec2.nan_from = 0;
  Streamer st2(Model(), rec2, Fast());
  const auto r2 = st2.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r2.status, ExecutionStatus::kRefused);
  EXPECT_NE(r2.message.find("non-finite"), std::string::npos) << r2.message;
  EXPECT_TRUE(rec2.cmds.empty());
}

/// A backend whose joint_2 cannot reach its command: it stops short by `offset`.
class Stuck final : public RobotBackend {
 public:
  explicit Stuck(SimBackend& inner) : inner_(inner) {}
  std::string_view name() const override { return "stuck"; }
  const std::vector<std::string>& joint_names() const override { return inner_.joint_names(); }
  bool Read(JointStateSample& out) override {
    const bool ok = inner_.Read(out);
    if (ok && written_) out.position[J("joint_2")] -= 0.01;
    return ok;
  }
  void Write(const JointCommandSample& c) override {
    written_ = true;
    inner_.Write(c);
  }

 private:
  SimBackend& inner_;
  bool written_ = false;
};

TEST(Streamer, NotSettledEndsWithInfeasibleAndSaysSo) {
  SimBackend sim(Model());
  Stuck stuck(sim);
  auto o = Fast();
  o.settle_s = 0.2;
  Streamer st(Model(), stuck, o);
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_EQ(r.status, ExecutionStatus::kNotSettled) << r.message;
  EXPECT_EQ(r.code, Status::kInfeasible);
  EXPECT_EQ(ExitCode(r.code), 3);
  EXPECT_NE(r.message.find("did not settle"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("joint_2"), std::string::npos) << r.message;
}

TEST(Limits, PerJointAccelerationAndBaseLimitsFromConfig) {
  LimitConfig c;
  c.acceleration["joint_1"] = 2.0;
  c.base.linear_velocity = 0.3;
  c.base.linear_acceleration = 0.5;
  c.base.angular_acceleration = 1.0;
  const auto l = ResolveLimits(Model(), c);
  ASSERT_EQ(l.size(), static_cast<std::size_t>(Model().num_joints()));
  EXPECT_EQ(l[J("joint_1")].acceleration, 2.0);
  EXPECT_EQ(l[J("joint_2")].acceleration, c.default_acceleration);
  EXPECT_EQ(l[J("base_x")].velocity, 0.3);  // min(URDF 0.5, config 0.3)
  EXPECT_EQ(l[J("base_y")].acceleration, 0.5);
  EXPECT_EQ(l[J("base_yaw")].acceleration, 1.0);
  EXPECT_EQ(l[J("joint_2")].lower, Model().joint(J("joint_2")).lower);

  // The streamer keeps to them: base_x never accelerates faster than 0.5 m/s^2.
  SimBackend sim(Model());
  Recording rec(sim);
  auto o = Fast();
  o.limits = l;
  Streamer st(Model(), rec, o);
  const auto r = st.Run(MinJerk(Zeros(), Goal(), 2.0));
  EXPECT_NE(r.status, ExecutionStatus::kRefused) << r.message;
  for (std::size_t k = 0; k + 1 < rec.cmds.size(); ++k) {
    ASSERT_LE(std::abs(rec.cmds[k].acceleration[J("base_x")]), 0.5 * (1 + 1e-6)) << k;
    ASSERT_LE(std::abs(rec.cmds[k].acceleration[J("joint_1")]), 2.0 * (1 + 1e-6)) << k;
    ASSERT_LE(std::abs(rec.cmds[k].velocity[J("base_x")]), 0.3 * (1 + 1e-9)) << k;
  }
}

TEST(Limits, ValidateReportsEveryProblemAtOnce) {
  LimitConfig c;
  c.default_acceleration = std::nan("");
  c.acceleration["joint_9"] = 1.0;
  c.acceleration["joint_1"] = -1.0;
  c.velocity["joint_2"] = 100.0;  // above the URDF's 1.3963
  c.base.linear_velocity = INFINITY;
  const auto p = c.Validate(Model());
  EXPECT_EQ(p.size(), 5u);
  std::string all;
  for (const auto& x : p) all += x + "\n";
  for (const char* w : {"default_acceleration", "joint_9", "joint_1", "joint_2", "linear_velocity"})
    EXPECT_NE(all.find(w), std::string::npos) << w << " in\n" << all;
  EXPECT_THROW(ResolveLimits(Model(), c), Error);
  // A NaN in a resolved table is refused by the streamer too.
  auto l = ResolveLimits(Model(), LimitConfig{});
  l[0].acceleration = std::nan("");
  SimBackend sim(Model());
  auto o = Fast();
  o.limits = l;
  EXPECT_THROW(Streamer(Model(), sim, o), Error);
}

TEST(BaseTracking, FeedForwardPlusFeedbackInTheBodyFrameWithinLimits) {
  BaseTrackingGains g;
  g.k_xy = 2;
  g.k_yaw = 1;
  BaseLimits lim;
  lim.linear_velocity = 1;
  lim.linear_acceleration = 1000;
  lim.angular_acceleration = 1000;
  // On the path, heading +y (yaw 90 deg), asked to move +y at 0.2 m/s: body-frame forward.
  Pose2 m{0, 0, M_PI / 2};
  auto t = TrackBase(m, m, Twist2{0, 0.2, 0}, g, lim, Twist2{}, 0.002);
  EXPECT_NEAR(t.vx, 0.2, 1e-12);
  EXPECT_NEAR(t.vy, 0.0, 1e-12);
  EXPECT_NEAR(t.wz, 0.0, 1e-12);
  // Behind by 0.05 m in x (world) while heading +y: the correction is to the body's right (-y).
  t = TrackBase(m, Pose2{0.05, 0, M_PI / 2}, Twist2{}, g, lim, Twist2{}, 0.002);
  EXPECT_NEAR(t.vx, 0.0, 1e-12);
  EXPECT_NEAR(t.vy, -0.1, 1e-12);
  // Yaw error wraps: desired -179 deg from +179 deg is +2 deg, not -358.
  t = TrackBase(Pose2{0, 0, M_PI - 0.0175}, Pose2{0, 0, -M_PI + 0.0175}, Twist2{}, g, lim, Twist2{}, 0.002);
  EXPECT_NEAR(t.wz, 0.035, 1e-9);
  // Limits: speed capped keeping the direction; acceleration from the previous command.
  lim.linear_velocity = 0.5;
  t = TrackBase(m, Pose2{3, 4, M_PI / 2}, Twist2{}, g, lim, Twist2{0.4, -0.3, 0}, 0.002);
  EXPECT_NEAR(std::hypot(t.vx, t.vy), 0.5, 1e-9);
  lim.linear_acceleration = 1;
  t = TrackBase(m, Pose2{3, 4, M_PI / 2}, Twist2{}, g, lim, Twist2{}, 0.01);
  EXPECT_LE(std::abs(t.vx), 0.01 + 1e-12);
  EXPECT_LE(std::abs(t.vy), 0.01 + 1e-12);
  // A closed loop converges: integrate a unicycle-free holonomic base.
  Pose2 p{0.3, -0.2, 0.5};
  Twist2 prev{};
  lim = BaseLimits{};
  for (int k = 0; k < 2000; ++k) {
    prev = TrackBase(p, Pose2{}, Twist2{}, g, lim, prev, 0.005);
    const double c = std::cos(p.yaw), s = std::sin(p.yaw);
    p.x += (c * prev.vx - s * prev.vy) * 0.005;
    p.y += (s * prev.vx + c * prev.vy) * 0.005;
    p.yaw += prev.wz * 0.005;
  }
  EXPECT_NEAR(p.x, 0, 1e-4);
  EXPECT_NEAR(p.y, 0, 1e-4);
  EXPECT_NEAR(p.yaw, 0, 1e-4);
  // Turning at the speed cap: the per-axis acceleration step must not lengthen the vector
  // (found by the ros2 safety test once transfers ran at the limits: |v| 0.50003 > 0.5).
  lim = BaseLimits{};
  lim.linear_velocity = 0.5;
  lim.linear_acceleration = 1.0;
  prev = Twist2{0.5, 0.0, 0.0};
  const Pose2 o{0, 0, 0};
  for (int k = 0; k < 500; ++k) {
    const double a = 0.01 * k;  // the desired direction turns
    prev = TrackBase(o, o, Twist2{0.5 * std::cos(a), 0.5 * std::sin(a), 0}, g, lim, prev, 0.002);
    ASSERT_LE(std::hypot(prev.vx, prev.vy), 0.5 + 1e-12) << k;
  }
}

}  // namespace
}  // namespace sweep::bridge
