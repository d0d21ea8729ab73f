#include "sweep/client/client.h"

#include "sweep/core/check.h"
#include "sweep/transport/bundle.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/participant.h"

namespace sweep::client {

Client::Client(const Options& options) : options_(options) {
  if (options_.domain < 0) options_.domain = transport::DomainFromEnv(0);
  transport::ParticipantOptions po;
  po.domain = options_.domain;
  po.config = options_.dds_config;
  po.keystore = options_.keystore;
  po.enclave = options_.enclave;
  participant_ = std::make_unique<transport::Participant>(po);
  transport::ClientOptions co;
  co.robot = options_.robot;
  co.timeout_s = options_.timeout_s;
  client_ = std::make_unique<transport::ServiceClient>(*participant_, co);
}

Client::~Client() = default;

const std::string& Client::client_id() const { return client_->client_id(); }

Expected<StatusInfo> Client::Status() { return client_->GetStatus(); }

std::future<Expected<StatusInfo>> Client::StatusAsync() {
  return std::async(std::launch::async, [this] { return client_->GetStatus(); });
}

Expected<std::vector<PlanSummary>> Client::Plans() { return client_->ListPlans(); }

std::vector<RobotStatusInfo> Client::Fleet(double settle_s) {
  std::lock_guard<std::mutex> lock(fleet_mu_);
  if (!fleet_) fleet_ = std::make_unique<transport::FleetMonitor>(*participant_);
  return fleet_->Snapshot(settle_s);
}

Expected<std::string> Client::UploadScan(const std::string& kind, const std::string& path,
                                         const transport::UploadProgressFn& progress) {
  SWEEP_THROW_UNLESS(kind == "tum" || kind == "rgbd" || kind == "cloud",
                     "scan kind must be tum, rgbd or cloud, got '{}'", kind);
  transport::ServiceClient::UploadOptions uo;
  uo.kind = kind;
  if (kind == "cloud") {  // one file: read chunk by chunk as it is sent, never copied whole
    const transport::FileBundle bundle(path);
    return client_->Upload(bundle, uo, progress);
  }
  return client_->Upload(transport::PackDirectory(path), uo, progress);
}

transport::ServiceClient& Client::raw() { return *client_; }
transport::Participant& Client::participant() { return *participant_; }

}  // namespace sweep::client
