#pragma once
// Robot-level topics: joint states (rt/<robot>/joint_states, BEST_EFFORT, KEEP_LAST 1), the
// emergency stop (rt/<robot>/estop, RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1) with the bridge's
// acknowledgement (rt/<robot>/estop_ack), and sweepd's heartbeat of a running execution
// (rt/<robot>/bridge/heartbeat). The bridge latches the e-stop on disk (docs/interfaces.md#safety).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/transport/messages.h"
#include "sweep/transport/participant.h"

namespace sweep::transport {

class JointStatePublisher {
 public:
  JointStatePublisher(Participant& participant, const std::string& robot);
  ~JointStatePublisher();
  void Publish(const JointStateInfo& state);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class JointStateMonitor {
 public:
  JointStateMonitor(Participant& participant, const std::string& robot);
  ~JointStateMonitor();
  /// The newest joint state received so far, if any.
  std::optional<JointStateInfo> Latest();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Engages or releases the emergency stop of `robot` (any authorised client may) and waits for
/// the bridge's acknowledgement.
class EstopPublisher {
 public:
  EstopPublisher(Participant& participant, const std::string& robot);
  ~EstopPublisher();
  /// Publishes and returns the command's stamp (the acknowledgement echoes it).
  std::int64_t Publish(bool engaged, const std::string& source);
  /// Waits up to `timeout_s` until a bridge of this robot reads the topic.
  bool WaitForBridge(double timeout_s);
  /// Waits up to `timeout_s` for the bridge's acknowledgement of the command stamped
  /// `command_stamp_ns`; the ack itself (its `engaged` is the bridge's latched state).
  std::optional<EstopAckInfo> WaitForAck(std::int64_t command_stamp_ns, double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The bridge's side of rt/<robot>/estop: every command in arrival order.
class EstopMonitor {
 public:
  EstopMonitor(Participant& participant, const std::string& robot);
  ~EstopMonitor();
  /// Commands received since the last call (oldest first). Non-blocking.
  std::vector<EstopCommand> Take();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The bridge's latched state on rt/<robot>/estop_ack (TRANSIENT_LOCAL: a late reader sees it).
class EstopAckPublisher {
 public:
  EstopAckPublisher(Participant& participant, const std::string& robot);
  ~EstopAckPublisher();
  void Publish(const EstopAckInfo& ack);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// sweepd's heartbeat of the executions it started (rt/<robot>/bridge/heartbeat). The writer
/// lives as long as the daemon, so the bridge has matched it long before an execution starts;
/// a thread publishes every `period_s` (default 0.02 s = 50 Hz) between Begin and End.
class HeartbeatPublisher {
 public:
  HeartbeatPublisher(Participant& participant, const std::string& robot, double period_s = 0.02);
  ~HeartbeatPublisher();
  HeartbeatPublisher(const HeartbeatPublisher&) = delete;
  HeartbeatPublisher& operator=(const HeartbeatPublisher&) = delete;
  /// Starts beating for `execution` (the first beat is sent before this returns). Once
  /// `cancel` is set, the beats end `cancel_grace_s` later whatever became of the Cancel
  /// request (the bridge then stops on its own within its heartbeat timeout).
  void Begin(const std::string& execution, CancelToken cancel = {}, double cancel_grace_s = 1.0);
  /// Stops beating (the bridge stops a running execution within its heartbeat timeout).
  void End();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The bridge's side: when the heartbeat of an execution was last received.
class HeartbeatMonitor {
 public:
  HeartbeatMonitor(Participant& participant, const std::string& robot);
  ~HeartbeatMonitor();
  /// Seconds since a heartbeat of `execution` was last taken from the reader (steady clock);
  /// +inf if never. Samples are taken by this call, so poll it often (the bridge does, every
  /// control tick): the age is then that of the newest beat within one polling period.
  /// Non-blocking, allocation-free once warmed up; safe from any thread.
  double Age(const std::string& execution);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::transport
