// The pipeline services (docs/interfaces.md#dds) on both sides: typed requests, replies that
// carry the stored id and the contract document. Long jobs are actions: the client listens to
// the goal's feedback and sends Cancel when its token is set.
#include "client_impl.h"
#include "convert.h"
#include "host_impl.h"

namespace sweep::transport {

using namespace detail;

namespace {

template <typename Req, typename Args>
void AddDocumentService(ServiceHost::Impl& impl, const std::string& service, bool action,
                        ServiceHost::DocumentHandler<Args> fn) {
  impl.Add<Req, sweep_v1_DocumentReply>(
      service,
      [fn = std::move(fn)](const Req& rq, sweep_v1_DocumentReply& rep, CallContext& ctx) {
        rep.document = DupString("");
        const Document d = fn(FromIdl(rq), ctx);
        ToIdl(d, rep);
      },
      action);
}

/// Reads an action's feedback topic for one goal.
class FeedbackReader {
 public:
  FeedbackReader(dds_entity_t participant, const std::string& robot, const std::string& service) {
    topic_ = Entity(CreateTopic<sweep_v1_Feedback>(participant, "rt/" + robot + "/" + service + "/feedback"));
    Qos q;
    dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
    reader_ = Entity(Check(dds_create_reader(participant, topic_.get(), q.get(), nullptr),
                           "dds_create_reader(feedback)"));
  }
  void Poll(const std::string& goal, const FeedbackFn& fn) {
    constexpr int kBatch = 8;
    void* bufs[kBatch] = {nullptr};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_take(reader_.get(), bufs, infos, kBatch, kBatch);
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* f = static_cast<const sweep_v1_Feedback*>(bufs[i]);
      if (infos[i].valid_data && goal == f->goal_id) fn(FromIdl(*f));
    }
    dds_return_loan(reader_.get(), bufs, n);
  }

 private:
  Entity topic_, reader_;
};

}  // namespace

void ServiceHost::OnProcessScan(DocumentHandler<ProcessScanArgs> fn) {
  AddDocumentService<sweep_v1_ProcessScanRequest>(*impl_, "ProcessScan", true, std::move(fn));
}
void ServiceHost::OnSelect(DocumentHandler<SelectArgs> fn) {
  AddDocumentService<sweep_v1_SelectRequest>(*impl_, "Select", false, std::move(fn));
}
void ServiceHost::OnCoverage(DocumentHandler<CoverageArgs> fn) {
  AddDocumentService<sweep_v1_CoverageRequest>(*impl_, "Coverage", false, std::move(fn));
}
void ServiceHost::OnMission(DocumentHandler<MissionArgs> fn) {
  AddDocumentService<sweep_v1_MissionRequest>(*impl_, "Mission", true, std::move(fn));
}
void ServiceHost::OnTrajectory(DocumentHandler<TrajectoryArgs> fn) {
  AddDocumentService<sweep_v1_TrajectoryRequest>(*impl_, "Trajectory", true, std::move(fn));
}
void ServiceHost::OnExecute(DocumentHandler<ExecuteArgs> fn) {
  AddDocumentService<sweep_v1_ExecuteRequest>(*impl_, "Execute", true, std::move(fn));
}
void ServiceHost::OnBridgeExecute(DocumentHandler<BridgeExecuteArgs> fn) {
  AddDocumentService<sweep_v1_BridgeExecuteRequest>(*impl_, "BridgeExecute", true, std::move(fn));
}
void ServiceHost::OnGetDocument(DocumentHandler<GetDocumentArgs> fn) {
  AddDocumentService<sweep_v1_GetDocumentRequest>(*impl_, "GetDocument", false, std::move(fn));
}
void ServiceHost::OnStore(DocumentHandler<StoreArgs> fn) {
  AddDocumentService<sweep_v1_StoreRequest>(*impl_, "Store", false, std::move(fn));
}

