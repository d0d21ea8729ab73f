#include "sweep/bridge/streamer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include "sweep/bridge/command.h"
#include "sweep/core/check.h"

namespace sweep::bridge {

namespace {

using Clock = std::chrono::steady_clock;
using Dof = std::array<double, robot::kMaxDof>;

std::string Join(const std::vector<std::string>& v, std::size_t max_items = 12) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < max_items; ++i) s += (i ? "; " : "") + v[i];
  if (v.size() > max_items) s += fmt::format("; ... ({} problems in all)", v.size());
  return s;
}

const char* Unit(const robot::Joint& j) {
  return j.type == robot::JointType::kPrismatic ? "m" : "rad";
}

/// A 1 us histogram of durations (allocated once, before the loop).
class Histogram {
 public:
  explicit Histogram(std::size_t bins) : h_(bins, 0) {}
  void Add(double us) {
    if (!(us >= 0)) us = 0;
    max_ = std::max(max_, us);
    const std::size_t b = std::min(static_cast<std::size_t>(us), h_.size() - 1);
    ++h_[b];
    ++n_;
  }
  std::int64_t count() const { return n_; }
  double max() const { return max_; }
  /// Upper edge of the bin holding quantile p (at most the exact maximum).
  double Quantile(double p) const {
    if (n_ == 0) return 0;
    const auto need = static_cast<std::int64_t>(std::ceil(p * static_cast<double>(n_)));
    std::int64_t c = 0;
    for (std::size_t b = 0; b < h_.size(); ++b) {
      c += h_[b];
      if (c >= std::max<std::int64_t>(need, 1)) return std::min(static_cast<double>(b) + 1.0, max_);
    }
    return max_;
  }
  const std::vector<std::int64_t>& bins() const { return h_; }

 private:
  std::vector<std::int64_t> h_;
  std::int64_t n_ = 0;
  double max_ = 0;
};

}  // namespace

std::string_view ToString(ExecutionStatus s) {
  switch (s) {
    case ExecutionStatus::kCompleted: return "completed";
    case ExecutionStatus::kNotSettled: return "not_settled";
    case ExecutionStatus::kFault: return "fault";
    case ExecutionStatus::kCancelled: return "cancelled";
    case ExecutionStatus::kEstopped: return "estopped";
    case ExecutionStatus::kSourceLost: return "source_lost";
    case ExecutionStatus::kBackendLost: return "backend_lost";
    case ExecutionStatus::kRefused: return "refused";
  }
  return "refused";
}

std::vector<std::string> StreamerOptions::Validate() const {
  std::vector<std::string> p;
  if (!(rate_hz >= 1 && rate_hz <= 10000))
    p.push_back(fmt::format("rate_hz must be in [1, 10000], got {}", rate_hz));
  if (!(start_tolerance > 0) || !std::isfinite(start_tolerance))
    p.push_back(fmt::format("start_tolerance must be > 0, got {}", start_tolerance));
  if (watchdog_periods < 1)
    p.push_back(fmt::format("watchdog_periods must be >= 1, got {}", watchdog_periods));
  if (backend_periods < 1)
    p.push_back(fmt::format("backend_periods must be >= 1, got {}", backend_periods));
  if (!(progress_rate_hz > 0) || !std::isfinite(progress_rate_hz))
    p.push_back(fmt::format("progress_rate_hz must be > 0, got {}", progress_rate_hz));
  if (!(record_rate_hz > 0 && record_rate_hz <= rate_hz))
    p.push_back(fmt::format("record_rate_hz must be in (0, rate_hz = {}], got {}", rate_hz,
                            record_rate_hz));
  if (!(goal_tolerance > 0) || !std::isfinite(goal_tolerance))
    p.push_back(fmt::format("goal_tolerance must be > 0, got {}", goal_tolerance));
  if (!(settle_s >= 0) || !std::isfinite(settle_s))
    p.push_back(fmt::format("settle_s must be >= 0, got {}", settle_s));
  return p;
}

