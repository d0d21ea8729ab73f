#pragma once
// Cooperative cancellation and deadlines for long calls (docs/design.md#solvers).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>

#include "sweep/core/status.h"

namespace sweep {

/// A shared flag: copies observe the same cancellation.
class CancelToken {
 public:
  CancelToken() : flag_(std::make_shared<std::atomic<bool>>(false)) {}
  void Cancel() const { flag_->store(true, std::memory_order_relaxed); }
  bool cancelled() const { return flag_->load(std::memory_order_relaxed); }

 private:
  std::shared_ptr<std::atomic<bool>> flag_;
};

/// A point on the monotonic clock after which work should stop. Default: never.
class Deadline {
 public:
  using Clock = std::chrono::steady_clock;
  Deadline() : at_(Clock::time_point::max()) {}
  explicit Deadline(Clock::time_point at) : at_(at) {}
  static Deadline In(double seconds) {
    if (!(seconds < 1e9)) return Deadline();
    if (seconds < 0) seconds = 0;  // already passed (and no overflow of the clock for -1e300)
    return Deadline(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(seconds)));
  }
  static Deadline Never() { return Deadline(); }
  bool expired() const { return Clock::now() >= at_; }
  bool never() const { return at_ == Clock::time_point::max(); }
  /// Seconds left (negative once expired; a large number for Never()).
  double remaining_s() const {
    if (never()) return 1e18;
    return std::chrono::duration<double>(at_ - Clock::now()).count();
  }
  Clock::time_point at() const { return at_; }

 private:
  Clock::time_point at_;
};

/// The monotonic clock (CLOCK_MONOTONIC on Linux, the same in every process), ns: for stamps
/// that another process of this host compares with its own (the bridge's stop tick).
inline std::int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// Both stop conditions together, as most long calls take them.
struct StopCondition {
  Deadline deadline;
  CancelToken cancel;
  bool should_stop() const { return cancel.cancelled() || deadline.expired(); }
  /// Why should_stop() said true, as the outcome of the stage it stopped: kCancelled when
  /// cancelled (a cancel wins over a deadline that passed as well), else kTimeLimit.
  Status reason() const { return cancel.cancelled() ? Status::kCancelled : Status::kTimeLimit; }
};

}  // namespace sweep
