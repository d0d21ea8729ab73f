#pragma once
// ROS 2-style request/reply over DDS topics (private to transport).
//
//   request  topic rq/<robot>/<Service>Request  keyed by header.client_id
//   reply    topic rr/<robot>/<Service>Reply    keyed by header.client_id
//
// Every IDL request/reply type starts with `Header header`; replies carry `Result result`.
// Handshake: a client sends only once its request writer and reply reader are matched; the
// server replies only once its reply writer has matched the reader whose USER_DATA is the
// client's id (a reply written before that match would be lost). Clients retry with the same
// seq; the server answers duplicates from a reply cache and ignores those still in progress.

#include <dds/dds.h>

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>

#include "dds_util.h"
#include "pool.h"
#include "sweep/core/cancel.h"
#include "sweep/core/log.h"
#include "sweep/transport/host.h"
#include "sweep/v1/common.h"

namespace sweep::transport::detail {

struct TopicQos {
  int history_depth = -1;  ///< -1: KEEP_ALL
  int max_samples = 256;   ///< resource limit (KEEP_ALL must be bounded)
};

inline void SetReliableQos(dds_qos_t* q, const TopicQos& t) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  if (t.history_depth < 0) {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_resource_limits(q, t.max_samples, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  } else {
    // The depth bounds the history; a resource limit as well would reject (and so push back)
    // instead of replacing the oldest.
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, t.history_depth);
  }
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
}

template <typename T>
dds_entity_t CreateTopic(dds_entity_t participant, const std::string& name) {
  // Cyclone 0.10 checks a topic against both the publish and the subscribe rules of the grant;
  // a refusal becomes kPermissionDenied naming the topic and the enclave (Check).
  return Check(dds_create_topic(participant, TypeTraits<T>::desc(), name.c_str(), nullptr, nullptr),
               ("DDS topic '" + name + "'").c_str());
}

inline std::string GoalId(const char* client_id, std::uint64_t seq) {
  return std::string(client_id) + "/" + std::to_string(seq);
}

/// True once `writer` has matched a reader whose USER_DATA equals `client_id`.
inline bool WriterMatchedClient(dds_entity_t writer, const std::string& client_id) {
  dds_instance_handle_t handles[512];
  const dds_return_t n = dds_get_matched_subscriptions(writer, handles, 512);
  if (n < 0) return false;
  for (dds_return_t i = 0; i < n && i < 512; ++i) {
    dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(writer, handles[i]);
    if (!ep) continue;
    void* ud = nullptr;
    size_t sz = 0;
    bool match = false;
    if (ep->qos && dds_qget_userdata(ep->qos, &ud, &sz) && ud) {
      match = sz == client_id.size() && std::memcmp(ud, client_id.data(), sz) == 0;
      dds_free(ud);
    }
    dds_builtintopic_free_endpoint(ep);
    if (match) return true;
  }
  return false;
}

// ---------------------------------------------------------------------------------------
// Server side.

/// Actions: goals in progress, so a cancel request can reach them.
class GoalRegistry {
 public:
  void Add(const std::string& goal, CancelToken t) {
    std::lock_guard<std::mutex> lk(mu_);
    goals_[goal] = std::move(t);
  }
  void Remove(const std::string& goal) {
    std::lock_guard<std::mutex> lk(mu_);
    goals_.erase(goal);
  }
  bool Cancel(const std::string& goal) {
    std::lock_guard<std::mutex> lk(mu_);
    auto it = goals_.find(goal);
    if (it == goals_.end()) return false;
    it->second.Cancel();
    return true;
  }
  void CancelAll() {
    std::lock_guard<std::mutex> lk(mu_);
    for (auto& [g, t] : goals_) t.Cancel();
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lk(mu_);
    return goals_.size();
  }

 private:
  mutable std::mutex mu_;
  std::map<std::string, CancelToken> goals_;
};

