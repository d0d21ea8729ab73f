// sweepctl store: what the daemon's store holds, garbage collection by its retention rules,
// and pinning of items that must never be collected.
#include <fmt/format.h>

#include "ctl_common.h"
#include <nlohmann/json.hpp>
#include "table.h"

namespace {

std::string Bytes(std::uint64_t b) {
  if (b >= (1ull << 30)) return fmt::format("{:.1f} GiB", b / double(1ull << 30));
  if (b >= (1ull << 20)) return fmt::format("{:.1f} MiB", b / double(1ull << 20));
  if (b >= 1024) return fmt::format("{:.1f} KiB", b / 1024.0);
  return fmt::format("{} B", b);
}

const bool kRegistered = sweep::cli::Register(46, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  CLI::App* sub = root.add_subcommand(
      "store",
      "Show what the daemon stores (items and bytes per kind, free space, the database's\n"
      "integrity check), collect garbage by the retention rules of sweepd.yaml\n"
      "(retention_max_mb, retention_max_<kind>s, retention_min_age_s), or pin an item so\n"
      "that it is never collected. Retention never removes a pinned item, one that a stored\n"
      "plan, trajectory or execution refers to, or one younger than retention_min_age_s.\n"
      "Examples: sweepctl store;  sweepctl store --gc --dry-run;  sweepctl store --pin scan sc-...");
  auto gc = std::make_shared<bool>(false), dry = std::make_shared<bool>(false);
  auto pin = std::make_shared<std::vector<std::string>>(), unpin = std::make_shared<std::vector<std::string>>();
  sub->add_flag("--gc", *gc, "Collect garbage now (it also runs every retention_period_s)");
  sub->add_flag("--dry-run", *dry, "With --gc: list what would be removed, remove nothing");
  sub->add_option("--pin", *pin, "KIND ID: keep this item whatever the limits")->expected(2);
  sub->add_option("--unpin", *unpin, "KIND ID: let retention collect it again")->expected(2);
  return sweep::cli::Registered{sub, [&g, gc, dry, pin, unpin]() -> int {
    auto c = sweep::cli::MakeClient(g);
    if (!pin->empty() || !unpin->empty()) {
      const bool p = !pin->empty();
      const auto& kv = p ? *pin : *unpin;
      return sweep::cli::PrintDocument(g, c->raw().Store({p ? "pin" : "unpin", kv[0], kv[1]}),
                                       [&](const nlohmann::json& j) {
                                         std::cout << fmt::format("{} {} {}\n", j.value("kind", ""), j.value("id", ""),
                                                                  p ? "pinned" : "unpinned");
                                       });
    }
    if (*gc) {
      return sweep::cli::PrintDocument(g, c->raw().Store({*dry ? "gc-dry-run" : "gc", "", ""}),
                                       [&](const nlohmann::json& j) {
                                         const auto& removed = j["removed"];
                                         std::cout << fmt::format("{} {} items, {}\n", *dry ? "would remove" : "removed",
                                                                  removed.size(), Bytes(j.value("freed_bytes", 0ull)));
                                         for (const auto& r : removed)
                                           std::cout << fmt::format("  {} {}\n", r.value("kind", ""), r.value("id", ""));
                                         for (const auto& u : j["unmet"])
                                           std::cout << "bound unmet: " << u.get<std::string>() << "\n";
                                       });
    }
    return sweep::cli::PrintDocument(g, c->raw().Store({"usage", "", ""}), [](const nlohmann::json& j) {
      sweep::cli::Table t({"kind", "items", "pinned", "bytes"});
      for (const auto& [k, v] : j["kinds"].items())
        t.Add({k, std::to_string(v.value("count", 0)), std::to_string(v.value("pinned", 0)),
               Bytes(v.value("bytes", 0ull))});
      t.Print();
      const auto& r = j["retention"];
      std::cout << fmt::format("items {} (limit {}), database {}, free {}; integrity: {}\n",
                               Bytes(j.value("item_bytes", 0ull)),
                               r.value("max_bytes", 0ull) ? Bytes(r.value("max_bytes", 0ull)) : std::string("none"),
                               Bytes(j.value("db_bytes", 0ull)), Bytes(j.value("free_bytes", 0ull)),
                               j.value("integrity", "?"));
    });
  }};
});
}  // namespace
