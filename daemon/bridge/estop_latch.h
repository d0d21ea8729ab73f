#pragma once
// The bridge's latched emergency stop (docs/interfaces.md#safety): kept on disk in the bridge's
// state directory (systemd StateDirectory=), so it survives restarts of the bridge and of
// sweepd; released only by a release command newer than the engage it releases. Engaging sets
// the in-memory flag first (the loop stops at once) and then writes the file; releasing writes
// the file first and clears the flag only once the release is on disk. A state file that
// cannot be read counts as engaged (fail safe).

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>

#include "sweep/transport/robot_io.h"

namespace sweep::daemon {

class EstopLatch {
 public:
  /// Creates `dir` if needed and loads `dir/estop.state`. Throws sweep::Error(kInvalidArgument)
  /// when the directory cannot be created or written (the latch could not be kept).
  explicit EstopLatch(const std::string& dir);

  /// The flag the streaming loop watches.
  const std::atomic<bool>& flag() const { return engaged_; }
  bool engaged() const { return engaged_.load(); }
  /// Applies one command from rt/<robot>/estop and returns the acknowledgement to publish.
  transport::EstopAckInfo Apply(const transport::EstopCommand& command);
  /// When engaged but not yet on disk (a failed write), tries again; true once it is.
  bool RetryPersist();
  /// The current state as an acknowledgement of nothing (published at start).
  transport::EstopAckInfo Current() const;
  /// "engaged by sweepctl@host at 2026-12-16 15:00:01" or "released".
  std::string Describe() const;
  const std::string& path() const { return path_; }

 private:
  bool Save(bool engaged, const std::string& source, std::int64_t stamp_ns, std::string* error);
  std::string dir_, path_;
  std::atomic<bool> engaged_{false};
  mutable std::mutex mu_;
  std::string source_;
  std::int64_t stamp_ns_ = 0;  ///< the command that set the current state (wall clock)
  bool persisted_ = true;
  std::string detail_;
};

}  // namespace sweep::daemon
