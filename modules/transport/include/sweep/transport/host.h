#pragma once
// The server side of sweep's services: register domain-level handlers, then Start().
// Handlers run on a worker pool; Cancel and Status run on a control pool of their own, so
// they never queue behind a long job (docs/interfaces.md#safety). A handler that throws sweep::Error becomes an error reply
// with that status and message, and the host keeps serving.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"
#include "sweep/transport/messages.h"
#include "sweep/transport/participant.h"

namespace sweep::transport {

/// What a handler knows of its request.
struct CallContext {
  std::string client_id;
  std::uint64_t seq = 0;
  std::string service;
  std::string goal_id;              ///< actions only
  StopCondition stop;               ///< the client's deadline; cancel for actions
  std::function<void(const ProgressUpdate&)> feedback;  ///< actions only; no-op otherwise
  void Progress(const ProgressUpdate& u) const {
    if (feedback) feedback(u);
  }
};

struct HostOptions {
  std::string robot = "robot1";
  /// Topic namespace of the services (rq/<ns>/<S>Request); "" = robot. sweep-bridge serves
  /// under "<robot>/bridge" so that its Cancel never shares a topic with sweepd's.
  std::string ns;
  int workers = 4;
  std::size_t reply_cache = 512;    ///< answered requests kept per service for retries
  double match_wait_s = 3.0;        ///< how long a reply waits for the client's reader to match
  std::string spool_dir;            ///< where uploads in progress live (required for uploads)
  double upload_idle_timeout_s = 60;  ///< an upload with no chunk for this long is discarded
  std::uint64_t max_upload_bytes = 4ull << 30;  ///< per upload, and all in progress together
  int max_uploads_per_client = 4;                ///< uploads one client may have in progress
};

/// Upload committed: the bundle file (moved into the spool) and its kind; returns the stored
/// scan id. The callee takes ownership of the file (moves or deletes it).
using UploadCommitFn = std::function<std::string(const std::string& bundle_path,
                                                 const std::string& kind)>;

class ServiceHost {
 public:
  ServiceHost(Participant& participant, const HostOptions& options);
  ~ServiceHost();
  ServiceHost(const ServiceHost&) = delete;
  ServiceHost& operator=(const ServiceHost&) = delete;

  void OnStatus(std::function<StatusInfo(const CallContext&)> fn);
  void OnListPlans(std::function<std::vector<PlanSummary>(const CallContext&)> fn);
  /// Uploads: chunked, CRC-checked, resumable; `fn` is called once the bundle is complete.
  void OnUploadCommit(UploadCommitFn fn);

  /// Pipeline services (docs/interfaces.md#dds). Each handler returns the stored id and the
  /// contract document; it throws sweep::Error for bad input (an error reply with that status).
  /// ProcessScan, Mission, Trajectory and Execute are actions: ctx.stop carries the client's
  /// cancel, ctx.Progress() publishes feedback.
  template <typename Args>
  using DocumentHandler = std::function<Document(const Args&, CallContext&)>;
  void OnProcessScan(DocumentHandler<ProcessScanArgs> fn);
  void OnSelect(DocumentHandler<SelectArgs> fn);
  void OnCoverage(DocumentHandler<CoverageArgs> fn);
  void OnMission(DocumentHandler<MissionArgs> fn);
  void OnTrajectory(DocumentHandler<TrajectoryArgs> fn);
  void OnExecute(DocumentHandler<ExecuteArgs> fn);
  void OnGetDocument(DocumentHandler<GetDocumentArgs> fn);
  void OnStore(DocumentHandler<StoreArgs> fn);
  /// sweep-bridge's side of an execution (an action).
  void OnBridgeExecute(DocumentHandler<BridgeExecuteArgs> fn);

  /// Generic registration used by the per-service files of the daemon (typed on domain
  /// types in host_services.h).
  struct Impl;
  Impl& impl() { return *impl_; }

  /// Creates the DDS entities of every registered service and starts serving.
  void Start();
  /// Stops taking requests, cancels running actions, finishes the queue, joins threads.
  void Stop();

  bool healthy() const;
  std::uint64_t requests_served() const;
  int workers() const;
  /// Uploads in progress (for tests and status).
  std::size_t uploads_in_progress() const;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::transport
