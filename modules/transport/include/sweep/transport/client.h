#pragma once
// The client side of sweep's services (domain types only). Every call waits for the daemon's
// endpoints to match, sends with the remaining patience in the header, retries idempotently,
// and fails with kUnavailable when no daemon answers in time.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"
#include "sweep/transport/bundle.h"
#include "sweep/transport/messages.h"
#include "sweep/transport/participant.h"

namespace sweep::transport {

struct ClientOptions {
  std::string robot = "robot1";
  std::string ns;                 ///< topic namespace; "" = robot ("<robot>/bridge": its bridge)
  std::string peer = "sweepd";    ///< who answers, for messages
  std::string client_id;          ///< "" = NewClientId()
  double timeout_s = 10.0;        ///< default patience of a call
  double retry_s = 1.0;           ///< resend interval while no reply came
};

/// Progress of an upload: bytes acknowledged so far of total.
using UploadProgressFn = std::function<void(std::uint64_t done, std::uint64_t total)>;
using FeedbackFn = std::function<void(const ProgressUpdate&)>;

/// How a pipeline call waits: patience, feedback of actions, and a cancel token that sends
/// Cancel for the running goal when set (Ctrl-C in sweepctl).
struct JobOptions {
  double timeout_s = -1;  ///< <= 0: the client's default
  FeedbackFn feedback;
  CancelToken cancel;
};

class ServiceClient {
 public:
  ServiceClient(Participant& participant, const ClientOptions& options);
  ~ServiceClient();
  ServiceClient(const ServiceClient&) = delete;
  ServiceClient& operator=(const ServiceClient&) = delete;

  const std::string& client_id() const;
  const ClientOptions& options() const;

  Expected<StatusInfo> GetStatus(double timeout_s = -1);
  Expected<std::vector<PlanSummary>> ListPlans(double timeout_s = -1);

  struct UploadOptions {
    std::string kind = "rgbd";      ///< tum | rgbd | cloud
    std::uint32_t chunk_size = 1u << 20;
    int window = 8;                 ///< chunks in flight
    std::string resume_id;          ///< continue an upload that was interrupted
  };
  /// Uploads `bundle` in chunks; returns the stored scan id.
  Expected<std::string> Upload(const std::vector<std::uint8_t>& bundle, const UploadOptions& opt,
                               const UploadProgressFn& progress = {}, double timeout_s = -1);
  /// The same, reading each chunk from `source` as it is sent (a FileBundle: no copy of the file).
  Expected<std::string> Upload(const BundleSource& source, const UploadOptions& opt,
                               const UploadProgressFn& progress = {}, double timeout_s = -1);

  Expected<Document> ProcessScan(const ProcessScanArgs& a, const JobOptions& o = {});
  Expected<Document> Select(const SelectArgs& a, const JobOptions& o = {});
  Expected<Document> Coverage(const CoverageArgs& a, const JobOptions& o = {});
  Expected<Document> Mission(const MissionArgs& a, const JobOptions& o = {});
  Expected<Document> Trajectory(const TrajectoryArgs& a, const JobOptions& o = {});
  Expected<Document> Execute(const ExecuteArgs& a, const JobOptions& o = {});
  Expected<Document> GetDocument(const GetDocumentArgs& a, const JobOptions& o = {});
  Expected<Document> Store(const StoreArgs& a, const JobOptions& o = {});
  /// sweepd -> sweep-bridge of the same robot.
  Expected<Document> BridgeExecute(const BridgeExecuteArgs& a, const JobOptions& o = {});

  /// Asks the daemon to cancel the goal `goal_id` ("<client_id>/<seq>").
  Expected<bool> Cancel(const std::string& goal_id, double timeout_s = -1);

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::transport
