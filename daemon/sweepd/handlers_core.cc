// sweepd: status, stored plans, scan upload.
#include <filesystem>

#include <nlohmann/json.hpp>

#include "daemon.h"
#include "sweep/core/ids.h"
#include "sweep/core/log.h"
#include "sweep/core/version.h"

namespace sweep::daemon {

std::vector<HandlerRegistrar>& HandlerRegistry() {
  static std::vector<HandlerRegistrar> r;
  return r;
}
bool RegisterHandlers(HandlerRegistrar r) {
  HandlerRegistry().push_back(std::move(r));
  return true;
}

namespace {
const bool kCore = RegisterHandlers([](Daemon& d, transport::ServiceHost& host) {
  host.OnStatus([&d, &host](const transport::CallContext&) {
    transport::StatusInfo s;
    s.robot = d.config.robot;
    s.state = d.state();
    s.version = std::string(Version());
    s.uptime_s = d.uptime_s();
    s.scans = static_cast<std::uint32_t>(d.store->Count("scan"));
    s.scenes = static_cast<std::uint32_t>(d.store->Count("scene"));
    s.surfaces = static_cast<std::uint32_t>(d.store->Count("surface"));
    s.plans = static_cast<std::uint32_t>(d.store->Count("plan"));
    s.trajectories = static_cast<std::uint32_t>(d.store->Count("trajectory"));
    s.executions = static_cast<std::uint32_t>(d.store->Count("execution"));
    s.workers = static_cast<std::uint32_t>(host.workers());
    s.requests_served = host.requests_served();
    s.store_path = d.store->dir();
    return s;
  });

  host.OnListPlans([&d](const transport::CallContext&) {
    std::vector<transport::PlanSummary> out;
    for (const auto& it : d.store->List("plan")) {
      transport::PlanSummary p;
      p.plan = it.id;
      p.created = it.created;
      const auto m = nlohmann::json::parse(it.meta, nullptr, false);
      if (m.is_object()) {
        p.surfaces = m.value("surfaces", 0u);
        p.cost = m.value("cost", 0.0);
        p.status = m.value("status", std::string());
      }
      out.push_back(std::move(p));
    }
    return out;
  });

  // A completed upload becomes a stored scan (the raw bundle: nothing of the operator's
  // data is thrown away; reconstruction reads it back).
  host.OnUploadCommit([&d](const std::string& bundle, const std::string& kind) {
    // Checked before it is stored: a malformed bundle or one over the limits is refused now,
    // not when the scan is processed.
    (void)transport::UnpackBundle(bundle, "", BundleLimits(d.config));
    store::Item it;
    it.kind = "scan";
    it.id = NewId("sc");
    nlohmann::json meta = {{"kind", kind}, {"bytes", std::filesystem::file_size(bundle)}};
    it.meta = meta.dump();
    d.store->Put(it, bundle);
    log::Info("stored scan {} ({} bundle, {} bytes)", it.id, kind, meta["bytes"].get<std::uint64_t>());
    return it.id;
  });
});
}  // namespace

}  // namespace sweep::daemon