class ServerBase {
 public:
  virtual ~ServerBase() = default;
  /// Called on the dispatcher thread when the request reader has data.
  virtual void OnDataAvailable() = 0;
  virtual dds_entity_t reader() const = 0;
};

struct ServerEnv {
  dds_entity_t participant = 0;
  std::string robot;
  WorkerPool* pool = nullptr;
  GoalRegistry* goals = nullptr;
  std::size_t reply_cache = 512;
  double match_wait_s = 3.0;
  std::atomic<std::uint64_t>* served = nullptr;
};

/// Serves one service. Handler: fills `rep` (header and result are set by the server);
/// throws sweep::Error for bad input, which becomes an error reply.
template <typename Req, typename Rep>
class RpcServer : public ServerBase {
 public:
  using Handler = std::function<void(const Req& req, Rep& rep, CallContext& ctx)>;

  RpcServer(const ServerEnv& env, const std::string& service, Handler handler, bool action,
            TopicQos req_qos = {}, TopicQos rep_qos = {})
      : env_(env), service_(service), handler_(std::move(handler)), action_(action) {
    const std::string rq = "rq/" + env.robot + "/" + service + "Request";
    const std::string rr = "rr/" + env.robot + "/" + service + "Reply";
    req_topic_ = Entity(CreateTopic<Req>(env.participant, rq));
    rep_topic_ = Entity(CreateTopic<Rep>(env.participant, rr));
    Qos rq_qos, rr_qos;
    SetReliableQos(rq_qos.get(), req_qos);
    SetReliableQos(rr_qos.get(), rep_qos);
    reader_ = Entity(Check(dds_create_reader(env.participant, req_topic_.get(), rq_qos.get(), nullptr),
                           "dds_create_reader(request)"));
    writer_ = Entity(Check(dds_create_writer(env.participant, rep_topic_.get(), rr_qos.get(), nullptr),
                           "dds_create_writer(reply)"));
    Check(dds_set_status_mask(reader_.get(), DDS_DATA_AVAILABLE_STATUS), "dds_set_status_mask");
    if (action_) {
      const std::string fb = "rt/" + env.robot + "/" + service + "/feedback";
      const std::string st = "rt/" + env.robot + "/" + service + "/status";
      fb_topic_ = Entity(CreateTopic<sweep_v1_Feedback>(env.participant, fb));
      st_topic_ = Entity(CreateTopic<sweep_v1_GoalStatus>(env.participant, st));
      Qos fq, sq;
      dds_qset_reliability(fq.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(fq.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_reliability(sq.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(sq.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(sq.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      fb_writer_ = Entity(Check(dds_create_writer(env.participant, fb_topic_.get(), fq.get(), nullptr),
                                "dds_create_writer(feedback)"));
      st_writer_ = Entity(Check(dds_create_writer(env.participant, st_topic_.get(), sq.get(), nullptr),
                                "dds_create_writer(status)"));
    }
  }

  ~RpcServer() override {
    std::lock_guard<std::mutex> lk(mu_);
    for (auto& [k, e] : cache_) FreeReply(e.reply);
  }

  dds_entity_t reader() const override { return reader_.get(); }

  void OnDataAvailable() override {
    constexpr int kBatch = 16;
    for (;;) {
      void* bufs[kBatch];
      dds_sample_info_t infos[kBatch];
      for (int i = 0; i < kBatch; ++i) {
        bufs[i] = dds_alloc(sizeof(Req));
        std::memset(bufs[i], 0, sizeof(Req));
      }
      const dds_return_t n = dds_take(reader_.get(), bufs, infos, kBatch, kBatch);
      if (n < 0) log::Error("{}: dds_take failed: {}", service_, dds_strretcode(n));
      const int got = n > 0 ? n : 0;
      for (int i = 0; i < kBatch; ++i) {
        Req* r = static_cast<Req*>(bufs[i]);
        if (i < got && infos[i].valid_data) {
          Accept(r);
        } else {
          dds_sample_free(r, TypeTraits<Req>::desc(), DDS_FREE_ALL);
        }
      }
      if (got < kBatch) return;
    }
  }

 private:
  struct CacheEntry {
    bool done = false;
    Rep* reply = nullptr;
  };
  using Key = std::pair<std::string, std::uint64_t>;

  static void FreeReply(Rep* r) {
    if (r) dds_sample_free(r, TypeTraits<Rep>::desc(), DDS_FREE_ALL);
  }

  void Accept(Req* r) {
    Key key{r->header.client_id, r->header.seq};
    {
      std::lock_guard<std::mutex> lk(mu_);
      auto it = cache_.find(key);
      if (it != cache_.end()) {
        if (it->second.done) {
          Rep* cached = it->second.reply;
          // Duplicate of an answered request: resend the cached reply (idempotent retry).
          env_.pool->Submit([this, cached, cid = key.first] {
            std::lock_guard<std::mutex> wl(write_mu_);
            WaitForClient(cid);
            dds_write(writer_.get(), cached);
          });
        }
        dds_sample_free(r, TypeTraits<Req>::desc(), DDS_FREE_ALL);
        return;
      }
      cache_[key] = CacheEntry{};
      order_.push_back(key);
      Evict();
    }
    const auto received = std::chrono::steady_clock::now();
    // An action's goal is known from the moment it is accepted, so a cancel reaches it even
    // while it waits in the queue (it then ends at once when it starts).
    CancelToken cancel;
    if (action_) env_.goals->Add(GoalId(r->header.client_id, r->header.seq), cancel);
    env_.pool->Submit([this, r, key, received, cancel] { Serve(r, key, received, cancel); });
  }

  void Evict() {
    while (order_.size() > env_.reply_cache) {
      auto it = cache_.find(order_.front());
      if (it != cache_.end() && !it->second.done) break;  // never evict an in-progress entry
      if (it != cache_.end()) {
        FreeReply(it->second.reply);
        cache_.erase(it);
      }
      order_.pop_front();
    }
  }

  void Serve(Req* r, const Key& key, std::chrono::steady_clock::time_point received, CancelToken cancel) {
    Rep* rep = static_cast<Rep*>(dds_alloc(sizeof(Rep)));
    std::memset(rep, 0, sizeof(Rep));
    rep->header = r->header;
    CallContext ctx;
    ctx.client_id = key.first;
    ctx.seq = key.second;
    ctx.service = service_;
    if (r->header.timeout_ms > 0) {
      ctx.stop.deadline = Deadline(received + std::chrono::milliseconds(r->header.timeout_ms));
    }
    const std::string goal = GoalId(r->header.client_id, r->header.seq);
    ctx.stop.cancel = cancel;
    if (action_) {
      ctx.goal_id = goal;
      PublishStatus(goal, sweep_v1_GOAL_EXECUTING, "");
      ctx.feedback = [this, goal, t0 = received](const ProgressUpdate& u) {
        PublishFeedback(goal, u, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      };
    }
    Status code = Status::kOk;
    std::string message;
    try {
      handler_(*r, *rep, ctx);
      code = static_cast<Status>(rep->result.code);
    } catch (const Error& e) {
      code = e.status();
      message = e.what();
    } catch (const std::exception& e) {
      code = Status::kInternal;
      message = std::string("internal error: ") + e.what();
    }
    if (code != Status::kOk || !message.empty()) {
      if (!message.empty()) {
        dds_free(rep->result.message);
        rep->result.message = DupString(message);
      }
      rep->result.code = static_cast<sweep_v1_StatusCode>(code);
      if (code != Status::kOk)
        log::Info("{} from {}#{}: {}: {}", service_, key.first, key.second, ToString(code),
                  Str(rep->result.message));
    }
    if (!rep->result.message) rep->result.message = DupString("");
    if (action_) {
      env_.goals->Remove(goal);
      const auto st = code == Status::kOk           ? sweep_v1_GOAL_SUCCEEDED
                      : code == Status::kCancelled ? sweep_v1_GOAL_CANCELED
                                                   : sweep_v1_GOAL_ABORTED;
      PublishStatus(goal, st, Str(rep->result.message));
    }
    dds_sample_free(r, TypeTraits<Req>::desc(), DDS_FREE_ALL);
    {
      std::lock_guard<std::mutex> wl(write_mu_);
      if (!WaitForClient(key.first))
        log::Warn("{}: reply reader of client {} not matched after {:.1f} s; writing anyway",
                  service_, key.first, env_.match_wait_s);
      const dds_return_t rc = dds_write(writer_.get(), rep);
      if (rc < 0) log::Error("{}: dds_write(reply) failed: {}", service_, dds_strretcode(rc));
    }
    if (env_.served) ++*env_.served;
    std::lock_guard<std::mutex> lk(mu_);
    auto it = cache_.find(key);
    if (it != cache_.end()) {
      it->second.done = true;
      it->second.reply = rep;
    } else {
      FreeReply(rep);
    }
    Evict();
  }

  bool WaitForClient(const std::string& cid) {
    {
      std::lock_guard<std::mutex> lk(matched_mu_);
      if (matched_.count(cid)) return true;
    }
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(env_.match_wait_s));
    while (std::chrono::steady_clock::now() < until) {
      if (WriterMatchedClient(writer_.get(), cid)) {
        std::lock_guard<std::mutex> lk(matched_mu_);
        if (matched_.size() > 4096) matched_.clear();
        matched_.insert(cid);
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }

  void PublishStatus(const std::string& goal, sweep_v1_GoalState state, const std::string& msg) {
    sweep_v1_GoalStatus s;
    std::memset(&s, 0, sizeof(s));
    SWEEP_SET_BOUNDED(s.goal_id, goal);
    SWEEP_SET_BOUNDED(s.service, service_);
    s.state = state;
    s.message = const_cast<char*>(msg.c_str());
    s.stamp_ns = WallNs();
    dds_write(st_writer_.get(), &s);
  }

  void PublishFeedback(const std::string& goal, const ProgressUpdate& u, double elapsed) {
    sweep_v1_Feedback f;
    std::memset(&f, 0, sizeof(f));
    SWEEP_SET_BOUNDED(f.goal_id, goal);
    SWEEP_SET_BOUNDED(f.service, service_);
    f.progress = u.progress;
    f.elapsed_s = u.elapsed_s > 0 ? u.elapsed_s : elapsed;
    f.incumbent = u.incumbent;
    f.lower_bound = u.lower_bound;
    f.gap = u.gap;
    f.message = const_cast<char*>(u.message.c_str());
    dds_write(fb_writer_.get(), &f);
  }

  ServerEnv env_;
  std::string service_;
  Handler handler_;
  bool action_;
  Entity req_topic_, rep_topic_, reader_, writer_;
  Entity fb_topic_, st_topic_, fb_writer_, st_writer_;
  std::mutex mu_;
  std::map<Key, CacheEntry> cache_;
  std::deque<Key> order_;
  std::mutex write_mu_;
  std::mutex matched_mu_;
  std::set<std::string> matched_;
};

// ---------------------------------------------------------------------------------------
// Client side.

struct ClientEnv {
  dds_entity_t participant = 0;
  std::string robot;
  std::string client_id;
};

/// Calls one service. Thread-safe: several threads may have requests outstanding.
template <typename Req, typename Rep>
class RpcClient {
 public:
  RpcClient(const ClientEnv& env, const std::string& service, TopicQos req_qos = {},
            TopicQos rep_qos = {})
      : env_(env), service_(service) {
    const std::string rq = "rq/" + env.robot + "/" + service + "Request";
    const std::string rr = "rr/" + env.robot + "/" + service + "Reply";
    req_topic_ = Entity(CreateTopic<Req>(env.participant, rq));
    rep_topic_ = Entity(CreateTopic<Rep>(env.participant, rr));
    Qos rq_qos, rr_qos;
    SetReliableQos(rq_qos.get(), req_qos);
    // Every client's reply reader receives the replies to all clients of the service (one
    // instance per client id). A reader that nobody takes from (a client between calls, or done
    // with them) used to fill its KEEP_ALL limit, and Cyclone's receive thread then waited for
    // room, stalling delivery to every reader of the process (issue 17). The reader is drained
    // by a data-available listener as samples arrive, keeping only replies to calls still
    // waited for, and KEEP_LAST (per client id) never pushes back even if the listener lags.
    TopicQos reader_side = rep_qos;
    if (reader_side.history_depth < 0) reader_side.history_depth = kReplyDepth;
    SetReliableQos(rr_qos.get(), reader_side);
    dds_qset_userdata(rr_qos.get(), env.client_id.data(), env.client_id.size());
    writer_ = Entity(Check(dds_create_writer(env.participant, req_topic_.get(), rq_qos.get(), nullptr),
                           "dds_create_writer(request)"));
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &RpcClient::OnDataAvailable);
    const dds_entity_t rd = dds_create_reader(env.participant, rep_topic_.get(), rr_qos.get(), l);
    dds_delete_listener(l);  // the reader keeps its own copy
    reader_ = Entity(Check(rd, "dds_create_reader(reply)"));
  }

  ~RpcClient() {
    reader_.Reset();  // no listener call after this returns; then the replies are freed
    std::lock_guard<std::mutex> lk(mu_);
    for (auto& [s, r] : arrived_) dds_sample_free(r, TypeTraits<Rep>::desc(), DDS_FREE_ALL);
  }

  /// Waits until the daemon's endpoints are matched both ways. False at the deadline.
  bool WaitForServer(const Deadline& deadline) {
    if (matched_) return true;
    for (;;) {
      dds_publication_matched_status_t pm;
      dds_subscription_matched_status_t sm;
      Check(dds_get_publication_matched_status(writer_.get(), &pm), "dds_get_publication_matched_status");
      Check(dds_get_subscription_matched_status(reader_.get(), &sm), "dds_get_subscription_matched_status");
      if (pm.current_count > 0 && sm.current_count > 0) {
        matched_ = true;
        return true;
      }
      if (deadline.expired()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  /// Fills header and writes; returns the seq to wait for.
  std::uint64_t Send(Req& req, const Deadline& deadline) {
    const std::uint64_t seq = next_seq_.fetch_add(1);
    {
      std::lock_guard<std::mutex> lk(mu_);
      waiting_.insert(seq);
    }
    SWEEP_SET_BOUNDED(req.header.client_id, env_.client_id);
    req.header.seq = seq;
    Write(req, deadline);
    return seq;
  }

  void Write(Req& req, const Deadline& deadline) {
    const double rem = deadline.remaining_s();
    req.header.timeout_ms =
        rem > 4e6 ? 0u : static_cast<std::uint32_t>(std::max(1.0, rem * 1000.0));
    std::lock_guard<std::mutex> lk(write_mu_);
    Check(dds_write(writer_.get(), &req), "dds_write(request)");
  }

  /// Waits for the reply to `seq`. Resends `req` every `retry_s` (same seq: the server answers
  /// from its cache). Null at the deadline. The listener files replies as they arrive and wakes
  /// the waiters; each slice also takes from the reader itself, in case a notification is missed.
  /// `on_tick` runs at least every `slice_s` (actions: a cancel is noticed that fast).
  Rep* Wait(std::uint64_t seq, Req* req, const Deadline& deadline, double retry_s = 1.0,
            const std::function<void()>& on_tick = {}, double slice_s = 0.05) {
    retry_s = std::max(retry_s, 0.01);
    auto next_retry = Deadline::In(retry_s);
    auto next_tick = Deadline::In(req ? std::min(slice_s, retry_s) : slice_s);
    std::unique_lock<std::mutex> lk(mu_);
    for (;;) {
      auto it = arrived_.find(seq);
      if (it != arrived_.end()) {
        Rep* r = it->second;
        arrived_.erase(it);
        waiting_.erase(seq);
        return r;
      }
      if (deadline.expired()) {
        waiting_.erase(seq);
        return nullptr;
      }
      if (!next_tick.expired()) {  // woken by another call's reply, or not yet time: wait on
        const double rem = std::max(0.0, std::min(deadline.remaining_s(), next_tick.remaining_s()));
        cv_.wait_for(lk, std::chrono::duration<double>(rem));
        continue;
      }
      lk.unlock();
      TakeAll(reader_.get());
      if (on_tick) on_tick();
      if (req && next_retry.expired() && !deadline.expired()) {
        Write(*req, deadline);
        next_retry = Deadline::In(retry_s);
      }
      next_tick = Deadline::In(req ? std::min(slice_s, std::max(next_retry.remaining_s(), 1e-3)) : slice_s);
      lk.lock();
    }
  }

  /// Gives up on a call sent and not waited for: its reply is not kept when it comes.
  void Forget(std::uint64_t seq) {
    std::lock_guard<std::mutex> lk(mu_);
    waiting_.erase(seq);
    auto it = arrived_.find(seq);
    if (it == arrived_.end()) return;
    dds_sample_free(it->second, TypeTraits<Rep>::desc(), DDS_FREE_ALL);
    arrived_.erase(it);
  }

  static void Free(Rep* r) {
    if (r) dds_sample_free(r, TypeTraits<Rep>::desc(), DDS_FREE_ALL);
  }

 private:
  // The reader Cyclone passes in: reader_ is set only after dds_create_reader returns, and a
  // reply to another client can arrive while it runs.
  static void OnDataAvailable(dds_entity_t rd, void* arg) { static_cast<RpcClient*>(arg)->TakeAll(rd); }

  // Takes every sample: replies to this client's calls still waited for are filed, the rest
  // (other clients' replies, late duplicates of resent requests) freed.
  void TakeAll(dds_entity_t rd) {
    constexpr int kBatch = 16;
    for (;;) {
      void* bufs[kBatch];
      dds_sample_info_t infos[kBatch];
      for (int i = 0; i < kBatch; ++i) {
        bufs[i] = dds_alloc(sizeof(Rep));
        std::memset(bufs[i], 0, sizeof(Rep));
      }
      const dds_return_t n = dds_take(rd, bufs, infos, kBatch, kBatch);
      const int got = n > 0 ? n : 0;
      bool filed = false;
      {
        std::lock_guard<std::mutex> lk(mu_);
        for (int i = 0; i < kBatch; ++i) {
          Rep* r = static_cast<Rep*>(bufs[i]);
          const bool mine = i < got && infos[i].valid_data && env_.client_id == r->header.client_id &&
                            waiting_.count(r->header.seq) && !arrived_.count(r->header.seq);
          if (mine) {
            arrived_[r->header.seq] = r;
            filed = true;
          } else {
            dds_sample_free(r, TypeTraits<Rep>::desc(), DDS_FREE_ALL);
          }
        }
      }
      if (filed) cv_.notify_all();
      if (got < kBatch) return;
    }
  }

  ClientEnv env_;
  std::string service_;
  static constexpr int kReplyDepth = 16;  ///< per client id; the listener keeps it near empty
  Entity req_topic_, rep_topic_, writer_, reader_;
  std::atomic<std::uint64_t> next_seq_{1};
  std::atomic<bool> matched_{false};
  std::mutex write_mu_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::set<std::uint64_t> waiting_;        ///< calls sent and not yet returned from Wait
  std::map<std::uint64_t, Rep*> arrived_;  ///< their replies, until Wait takes them
};

}  // namespace sweep::transport::detail
