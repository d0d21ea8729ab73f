// sweepd: the Store service (sweepctl store): usage, retention by the config's bounds, pinning.
#include <nlohmann/json.hpp>

#include "daemon.h"
#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace sweep::daemon {
namespace {

using Json = nlohmann::json;
using Ref = std::pair<std::string, std::string>;

// What an item refers to, from the summaries the handlers store (and a plan's document).
std::vector<Ref> References(const Daemon& d, const store::Item& it) {
  std::vector<Ref> r;
  const Json meta = Json::parse(it.meta, nullptr, false);
  auto ref = [&](const char* key, const char* kind) {
    if (meta.is_object() && meta.contains(key) && meta[key].is_string()) r.emplace_back(kind, meta[key].get<std::string>());
  };
  if (it.kind == "scene") ref("scan", "scan");
  if (it.kind == "surface") {
    ref("scene", "scene");
    r.emplace_back("surface_points", it.id);
  }
  if (it.kind == "trajectory") ref("plan", "plan");
  if (it.kind == "execution") {
    ref("trajectory", "trajectory");
    ref("plan", "plan");
  }
  if (it.kind == "plan") {  // its surfaces are named in the result's sequence
    const auto full = d.store->Get("plan", it.id);
    const Json doc = full ? Json::parse(full->doc, nullptr, false) : Json();
    if (doc.is_object() && doc.contains("sequence") && doc["sequence"].is_array()) {
      for (const auto& s : doc["sequence"])
        if (s.is_object() && s.contains("surface") && s["surface"].is_string())
          r.emplace_back("surface", s["surface"].get<std::string>());
    }
  }
  return r;
}

store::Retention RetentionOf(const SweepdConfig& c) {
  store::Retention r;
  r.max_bytes = c.retention_max_mb << 20;
  r.min_age_s = c.retention_min_age_s;
  r.max_count = {{"scan", c.retention_max_scans},          {"scene", c.retention_max_scenes},
                 {"surface", c.retention_max_surfaces},    {"plan", c.retention_max_plans},
                 {"trajectory", c.retention_max_trajectories}, {"execution", c.retention_max_executions}};
  return r;
}

Json UsageJson(const Daemon& d) {
  const store::Usage u = d.store->GetUsage();
  Json kinds = Json::object();
  for (const auto& [k, v] : u.kinds) kinds[k] = {{"count", v.count}, {"pinned", v.pinned}, {"bytes", v.bytes}};
  const store::Retention r = RetentionOf(d.config);
  Json limits = {{"max_bytes", r.max_bytes}, {"min_age_s", r.min_age_s}};
  for (const auto& [k, n] : r.max_count) limits["max_" + k + "s"] = n;
  return {{"format", "sweep.store.v1"}, {"store", d.store->dir()}, {"kinds", kinds},
          {"item_bytes", u.item_bytes}, {"db_bytes", u.db_bytes}, {"free_bytes", u.free_bytes},
          {"integrity", d.store->IntegrityCheck()}, {"retention", limits}};
}

const bool kStore = RegisterHandlers([](Daemon& d, transport::ServiceHost& host) {
  host.OnStore([&d](const transport::StoreArgs& a, transport::CallContext&) {
    if (a.op == "usage" || a.op.empty()) return transport::Document{"store", UsageJson(d).dump()};
    if (a.op == "gc" || a.op == "gc-dry-run") return transport::Document{"store", CollectStore(d, a.op == "gc-dry-run")};
    if (a.op == "pin" || a.op == "unpin") {
      const bool known = std::any_of(std::begin(store::kKinds), std::end(store::kKinds),
                                     [&](const char* k) { return a.kind == k; });
      SWEEP_THROW_UNLESS(known, "unknown item kind '{}' (scan, scene, surface, surface_points, plan, trajectory, execution)",
                         a.kind);
      if (!d.store->SetPinned(a.kind, a.id, a.op == "pin"))
        SWEEP_THROW(Status::kNotFound, "no {} '{}' in the store", a.kind, a.id);
      log::Info("store: {} {} {}", a.op == "pin" ? "pinned" : "unpinned", a.kind, a.id);
      Json doc = {{"format", "sweep.store_pin.v1"}, {"kind", a.kind}, {"id", a.id}, {"pinned", a.op == "pin"}};
      return transport::Document{a.id, doc.dump()};
    }
    SWEEP_THROW(Status::kInvalidArgument, "unknown store op '{}' (usage, gc, gc-dry-run, pin, unpin)", a.op);
  });
});

}  // namespace

std::string CollectStore(Daemon& d, bool dry_run) {
  const auto c = d.store->Collect(RetentionOf(d.config), [&d](const store::Item& it) { return References(d, it); },
                                  dry_run);
  Json removed = Json::array();
  for (const auto& [k, id] : c.removed) removed.push_back({{"kind", k}, {"id", id}});
  if (!dry_run && !c.removed.empty())
    log::Info("store: retention removed {} items ({} bytes)", c.removed.size(), c.freed_bytes);
  for (const auto& u : c.unmet) log::Warn("store: retention bound unmet: {}", u);
  return Json{{"format", "sweep.store_gc.v1"}, {"dry_run", dry_run}, {"removed", removed},
              {"freed_bytes", c.freed_bytes}, {"unmet", c.unmet}}
      .dump();
}

}  // namespace sweep::daemon
