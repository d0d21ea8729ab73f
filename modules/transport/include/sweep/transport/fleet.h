#pragma once
// The fleet topic: every daemon and bridge publishes its RobotStatus (keyed by robot and
// component, RELIABLE + TRANSIENT_LOCAL + KEEP_LAST 1, partition fleet/<robot>, liveliness
// lease); a monitor reading partition fleet/* sees every robot at once, late or not.

#include <memory>
#include <string>
#include <vector>

#include "sweep/transport/messages.h"
#include "sweep/transport/participant.h"

namespace sweep::transport {

class StatusPublisher {
 public:
  /// `lease_s`: liveliness lease; publish at least once per lease (sweepd does at 1 Hz).
  StatusPublisher(Participant& participant, const std::string& robot, const std::string& component,
                  double lease_s = 3.0);
  ~StatusPublisher();
  void Publish(const RobotStatusInfo& status);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class FleetMonitor {
 public:
  explicit FleetMonitor(Participant& participant, const std::string& partition = "fleet/*");
  ~FleetMonitor();
  /// Every (robot, component) seen so far with its last status; waits up to `settle_s` for
  /// discovery first (a late joiner receives the TRANSIENT_LOCAL samples within it).
  std::vector<RobotStatusInfo> Snapshot(double settle_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::transport
