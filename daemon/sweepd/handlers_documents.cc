// sweepd: GetDocument, the stored document of any item (plans show, report).
#include <algorithm>
#include <iterator>

#include <nlohmann/json.hpp>

#include "daemon.h"
#include "sweep/core/check.h"

namespace sweep::daemon {
namespace {
const bool kDocuments = RegisterHandlers([](Daemon& d, transport::ServiceHost& host) {
  host.OnGetDocument([&d](const transport::GetDocumentArgs& a, transport::CallContext&) {
    // "traj-of-plan" / "exec-of-plan": the newest trajectory / execution made from plan `id`.
    for (const auto& [alias, kind] : {std::pair<std::string, std::string>{"traj-of-plan", "trajectory"},
                                      std::pair<std::string, std::string>{"exec-of-plan", "execution"}}) {
      if (a.kind != alias) continue;
      const auto items = d.store->List(kind, true);
      for (auto it = items.rbegin(); it != items.rend(); ++it) {
        const auto meta = nlohmann::json::parse(it->meta, nullptr, false);
        if (meta.is_object() && meta.value("plan", "") == a.id) return transport::Document{it->id, it->doc};
      }
      SWEEP_THROW(Status::kNotFound, "no {} of plan '{}' in the store", kind, a.id);
    }
    const bool known = std::any_of(std::begin(store::kKinds), std::end(store::kKinds),
                                   [&](const char* k) { return a.kind == k; });
    SWEEP_THROW_UNLESS(known, "unknown item kind '{}' (scan, scene, surface, surface_points, plan, trajectory, execution)",
                       a.kind);
    const auto item = d.store->Get(a.kind, a.id);
    if (!item) SWEEP_THROW(Status::kNotFound, "no {} '{}' in the store", a.kind, a.id);
    if (item->doc.empty()) SWEEP_THROW(Status::kNotFound, "{} '{}' has no document", a.kind, a.id);
    return transport::Document{item->id, item->doc};
  });
});
}  // namespace
}  // namespace sweep::daemon
