#pragma once
// ServiceHost internals shared by the per-service registration files.

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "rpc.h"
#include "sweep/transport/host.h"
#include "types.h"
#include "upload.h"

namespace sweep::transport {

struct ServiceHost::Impl {
  dds_entity_t participant = 0;
  HostOptions options;
  std::unique_ptr<detail::WorkerPool> pool;
  /// The control plane (Cancel, Status): its own threads, never behind a long job.
  std::unique_ptr<detail::WorkerPool> control_pool;
  detail::GoalRegistry goals;
  std::atomic<std::uint64_t> served{0};
  std::unique_ptr<detail::UploadSpool> spool;
  UploadCommitFn upload_commit;

  /// Factories run by Start() (after all handlers are registered).
  std::vector<std::function<std::unique_ptr<detail::ServerBase>(detail::ServerEnv)>> factories;
  std::vector<std::unique_ptr<detail::ServerBase>> servers;

  detail::Entity waitset, guard;
  std::thread dispatcher;
  std::atomic<bool> running{false};
  std::atomic<std::int64_t> last_tick_ns{0};

  detail::ServerEnv Env() {
    detail::ServerEnv e;
    e.participant = participant;
    e.robot = options.ns.empty() ? options.robot : options.ns;
    e.pool = pool.get();
    e.goals = &goals;
    e.reply_cache = options.reply_cache;
    e.match_wait_s = options.match_wait_s;
    e.served = &served;
    return e;
  }

  /// `control`: served on the control pool (short handlers that must never wait for a job).
  template <typename Req, typename Rep>
  void Add(const std::string& service, typename detail::RpcServer<Req, Rep>::Handler h,
           bool action = false, detail::TopicQos rq = {}, detail::TopicQos rr = {},
           bool control = false) {
    factories.push_back([this, service, h = std::move(h), action, rq, rr, control](detail::ServerEnv env) {
      if (control) env.pool = control_pool.get();
      return std::unique_ptr<detail::ServerBase>(
          new detail::RpcServer<Req, Rep>(env, service, h, action, rq, rr));
    });
  }

  void Dispatch();
};

/// Fills a reply's result from an Expected failure.
template <typename Rep>
void SetResult(Rep& rep, Status s, const std::string& msg) {
  rep.result.code = static_cast<sweep_v1_StatusCode>(s);
  dds_free(rep.result.message);
  rep.result.message = detail::DupString(msg);
}

}  // namespace sweep::transport