namespace {

template <typename Req, typename Args>
Expected<Document> CallDocument(ServiceClient& self, const std::string& service, bool action,
                                const Args& args, const JobOptions& o) {
  auto& impl = self.impl();
  Sample<Req> req;
  try {
    ToIdl(args, *req);  // a value that does not fit its bounded field is the caller's error, not a throw
  } catch (const Error& e) {
    return Failure{e.status(), fmt::format("{}: {}", service, e.what())};
  }
  auto& c = impl.Get<Req, sweep_v1_DocumentReply>(service);
  const Deadline d = impl.MakeDeadline(o.timeout_s);
  if (!c.WaitForServer(d)) return impl.Unavailable(service, o.timeout_s);
  std::unique_ptr<FeedbackReader> fb;
  if (action && o.feedback) fb = std::make_unique<FeedbackReader>(impl.env.participant, impl.env.robot, service);
  if (action) {
    // Match the Cancel service before the goal starts, so a cancel needs no discovery later
    // (docs/interfaces.md#safety: the stop begins within 50 ms of the request).
    auto& cancel = impl.Get<sweep_v1_CancelRequest, sweep_v1_CancelReply>("Cancel");
    (void)cancel.WaitForServer(Deadline::In(std::min(2.0, std::max(0.0, d.remaining_s()))));
  }
  const std::uint64_t seq = c.Send(*req, d);
  const std::string goal = GoalId(impl.env.client_id.c_str(), seq);
  // A cancel is resent every 20 ms until the server knows the goal: it travels on another
  // topic than the request and may overtake it.
  bool cancel_found = false;
  int cancel_tries = 0;
  auto next_cancel = std::chrono::steady_clock::now();
  auto on_tick = [&] {
    if (fb) fb->Poll(goal, o.feedback);
    if (action && !cancel_found && o.cancel.cancelled() && std::chrono::steady_clock::now() >= next_cancel) {
      const auto r = self.Cancel(goal, 2.0);
      next_cancel = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
      ++cancel_tries;
      cancel_found = r && *r;
      if (!r) log::Warn("{}: cancel of goal {} not delivered: {}", service, goal, r.failure().message);
      else if (!*r && cancel_tries == 1)
        log::Info("{}: cancel of goal {}: the {} does not know it yet; resending", service, goal, impl.options.peer);
    }
  };
  // Actions with a cancel token look at it every 5 ms; others at the default slice.
  const double slice = action ? 0.005 : 0.05;
  sweep_v1_DocumentReply* rep = c.Wait(seq, req.get(), d, impl.options.retry_s, on_tick, slice);
  if (!rep) return impl.Unavailable(service, o.timeout_s);
  if (fb) fb->Poll(goal, o.feedback);
  Expected<Document> out = rep->result.code == sweep_v1_STATUS_OK
                               ? Expected<Document>(FromIdl(*rep))
                               : Expected<Document>(Failure{static_cast<Status>(rep->result.code),
                                                            Str(rep->result.message)});
  RpcClient<Req, sweep_v1_DocumentReply>::Free(rep);
  return out;
}

}  // namespace

Expected<Document> ServiceClient::ProcessScan(const ProcessScanArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_ProcessScanRequest>(*this, "ProcessScan", true, a, o);
}
Expected<Document> ServiceClient::Select(const SelectArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_SelectRequest>(*this, "Select", false, a, o);
}
Expected<Document> ServiceClient::Coverage(const CoverageArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_CoverageRequest>(*this, "Coverage", false, a, o);
}
Expected<Document> ServiceClient::Mission(const MissionArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_MissionRequest>(*this, "Mission", true, a, o);
}
Expected<Document> ServiceClient::Trajectory(const TrajectoryArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_TrajectoryRequest>(*this, "Trajectory", true, a, o);
}
Expected<Document> ServiceClient::Execute(const ExecuteArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_ExecuteRequest>(*this, "Execute", true, a, o);
}
Expected<Document> ServiceClient::BridgeExecute(const BridgeExecuteArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_BridgeExecuteRequest>(*this, "BridgeExecute", true, a, o);
}
Expected<Document> ServiceClient::GetDocument(const GetDocumentArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_GetDocumentRequest>(*this, "GetDocument", false, a, o);
}
Expected<Document> ServiceClient::Store(const StoreArgs& a, const JobOptions& o) {
  return CallDocument<sweep_v1_StoreRequest>(*this, "Store", false, a, o);
}

}  // namespace sweep::transport
