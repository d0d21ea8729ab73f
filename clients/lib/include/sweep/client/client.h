#pragma once
// sweep::client: the thin client library of sweepd. Blocking and async calls with timeouts,
// domain types only (never IDL types). One Client = one DDS participant + one client id.

#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sweep/core/expected.h"
#include "sweep/transport/client.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/messages.h"

namespace sweep::client {

using transport::PlanSummary;
using transport::ProgressUpdate;
using transport::RobotStatusInfo;
using transport::StatusInfo;

struct Options {
  int domain = -1;             ///< -1: SWEEP_DOMAIN, else 0
  std::string robot = "robot1";
  double timeout_s = 10.0;     ///< default patience of a call
  std::string dds_config;      ///< Cyclone config (file URI or XML); "" = CYCLONEDDS_URI
  /// DDS Security: keystore (scripts/sweep-keys) and enclave (/sweep/operator, /sweep/viewer);
  /// "" = SWEEP_KEYSTORE / SWEEP_ENCLAVE, and without those no security.
  std::string keystore;
  std::string enclave;
};

class Client {
 public:
  /// Joins the domain. Throws sweep::Error(kUnavailable) when DDS cannot start.
  explicit Client(const Options& options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const Options& options() const { return options_; }
  const std::string& client_id() const;

  Expected<StatusInfo> Status();
  std::future<Expected<StatusInfo>> StatusAsync();
  Expected<std::vector<PlanSummary>> Plans();

  /// Every robot on the domain (daemons and bridges), waiting up to `settle_s` for discovery.
  /// The monitor behind it lives as long as this Client, so a robot seen once and then lost
  /// (its liveliness lease ran out) stays in the list with `alive == false`.
  std::vector<RobotStatusInfo> Fleet(double settle_s = 1.5);

  /// Uploads a scan (`kind` tum|rgbd: a directory; cloud: a file); returns the scan id.
  Expected<std::string> UploadScan(const std::string& kind, const std::string& path,
                                   const transport::UploadProgressFn& progress = {});

  /// The transport-level client, for calls this class does not wrap yet.
  transport::ServiceClient& raw();
  transport::Participant& participant();

 private:
  Options options_;
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::ServiceClient> client_;
  std::mutex fleet_mu_;
  std::unique_ptr<transport::FleetMonitor> fleet_;
};

}  // namespace sweep::client
