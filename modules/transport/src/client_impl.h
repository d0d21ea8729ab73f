#pragma once
#include <unistd.h>

#include <atomic>
#include <map>
#include <memory>
#include <mutex>

#include "rpc.h"
#include "sweep/transport/client.h"
#include "types.h"

namespace sweep::transport {

struct ServiceClient::Impl {
  ClientOptions options;
  detail::ClientEnv env;
  std::mutex mu;
  std::atomic<std::uint64_t> nonce{0x243F6A8885A308D3ull ^ static_cast<std::uint64_t>(::getpid())};
  std::map<std::string, std::shared_ptr<void>> clients;  // service -> RpcClient<Req, Rep>

  template <typename Req, typename Rep>
  detail::RpcClient<Req, Rep>& Get(const std::string& service, detail::TopicQos rq = {},
                                   detail::TopicQos rr = {}) {
    std::lock_guard<std::mutex> lk(mu);
    auto it = clients.find(service);
    if (it == clients.end()) {
      auto c = std::make_shared<detail::RpcClient<Req, Rep>>(env, service, rq, rr);
      it = clients.emplace(service, c).first;
    }
    return *static_cast<detail::RpcClient<Req, Rep>*>(it->second.get());
  }

  Deadline MakeDeadline(double timeout_s) const {
    return Deadline::In(timeout_s > 0 ? timeout_s : options.timeout_s);
  }

  Failure Unavailable(const std::string& service, double timeout_s) const {
    return Failure{Status::kUnavailable,
                   fmt::format("no {} for robot '{}' answered {} within {:.1f} s", options.peer, options.robot,
                               service, timeout_s > 0 ? timeout_s : options.timeout_s)};
  }

  /// One blocking call: match, send, wait (with retries). Null reply -> failure set.
  template <typename Req, typename Rep>
  Rep* Call(const std::string& service, Req& req, double timeout_s, Failure* fail,
            const std::function<void()>& on_tick = {}, detail::TopicQos rq = {},
            detail::TopicQos rr = {}) {
    auto& c = Get<Req, Rep>(service, rq, rr);
    const Deadline d = MakeDeadline(timeout_s);
    if (!c.WaitForServer(d)) {
      *fail = Unavailable(service, timeout_s);
      return nullptr;
    }
    const std::uint64_t seq = c.Send(req, d);
    Rep* rep = c.Wait(seq, &req, d, options.retry_s, on_tick);
    if (!rep) {
      *fail = Unavailable(service, timeout_s);
      return nullptr;
    }
    if (rep->result.code != sweep_v1_STATUS_OK) {
      *fail = Failure{static_cast<Status>(rep->result.code), detail::Str(rep->result.message)};
    }
    return rep;
  }
};

}  // namespace sweep::transport
