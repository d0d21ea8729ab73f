#pragma once
// Robot-level topics: joint states (rt/<robot>/joint_states, BEST_EFFORT, KEEP_LAST 1) and the
// emergency stop (rt/<robot>/estop, RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1: a bridge that
// joins while a publisher that engaged the stop still runs sees it at once; the monitor keeps
// the last state after its publisher leaves).

#include <memory>
#include <optional>
#include <string>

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

/// Engages or releases the emergency stop of `robot` (any authorised client may).
class EstopPublisher {
 public:
  EstopPublisher(Participant& participant, const std::string& robot);
  ~EstopPublisher();
  void Publish(bool engaged, const std::string& source);
  /// Waits up to `timeout_s` until a bridge of this robot reads the topic.
  bool WaitForBridge(double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class EstopMonitor {
 public:
  EstopMonitor(Participant& participant, const std::string& robot);
  ~EstopMonitor();
  /// True while the newest sample from any source says engaged. Non-blocking.
  bool Engaged(std::string* source = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::transport
