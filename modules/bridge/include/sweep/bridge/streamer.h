#pragma once
// The streaming loop of the bridge (paper pipeline step 5, docs/design.md#pipeline stage 9):
// interpolates a joint trajectory (cubic Hermite, continuous in position and velocity), enforces
// the URDF's limits on every command and sends one command per period to a RobotBackend on the
// monotonic clock, like ros2_control's joint trajectory controller in front of a hardware
// interface.
// A watchdog, an emergency stop and a controlled-stop cancel end it early.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "sweep/bridge/backend.h"
#include "sweep/bridge/limits.h"
#include "sweep/core/cancel.h"
#include "sweep/core/status.h"
#include "sweep/motion/trajectory.h"
#include "sweep/robot/robot_model.h"

namespace sweep::bridge {

struct StreamerOptions {
  double rate_hz = 500;            ///< command rate, Hz (1..10000; 1 kHz capable)
  double start_tolerance = 0.05;   ///< largest |q0 - q_measured| per joint to start, rad or m
  int watchdog_periods = 3;        ///< source silent this many consecutive ticks -> hold, stop (>= 1)
  int backend_periods = 3;         ///< no state from the backend this many ticks -> hold, stop (>= 1)
  double progress_rate_hz = 10;    ///< progress callback rate (wall clock), Hz (> 0)
  double record_rate_hz = 100;     ///< performed-sample rate (robot clock), Hz (> 0, <= rate_hz)
  double goal_tolerance = 2e-3;    ///< after the last point: done once every joint is this close, rad or m
  double settle_s = 1.0;           ///< ... or this much robot time after the last point, s (>= 0)
  bool pace = true;                ///< sleep_until each period; false free-runs (offline replay, tests)
  /// Limits per model joint, in model order (ResolveLimits); empty: the model's own (URDF
  /// position/velocity, the model's acceleration).
  std::vector<JointLimit> limits;
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

/// How an execution ended.
enum class ExecutionStatus {
  kCompleted,    ///< reached the last point and settled within goal_tolerance
  kNotSettled,   ///< reached the end of the trajectory, but not within goal_tolerance of the
                 ///< goal after settle_s (code kInfeasible: exit 3)
  kCancelled,    ///< cancel token: decelerated to rest within the acceleration limits
  kEstopped,     ///< emergency stop: held at the measured position at once (or, engaged
                 ///< before the start, nothing sent)
  kSourceLost,   ///< the trajectory source went silent: controlled stop (as for a cancel)
  kBackendLost,  ///< the backend gave no joint state: held the last command, stopped
  kFault,        ///< a non-finite number (backend state or command): held the last good
                 ///< command, stopped; the message names the joint and the source
  kRefused,      ///< not started: start state too far, or no backend state
};
/// "completed", "not_settled", "cancelled", "estopped", "source_lost", "backend_lost", "fault",
/// "refused".
std::string_view ToString(ExecutionStatus s);

/// Reported about every 1/progress_rate_hz seconds from the loop's thread: keep it short and
/// non-blocking (it runs inside the control period).
struct Progress {
  double fraction = 0;        ///< trajectory time reached / duration, 0..1
  double t = 0;               ///< trajectory time reached, s
  double tracking_error = 0;  ///< max over joints |q_measured - q_commanded|, latest tick, rad or m
  std::int64_t tick = 0;
};

/// What the loop may be told while it runs. All optional.
struct StreamHooks {
  CancelToken cancel;                           ///< controlled stop within the acceleration limits
  const std::atomic<bool>* estop = nullptr;     ///< engaged (true) wins over everything
  /// Asked once per tick: false while the trajectory source (the daemon) is silent. After
  /// watchdog_periods consecutive false answers the loop brings the robot to a controlled stop
  /// (not asked during a controlled stop, which needs nothing from the source). Must not block.
  std::function<bool()> source_alive;
  std::function<void(const Progress&)> on_progress;
};

/// One recorded sample of the performed motion (measured, robot clock).
struct PerformedSample {
  double t = 0;  ///< trajectory time, s from the start of the execution
  std::array<double, robot::kMaxDof> q{};  ///< measured positions, model joint order
  double tracking_error = 0;               ///< as in Progress
};

/// Number of joint-commands changed by each limit (one per joint and tick).
struct ClampCounts {
  std::int64_t position = 0, velocity = 0, acceleration = 0;
  std::int64_t total() const { return position + velocity + acceleration; }
};

/// Loop timing on the steady clock, from a 1 us histogram (no allocation in the loop).
struct LoopStats {
  std::int64_t ticks = 0;
  double nominal_period_us = 0;
  double period_median_us = 0, period_p99_us = 0, period_max_us = 0;
  double jitter_median_us = 0, jitter_p99_us = 0, jitter_max_us = 0;  ///< |period - nominal|
  double wake_late_p99_us = 0, wake_late_max_us = 0;  ///< wake-up after the scheduled instant
  std::int64_t overruns = 0;  ///< ticks that started more than one period late
};

struct ExecutionResult {
  ExecutionStatus status = ExecutionStatus::kRefused;
  Status code = Status::kInternal;  ///< kOk (completed), kInfeasible (not settled), kCancelled
                                    ///< (cancel, source lost), kInvalidArgument (start state),
                                    ///< kUnavailable (backend lost or faulty, e-stop)
  std::string message;              ///< why it ended (names joint and distance on refusal)
  std::vector<std::string> joints;  ///< model joint order
  std::vector<PerformedSample> samples;  ///< decimated to record_rate_hz, robot clock
  double duration_s = 0;            ///< trajectory duration
  double t_reached = 0;             ///< trajectory time reached, s
  double max_tracking_error = 0;    ///< over all ticks, rad or m
  double final_error = 0;           ///< max |q_measured - q_last point| at the end, rad or m
  double max_command_velocity_ratio = 0;      ///< max |v_cmd| / limit over the execution
  double max_command_acceleration_ratio = 0;  ///< max |a_cmd| / limit (the final immediate hold
                                              ///< of e-stop / source or backend loss excluded)
  ClampCounts clamps;
  LoopStats loop;
  std::int64_t ticks = 0;           ///< commands sent
  std::int64_t stop_tick = -1;      ///< tick at which the stop cause was seen (-1: none)
  std::int64_t stop_stamp_ns = 0;   ///< steady clock (CLOCK_MONOTONIC) of that tick, ns (0: none)
  std::int64_t start_stamp_ns = 0;  ///< steady clock of the first tick, ns
  std::int64_t missed_reads = 0;    ///< ticks without a backend state
};

/// Streams trajectories to one backend. The model gives the limits; the backend's joints must be
/// the model's, in the same order. Not thread-safe: one Run at a time (hooks stop it from others).
class Streamer {
 public:
  /// Throws sweep::Error(kInvalidArgument) for invalid options, joint names that differ from the
  /// model's, or more than robot::kMaxDof joints.
  Streamer(const robot::RobotModel& model, RobotBackend& backend, StreamerOptions options = {});

  /// Checks `traj` against the model and the backend, then streams it until it completes or a
  /// hook stops it. Throws sweep::Error(kInvalidArgument) with every reason for a malformed
  /// trajectory: no points, NaN, non-increasing t, wrong joint count or names, positions outside
  /// or speeds beyond the limits. A start state farther than start_tolerance from the first point
  /// is not thrown: the result is kRefused/kInvalidArgument naming the joint and distance.
  /// Everything the loop needs is allocated before the first tick.
  ExecutionResult Run(const motion::Trajectory& traj, const StreamHooks& hooks = {});

  /// The reasons Run would throw for `traj` (empty: acceptable).
  std::vector<std::string> Check(const motion::Trajectory& traj) const;

  const StreamerOptions& options() const { return options_; }

 private:
  const robot::RobotModel& model_;
  RobotBackend& backend_;
  StreamerOptions options_;
};

/// The performed motion as a trajectory (points = the recorded samples, model joints), for the
/// coverage of the performed probe path; robot/mode/ee copied from `planned`.
motion::Trajectory PerformedTrajectory(const ExecutionResult& result,
                                       const motion::Trajectory& planned);

}  // namespace sweep::bridge
