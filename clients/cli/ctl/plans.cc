// sweepctl plans: the mission plans stored by the daemon.
#include <fmt/format.h>

#include "ctl_common.h"
#include <nlohmann/json.hpp>
#include "table.h"

namespace {
const bool kRegistered = sweep::cli::Register(40, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  CLI::App* sub = root.add_subcommand("plans", "List the mission plans stored by the daemon.");
  return sweep::cli::Registered{sub, [&g]() -> int {
    auto c = sweep::cli::MakeClient(g);
    auto plans = c->Plans();
    if (!plans) return sweep::cli::Fail(plans.failure());
    if (g.json) {
      nlohmann::json arr = nlohmann::json::array();
      for (const auto& p : *plans)
        arr.push_back({{"plan", p.plan}, {"created", p.created}, {"surfaces", p.surfaces},
                       {"cost", p.cost}, {"status", p.status}});
      std::cout << arr.dump() << "\n";
    } else {
      sweep::cli::Table t({"plan", "created", "surfaces", "cost", "status"});
      for (const auto& p : *plans)
        t.Add({p.plan, p.created, std::to_string(p.surfaces), fmt::format("{:.3f}", p.cost), p.status});
      t.Print();
      if (plans->empty()) std::cout << "(no plans stored)\n";
    }
    return 0;
  }};
});
}  // namespace