Streamer::Streamer(const robot::RobotModel& model, RobotBackend& backend, StreamerOptions options)
    : model_(model), backend_(backend), options_(std::move(options)) {
  const auto problems = options_.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "invalid streamer options: {}", Join(problems));
  SWEEP_THROW_UNLESS(model.num_joints() > 0 && model.num_joints() <= robot::kMaxDof,
                     "robot '{}' has {} joints, the bridge streams 1..{}", model.name(),
                     model.num_joints(), robot::kMaxDof);
  const auto& names = backend.joint_names();
  SWEEP_THROW_UNLESS(names == model.joint_names(),
                     "backend '{}' has joints [{}], robot '{}' has [{}]", backend.name(),
                     fmt::join(names, ", "), model.name(), fmt::join(model.joint_names(), ", "));
  if (!options_.limits.empty()) {
    SWEEP_THROW_UNLESS(options_.limits.size() == static_cast<std::size_t>(model.num_joints()),
                       "limits for {} joints, robot '{}' has {}", options_.limits.size(), model.name(),
                       model.num_joints());
    auto lp = ValidateLimits(options_.limits);
    for (int i = 0; i < model.num_joints(); ++i)
      if (options_.limits[static_cast<std::size_t>(i)].name != model.joint(i).name)
        lp.push_back(fmt::format("limit {} is for '{}', the robot's joint {} is '{}'", i,
                                 options_.limits[static_cast<std::size_t>(i)].name, i, model.joint(i).name));
    SWEEP_THROW_UNLESS(lp.empty(), "invalid limits: {}", Join(lp));
  }
  const double ts = backend.time_scale();
  SWEEP_THROW_UNLESS(ts >= 1 && std::isfinite(ts), "backend '{}' time scale must be >= 1, got {}",
                     backend.name(), ts);
}

std::vector<std::string> Streamer::Check(const motion::Trajectory& traj) const {
  std::vector<std::string> p;
  if (traj.points.empty()) p.push_back("trajectory has no points");
  auto more = motion::ValidateTrajectory(traj, model_);
  p.insert(p.end(), more.begin(), more.end());
  return p;
}

