#include <chrono>

#include "convert.h"
#include "host_impl.h"
#include "sweep/core/log.h"

namespace sweep::transport {

using namespace detail;

ServiceHost::ServiceHost(Participant& participant, const HostOptions& options)
    : impl_(std::make_unique<Impl>()) {
  SWEEP_THROW_UNLESS(options.workers >= 1 && options.workers <= 256,
                     "workers must be in [1, 256], got {}", options.workers);
  SWEEP_THROW_UNLESS(!options.robot.empty() && options.robot.size() <= 64,
                     "robot id must be 1..64 characters, got '{}'", options.robot);
  impl_->participant = participant.handle();
  impl_->options = options;
  if (!options.spool_dir.empty()) {
    impl_->spool = std::make_unique<UploadSpool>(options.spool_dir, options.upload_idle_timeout_s,
                                                 options.max_upload_bytes, options.max_uploads_per_client);
  }
  // Cancel for every action of this robot: rq/<robot>/CancelRequest.
  impl_->Add<sweep_v1_CancelRequest, sweep_v1_CancelReply>(
      "Cancel", [this](const sweep_v1_CancelRequest& rq, sweep_v1_CancelReply& rp, CallContext&) {
        const bool found = impl_->goals.Cancel(rq.goal_id);
        if (!found) SetResult(rp, Status::kNotFound, std::string("no goal ") + rq.goal_id + " in progress");
      },
      false, TopicQos{}, TopicQos{}, /*control=*/true);
}

ServiceHost::~ServiceHost() { Stop(); }

void ServiceHost::OnStatus(std::function<StatusInfo(const CallContext&)> fn) {
  impl_->Add<sweep_v1_StatusRequest, sweep_v1_StatusReply>(
      "Status", [this, fn](const sweep_v1_StatusRequest& rq, sweep_v1_StatusReply& rep, CallContext& ctx) {
        StatusInfo s = fn(ctx);
        s.uploads_in_progress = static_cast<std::uint32_t>(uploads_in_progress());
        ToIdl(s, rep);
        rep.nonce = rq.nonce;
      },
      false, TopicQos{}, TopicQos{}, /*control=*/true);
}

void ServiceHost::OnListPlans(std::function<std::vector<PlanSummary>(const CallContext&)> fn) {
  impl_->Add<sweep_v1_ListPlansRequest, sweep_v1_ListPlansReply>(
      "ListPlans",
      [fn](const sweep_v1_ListPlansRequest&, sweep_v1_ListPlansReply& rep, CallContext& ctx) {
        const auto plans = fn(ctx);
        AllocSeq<dds_sequence_sweep_v1_PlanSummary, sweep_v1_PlanSummary>(rep.plans, plans.size());
        for (std::size_t i = 0; i < plans.size(); ++i) ToIdl(plans[i], rep.plans._buffer[i]);
      });
}

void ServiceHost::OnUploadCommit(UploadCommitFn fn) {
  SWEEP_THROW_UNLESS(impl_->spool != nullptr, "uploads need HostOptions::spool_dir");
  impl_->upload_commit = std::move(fn);
  TopicQos big;
  big.max_samples = 64;  // 1 MiB chunks: bounded receive queue
  impl_->Add<sweep_v1_UploadRequest, sweep_v1_UploadReply>(
      "Upload",
      [this](const sweep_v1_UploadRequest& rq, sweep_v1_UploadReply& rep, CallContext&) {
        auto& spool = *impl_->spool;
        SWEEP_SET_BOUNDED(rep.upload_id, std::string(rq.upload_id));
        switch (rq.op) {
          case sweep_v1_UPLOAD_BEGIN: {
            UploadSpool::BeginArgs a;
            a.upload_id = rq.upload_id;
            a.kind = rq.kind;
            a.total_size = rq.total_size;
            a.chunk_size = rq.chunk_size;
            a.chunk_count = rq.chunk_count;
            a.total_crc32 = rq.total_crc32;
            a.client = rq.header.client_id;
            auto [id, missing] = spool.Begin(a);
            SWEEP_SET_BOUNDED(rep.upload_id, id);
            AllocSeq<dds_sequence_unsigned_long, std::uint32_t>(rep.missing, missing.size());
            std::copy(missing.begin(), missing.end(), rep.missing._buffer);
            break;
          }
          case sweep_v1_UPLOAD_CHUNK:
            spool.Chunk(rq.upload_id, rq.chunk_index, rq.chunk_crc32, rq.data._buffer,
                        rq.data._length);
            break;
          case sweep_v1_UPLOAD_COMMIT: {
            std::vector<std::uint32_t> missing;
            try {
              const std::string scan =
                  spool.Commit(rq.upload_id, rq.total_crc32, impl_->upload_commit, &missing);
              SWEEP_SET_BOUNDED(rep.scan, scan);
            } catch (const Error&) {
              AllocSeq<dds_sequence_unsigned_long, std::uint32_t>(rep.missing, missing.size());
              std::copy(missing.begin(), missing.end(), rep.missing._buffer);
              throw;
            }
            break;
          }
          case sweep_v1_UPLOAD_ABORT:
            spool.Abort(rq.upload_id);
            break;
          default:
            SWEEP_THROW(Status::kInvalidArgument, "unknown upload op {}", static_cast<int>(rq.op));
        }
      },
      false, big, TopicQos{});
}

void ServiceHost::Start() {
  SWEEP_THROW_UNLESS(!impl_->running, "service host already started");
  impl_->pool = std::make_unique<WorkerPool>(impl_->options.workers);
  impl_->control_pool = std::make_unique<WorkerPool>(4);
  const ServerEnv env = impl_->Env();
  for (auto& f : impl_->factories) impl_->servers.push_back(f(env));
  impl_->waitset = Entity(Check(dds_create_waitset(impl_->participant), "dds_create_waitset"));
  impl_->guard = Entity(Check(dds_create_guardcondition(impl_->participant), "dds_create_guardcondition"));
  Check(dds_waitset_attach(impl_->waitset.get(), impl_->guard.get(), 0), "dds_waitset_attach(guard)");
  for (auto& s : impl_->servers) {
    Check(dds_waitset_attach(impl_->waitset.get(), s->reader(), reinterpret_cast<dds_attach_t>(s.get())),
          "dds_waitset_attach(reader)");
  }
  impl_->running = true;
  impl_->last_tick_ns = WallNs();
  impl_->dispatcher = std::thread([this] { impl_->Dispatch(); });
  log::Info("serving {} services for robot '{}' (topics rq/{}/...) on {} workers + 4 control threads",
            impl_->servers.size(), impl_->options.robot, env.robot, impl_->options.workers);
}

void ServiceHost::Impl::Dispatch() {
  auto next_housekeeping = std::chrono::steady_clock::now();
  while (running) {
    dds_attach_t trig[32];
    const dds_return_t n = dds_waitset_wait(waitset.get(), trig, 32, DDS_MSECS(200));
    last_tick_ns = WallNs();
    if (!running) break;
    for (dds_return_t i = 0; i < n && i < 32; ++i) {
      if (trig[i] == 0) continue;
      auto* s = reinterpret_cast<ServerBase*>(trig[i]);
      try {
        s->OnDataAvailable();
      } catch (const std::exception& e) {
        log::Error("dispatcher: {}", e.what());
      }
    }
    if (std::chrono::steady_clock::now() >= next_housekeeping) {
      if (spool) spool->Expire();
      next_housekeeping = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    }
  }
}

void ServiceHost::Stop() {
  if (!impl_ || !impl_->running.exchange(false)) return;
  dds_set_guardcondition(impl_->guard.get(), true);
  if (impl_->dispatcher.joinable()) impl_->dispatcher.join();
  impl_->goals.CancelAll();
  impl_->pool->Stop();  // drains: queued requests are still answered
  impl_->control_pool->Stop();
  impl_->servers.clear();
  impl_->waitset.Reset();
  impl_->guard.Reset();
}

bool ServiceHost::healthy() const {
  if (!impl_->running) return false;
  const double since = (WallNs() - impl_->last_tick_ns.load()) * 1e-9;
  // The control plane must move; the work queue may wait behind long jobs (an execution
  // lasts as long as its trajectory) without the watchdog killing the process mid-motion.
  return since < 5.0 && impl_->control_pool->Healthy(std::chrono::seconds(5));
}

std::uint64_t ServiceHost::requests_served() const { return impl_->served.load(); }
int ServiceHost::workers() const { return impl_->options.workers; }
std::size_t ServiceHost::uploads_in_progress() const {
  return impl_->spool ? impl_->spool->size() : 0;
}

}  // namespace sweep::transport
