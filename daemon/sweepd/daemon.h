#pragma once
// What sweepd's request handlers share: config, store, start time, job state.

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "config.h"
#include "sweep/store/store.h"
#include "sweep/transport/bundle.h"
#include "sweep/transport/host.h"
#include "sweep/transport/robot_io.h"

namespace sweep::daemon {

struct Daemon {
  SweepdConfig config;
  store::Store* store = nullptr;
  transport::Participant* participant = nullptr;  ///< for calls to this robot's bridge
  transport::HeartbeatPublisher* heartbeat = nullptr;  ///< beats while an execution runs
  std::mutex exec_mu;
  std::string executing;                 ///< the execution in progress ("" none): one at a time
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::atomic<int> jobs{0};              ///< long jobs in progress
  std::mutex job_mu;
  std::string job_name;                  ///< the plan/execution in progress for the fleet view
  double job_progress = -1;

  double uptime_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  std::string state() const { return jobs.load() > 0 ? "busy" : "idle"; }
};

/// What one uploaded scan bundle may hold (max_upload_file_mb).
inline transport::UnpackLimits BundleLimits(const SweepdConfig& c) {
  transport::UnpackLimits l;
  l.max_file_bytes = c.max_upload_file_mb << 20;
  return l;
}

/// Marks a long job for the fleet status while it lives.
class JobScope {
 public:
  JobScope(Daemon& d, const std::string& name) : d_(d) {
    ++d_.jobs;
    std::lock_guard<std::mutex> lk(d_.job_mu);
    d_.job_name = name;
    d_.job_progress = 0;
  }
  void Progress(double p) {
    std::lock_guard<std::mutex> lk(d_.job_mu);
    d_.job_progress = p;
  }
  ~JobScope() {
    --d_.jobs;
    std::lock_guard<std::mutex> lk(d_.job_mu);
    if (d_.jobs.load() == 0) {
      d_.job_name.clear();
      d_.job_progress = -1;
    }
  }

 private:
  Daemon& d_;
};

/// Applies the retention rules of the config to the store (`dry_run`: reports only). Returns
/// the sweep.store_gc.v1 document (removed items, bytes freed, bounds still unmet).
std::string CollectStore(Daemon& d, bool dry_run);

/// Each handler file registers its services here (called once before Start).
using HandlerRegistrar = std::function<void(Daemon&, transport::ServiceHost&)>;
std::vector<HandlerRegistrar>& HandlerRegistry();
bool RegisterHandlers(HandlerRegistrar r);

}  // namespace sweep::daemon