ExecutionResult Streamer::Run(const motion::Trajectory& traj, const StreamHooks& hooks) {
  const auto problems = Check(traj);
  SWEEP_THROW_UNLESS(problems.empty(), "trajectory refused: {}", Join(problems));

  const int n = model_.num_joints();
  const auto nz = static_cast<std::size_t>(n);
  const std::size_t K = traj.points.size();
  const double period_s = 1.0 / options_.rate_hz;
  const double dt = period_s * backend_.time_scale();  // robot time per tick
  const double t0 = traj.points.front().t;
  const double D = traj.points.back().t - t0;

  ExecutionResult r;
  r.joints = model_.joint_names();
  r.duration_s = D;
  r.loop.nominal_period_us = period_s * 1e6;

  // --- Everything the loop touches is allocated here. ---
  std::vector<double> T(K), Q(K * nz);
  for (std::size_t k = 0; k < K; ++k) {
    T[k] = traj.points[k].t;
    for (std::size_t i = 0; i < nz; ++i) Q[k * nz + i] = traj.points[k].q[i];
  }
  const MonotoneCubic path(std::move(T), std::move(Q), n);
  std::vector<JointLimit> lim = options_.limits;
  if (lim.empty())
    for (int i = 0; i < n; ++i) {
      const auto& j = model_.joint(i);
      lim.push_back(JointLimit{j.name, j.lower, j.upper, j.velocity, j.acceleration});
    }
  const auto ticks_for = [&](double s) { return static_cast<std::int64_t>(std::ceil(s / dt)); };
  double max_stop_s = 0;
  for (const JointLimit& l : lim) max_stop_s = std::max(max_stop_s, l.velocity / l.acceleration);
  const std::int64_t max_ticks = ticks_for(D) + ticks_for(options_.settle_s) +
                                 ticks_for(max_stop_s) + 8;
  // Performed samples: one at the first tick at or after each 1/record_rate_hz of robot time.
  const double record_dt = 1.0 / options_.record_rate_hz;
  const std::int64_t record_every =
      std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(record_dt / dt)));
  double next_record_t = 0;
  const std::int64_t progress_every =
      std::max<std::int64_t>(1, std::llround(options_.rate_hz / options_.progress_rate_hz));
  r.samples.reserve(static_cast<std::size_t>(max_ticks / record_every + 4));
  const auto hist_bins = static_cast<std::size_t>(std::min(4 * r.loop.nominal_period_us + 1000, 2e6));
  Histogram periods(hist_bins), late(hist_bins);

  JointStateSample meas;
  JointCommandSample cmd;
  cmd.n = n;
  cmd.dt_s = dt;
  Dof q_cmd{}, v_cmd{}, decel{};
  Dof goal{};
  for (int i = 0; i < n; ++i) goal[i] = path.position(K - 1, i);

  const auto finish_refused = [&](Status code, std::string msg) {
    r.status = ExecutionStatus::kRefused;
    r.code = code;
    r.message = std::move(msg);
    return r;
  };

  // --- Start-state check. ---
  if (hooks.estop && hooks.estop->load()) {
    r.status = ExecutionStatus::kEstopped;
    r.code = Status::kUnavailable;
    r.message = "e-stop engaged: not started";
    r.stop_tick = 0;
    return r;
  }
  if (!backend_.Read(meas) || meas.n != n)
    return finish_refused(Status::kUnavailable,
                          fmt::format("backend '{}' gives no joint state: {}", backend_.name(), backend_.Diagnose()));
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(meas.position[i]))
      return finish_refused(Status::kUnavailable,
                            fmt::format("backend '{}' reports a non-finite position of {} ({}): not started",
                                        backend_.name(), model_.joint(i).name, meas.position[i]));
  {
    int worst = -1;
    double worst_d = 0;
    for (int i = 0; i < n; ++i) {
      const double d = std::abs(meas.position[i] - path.position(0, i));
      if (!(d <= worst_d) || worst < 0) {
        worst = i;
        worst_d = d;
      }
    }
    if (!(worst_d <= options_.start_tolerance)) {
      const auto& j = model_.joint(worst);
      return finish_refused(
          Status::kInvalidArgument,
          fmt::format("start state: {} is at {:.4f} {}, the trajectory starts at {:.4f}: {:.4f} {} "
                      "apart (tolerance {} {})",
                      j.name, meas.position[worst], Unit(j), path.position(0, worst),
                      worst_d, Unit(j), options_.start_tolerance, Unit(j)));
    }
  }
  for (int i = 0; i < n; ++i) q_cmd[i] = meas.position[i];  // continue from where the robot is

  // --- The loop: no allocation from here to its end. ---
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
  Clock::time_point next = Clock::now() + period, prev_wake{};
  std::size_t seg = 0;
  int silent = 0, no_state = 0;
  bool stopping = false;
  double settle_elapsed = 0, err = 0;
  std::int64_t k = 0;
  ExecutionStatus status = ExecutionStatus::kCompleted;
  bool done = false;

  // A fault seen in the loop (formatted after it: no allocation inside).
  enum class FaultSource { kNone, kBackendPosition, kBackendVelocity, kCommand } fault = FaultSource::kNone;
  int fault_joint = -1;
  double fault_value = 0;
  ExecutionStatus stop_cause = ExecutionStatus::kCancelled;

  const auto stamp = [&] {
    cmd.seq = static_cast<std::uint64_t>(k);
    cmd.stamp_ns = SteadyNowNs();
  };
  // Sends cmd.position; velocity and acceleration are the step's, so the limits hold on exactly
  // what is sent.
  const auto send = [&] {
    double vr = 0, ar = 0;
    for (int i = 0; i < n; ++i) {
      const double v = (cmd.position[i] - q_cmd[i]) / dt;
      cmd.acceleration[i] = (v - v_cmd[i]) / dt;
      cmd.velocity[i] = v;
      vr = std::max(vr, std::abs(v) / lim[static_cast<std::size_t>(i)].velocity);
      ar = std::max(ar, std::abs(cmd.acceleration[i]) / lim[static_cast<std::size_t>(i)].acceleration);
      q_cmd[i] = cmd.position[i];
      v_cmd[i] = v;
    }
    cmd.hold = false;
    r.max_command_velocity_ratio = std::max(r.max_command_velocity_ratio, vr);
    r.max_command_acceleration_ratio = std::max(r.max_command_acceleration_ratio, ar);
    stamp();
    backend_.Write(cmd);
  };
  // An immediate hold (e-stop, lost source or backend): position `at`, zero velocity, without
  // regard to the acceleration limit (ros2_control's joint trajectory controller does the same).
  const auto hold = [&](const Dof& at) {
    for (int i = 0; i < n; ++i) {
      cmd.position[i] = at[i];
      cmd.velocity[i] = 0;
      cmd.acceleration[i] = 0;
      q_cmd[i] = at[i];
      v_cmd[i] = 0;
    }
    cmd.hold = true;
    stamp();
    backend_.Write(cmd);
  };
  // Ends the loop's motion at once: hold at `at`, record why and when (the caller breaks).
  const auto halt = [&](const Dof& at, ExecutionStatus why) {
    hold(at);
    status = why;
    r.stop_tick = k;
    r.stop_stamp_ns = SteadyNowNs();
  };
  // Whatever ends Run from here by an exception (a hook, the backend, the loop's bound), the
  // robot gets a hold at the last command on the way out, never a stale velocity.
  struct HoldOnUnwind {
    std::function<void()> hold;
    bool armed = true;
    ~HoldOnUnwind() {
      if (!armed) return;
      try {
        hold();
      } catch (...) {
      }
    }
  } unwind_guard{[&] { hold(q_cmd); }};
  // True when every commanded position is finite; else the fault is recorded.
  const auto command_finite = [&] {
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(cmd.position[i])) {
        fault = FaultSource::kCommand;
        fault_joint = i;
        fault_value = cmd.position[i];
        return false;
      }
    return true;
  };

  for (;; ++k) {
    if (options_.pace) std::this_thread::sleep_until(next);
    const Clock::time_point now = Clock::now();
    if (options_.pace) {
      const double late_us = std::chrono::duration<double, std::micro>(now - next).count();
      late.Add(late_us);
      if (now - next > period) {
        ++r.loop.overruns;
        next = now;  // do not burst to catch up
      }
    }
    if (k > 0) periods.Add(std::chrono::duration<double, std::micro>(now - prev_wake).count());
    else r.start_stamp_ns = SteadyNowNs();
    prev_wake = now;
    next += period;

    // Measured state (a missed read keeps the previous one).
    bool have_state = backend_.Read(meas) && meas.n == n;
    // No bad number reaches a motor: a non-finite measurement stops the robot at once.
    if (have_state) {
      for (int i = 0; i < n && fault == FaultSource::kNone; ++i) {
        if (!std::isfinite(meas.position[i])) {
          fault = FaultSource::kBackendPosition;
          fault_joint = i;
          fault_value = meas.position[i];
        } else if (!std::isfinite(meas.velocity[i])) {
          fault = FaultSource::kBackendVelocity;
          fault_joint = i;
          fault_value = meas.velocity[i];
        }
      }
      if (fault != FaultSource::kNone) {
        halt(q_cmd, ExecutionStatus::kFault);
        ++k;
        break;
      }
    }
    // Emergency stop wins over everything: hold where the robot is, now.
    if (hooks.estop && hooks.estop->load(std::memory_order_relaxed)) {
      Dof at{};
      for (int i = 0; i < n; ++i)
        at[i] = have_state ? std::clamp(meas.position[i], lim[static_cast<std::size_t>(i)].lower,
                                        lim[static_cast<std::size_t>(i)].upper)
                           : q_cmd[i];
      halt(at, ExecutionStatus::kEstopped);
      ++k;
      break;
    }
    if (have_state) {
      no_state = 0;
    } else {
      ++r.missed_reads;
      if (++no_state >= options_.backend_periods) {
        halt(q_cmd, ExecutionStatus::kBackendLost);
        ++k;
        break;
      }
    }
    err = 0;
    for (int i = 0; i < n; ++i) err = std::max(err, std::abs(meas.position[i] - q_cmd[i]));
    r.max_tracking_error = std::max(r.max_tracking_error, err);

    // Watchdog: the source silent for watchdog_periods consecutive ticks -> controlled stop. A
    // controlled stop under way needs nothing from the source and is not interrupted.
    bool source_lost = false;
    if (hooks.source_alive && !stopping) {
      silent = hooks.source_alive() ? 0 : silent + 1;
      source_lost = silent >= options_.watchdog_periods;
    }
    // Cancel (or a lost source): a synchronised stop, every joint at (at most) its
    // acceleration limit, so the robot stays on its current path direction in joint space.
    if (!stopping && (source_lost || hooks.cancel.cancelled())) {
      stopping = true;
      stop_cause = source_lost ? ExecutionStatus::kSourceLost : ExecutionStatus::kCancelled;
      r.stop_tick = k;
      r.stop_stamp_ns = SteadyNowNs();
      StopDecelerations(lim, v_cmd.data(), n, decel.data());
    }

    if (stopping) {
      bool at_rest = true;
      for (int i = 0; i < n; ++i) {
        const JointCommand c = StopStep(lim[static_cast<std::size_t>(i)], q_cmd[i], v_cmd[i], decel[i], dt);
        at_rest &= c.v == 0;
        r.clamps.position += c.position_clamped;
        cmd.position[i] = c.q;
      }
      if (!command_finite()) {
        halt(q_cmd, ExecutionStatus::kFault);
        ++k;
        break;
      }
      send();
      if (at_rest) {
        status = stop_cause;
        done = true;
      }
    } else {
      // Desired state at the trajectory time this command stands for.
      const double tau = std::min(static_cast<double>(k + 1) * dt, D);
      r.t_reached = tau;
      const double ta = t0 + tau;
      seg = path.Segment(ta, seg);
      const bool settling = static_cast<double>(k + 1) * dt >= D;
      for (int i = 0; i < n; ++i) {
        double qd = goal[i], vd = 0;
        if (K > 1 && !settling) path.Sample(seg, ta, i, &qd, &vd);
        // Limits on every command (command.h). The step's velocity is what is sent.
        const JointCommand c = LimitStep(lim[static_cast<std::size_t>(i)], q_cmd[i], v_cmd[i], qd, vd, dt);
        r.clamps.position += c.position_clamped;
        r.clamps.velocity += c.velocity_limited;
        r.clamps.acceleration += c.acceleration_limited;
        cmd.position[i] = c.q;
      }
      if (!command_finite()) {
        halt(q_cmd, ExecutionStatus::kFault);
        ++k;
        break;
      }
      send();
      if (settling) {
        settle_elapsed += dt;
        double ge = 0, gc = 0;
        for (int i = 0; i < n; ++i) {
          ge = std::max(ge, std::abs(meas.position[i] - goal[i]));
          gc = std::max(gc, std::abs(q_cmd[i] - goal[i]) + std::abs(v_cmd[i]) * dt);
        }
        if (ge <= options_.goal_tolerance && gc <= 1e-12) {
          status = ExecutionStatus::kCompleted;
          done = true;
        } else if (settle_elapsed > options_.settle_s) {
          status = ExecutionStatus::kNotSettled;
          done = true;
        }
      }
    }

    const double t_meas = static_cast<double>(k) * dt;
    if (t_meas >= next_record_t - 1e-9 * dt && r.samples.size() < r.samples.capacity()) {
      next_record_t += record_dt;
      PerformedSample& ps = r.samples.emplace_back();
      ps.t = t0 + t_meas;
      for (int i = 0; i < n; ++i) ps.q[i] = meas.position[i];
      ps.tracking_error = err;
    }
    if (hooks.on_progress && k % progress_every == 0)
      hooks.on_progress(Progress{D > 0 ? r.t_reached / D : 1.0, t0 + r.t_reached, err, k});
    if (done) {
      ++k;
      break;
    }
    SWEEP_CHECK_MSG(k < 4 * max_ticks + 1000, "streaming loop ran past its bound");
  }

  // --- After the loop. ---
  // The last command is always a hold at rest: a backend with velocity-controlled joints (a
  // base on cmd_vel) must not keep the last tracking velocity once nobody sends commands.
  if (status == ExecutionStatus::kCompleted || status == ExecutionStatus::kNotSettled ||
      status == ExecutionStatus::kCancelled || status == ExecutionStatus::kSourceLost) {
    hold(q_cmd);
    ++k;
  }
  unwind_guard.armed = false;
  r.ticks = k;
  r.status = status;
  bool final_ok = backend_.Read(meas) && meas.n == n;
  for (int i = 0; final_ok && i < n; ++i) final_ok = std::isfinite(meas.position[i]);
  int worst_goal_joint = 0;
  if (final_ok) {
    PerformedSample& ps = r.samples.emplace_back();
    ps.t = t0 + static_cast<double>(k) * dt;
    double e2 = 0;
    for (int i = 0; i < n; ++i) {
      ps.q[i] = meas.position[i];
      e2 = std::max(e2, std::abs(meas.position[i] - q_cmd[i]));
      if (std::abs(meas.position[i] - goal[i]) > r.final_error) {
        r.final_error = std::abs(meas.position[i] - goal[i]);
        worst_goal_joint = i;
      }
    }
    ps.tracking_error = e2;
  }
  if (r.status == ExecutionStatus::kCompleted && r.final_error > options_.goal_tolerance)
    r.status = status = ExecutionStatus::kNotSettled;  // the last measurement decides
  if (r.status == ExecutionStatus::kCompleted || r.status == ExecutionStatus::kNotSettled) r.t_reached = D;
  switch (status) {
    case ExecutionStatus::kCompleted:
      r.code = Status::kOk;
      r.message = fmt::format("completed: {} ticks, final error {:.2e}", k, r.final_error);
      break;
    case ExecutionStatus::kNotSettled: {
      const int worst = worst_goal_joint;
      r.code = Status::kInfeasible;
      r.message = fmt::format("did not settle at the goal within {} s: {} is {:.2e} {} from it (goal tolerance {})",
                              options_.settle_s, model_.joint(worst).name, r.final_error,
                              Unit(model_.joint(worst)), options_.goal_tolerance);
      break;
    }
    case ExecutionStatus::kFault: {
      r.code = Status::kUnavailable;
      const std::string joint = fault_joint >= 0 ? model_.joint(fault_joint).name : "?";
      const char* what = fault == FaultSource::kBackendPosition   ? "measured position"
                         : fault == FaultSource::kBackendVelocity ? "measured velocity"
                                                                  : "commanded position";
      const std::string source = fault == FaultSource::kCommand ? "the trajectory interpolation"
                                                                 : fmt::format("backend '{}'", backend_.name());
      r.message = fmt::format("stopped: non-finite {} of {} ({}) from {} at tick {} (t = {:.3f} s): held the last "
                              "good command",
                              what, joint, fault_value, source, r.stop_tick, t0 + r.t_reached);
      break;
    }
    case ExecutionStatus::kCancelled:
      r.code = Status::kCancelled;
      r.message = fmt::format("cancelled at t = {:.3f} s: decelerated to rest in {} ticks",
                              t0 + r.t_reached, k - r.stop_tick);
      break;
    case ExecutionStatus::kEstopped:
      r.code = Status::kUnavailable;
      r.message = fmt::format("e-stop at tick {} (t = {:.3f} s): held at the measured position",
                              r.stop_tick, t0 + r.t_reached);
      break;
    case ExecutionStatus::kSourceLost:
      r.code = Status::kCancelled;
      r.message = fmt::format("stopped: the trajectory source went silent at tick {} (t = {:.3f} s): "
                              "decelerated to rest in {} ticks",
                              r.stop_tick, t0 + r.t_reached, k - r.stop_tick);
      break;
    case ExecutionStatus::kBackendLost:
      r.code = Status::kUnavailable;
      r.message = fmt::format("stopped: backend '{}' gave no joint state for {} periods at tick {} ({}): held "
                              "the last command",
                              backend_.name(), options_.backend_periods, r.stop_tick, backend_.Diagnose());
      break;
    case ExecutionStatus::kRefused:
      break;
  }

  // Loop statistics.
  r.loop.ticks = k;
  r.loop.period_median_us = periods.Quantile(0.5);
  r.loop.period_p99_us = periods.Quantile(0.99);
  r.loop.period_max_us = periods.max();
  {
    // |period - nominal| from the period histogram (bin centres), exact maximum separately.
    Histogram jit(hist_bins);
    const auto& b = periods.bins();
    for (std::size_t i = 0; i < b.size(); ++i)
      for (std::int64_t c = 0; c < b[i]; ++c)
        jit.Add(std::abs(static_cast<double>(i) + 0.5 - r.loop.nominal_period_us));
    r.loop.jitter_median_us = jit.Quantile(0.5);
    r.loop.jitter_p99_us = jit.Quantile(0.99);
    r.loop.jitter_max_us = periods.count() ? std::max(std::abs(periods.max() - r.loop.nominal_period_us),
                                                      jit.max())
                                           : 0;
  }
  r.loop.wake_late_p99_us = late.Quantile(0.99);
  r.loop.wake_late_max_us = late.max();
  return r;
}

motion::Trajectory PerformedTrajectory(const ExecutionResult& result,
                                       const motion::Trajectory& planned) {
  motion::Trajectory t;
  t.robot = planned.robot;
  t.mode = planned.mode;
  t.ee = planned.ee;
  t.joints = result.joints;
  t.points.reserve(result.samples.size());
  for (const auto& s : result.samples) {
    if (!t.points.empty() && !(s.t > t.points.back().t)) continue;
    motion::TrajectoryPoint p;
    p.t = s.t;
    p.q.assign(s.q.begin(), s.q.begin() + static_cast<std::ptrdiff_t>(result.joints.size()));
    t.points.push_back(std::move(p));
  }
  return t;
}

}  // namespace sweep::bridge
