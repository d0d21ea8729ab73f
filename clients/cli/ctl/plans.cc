// sweepctl plans: the mission plans stored by the daemon.
#include <fmt/format.h>

#include "ctl_common.h"
#include <nlohmann/json.hpp>
#include "table.h"

namespace {
const bool kRegistered = sweep::cli::Register(40, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  CLI::App* sub = root.add_subcommand(
      "plans", "List the mission plans stored by the daemon; `plans show ID` prints one plan's\n"
               "sweep.mission_result.v1 document.");
  auto id = std::make_shared<std::string>();
  CLI::App* show = sub->add_subcommand("show", "Print a stored plan (sweep.mission_result.v1)");
  show->add_option("ID", *id, "Plan id (from `sweepctl plans`)")->required();
  return sweep::cli::Registered{sub, [&g, show, id]() -> int {
    auto c = sweep::cli::MakeClient(g);
    if (show->parsed()) {
      auto doc = c->raw().GetDocument({"plan", *id});
      if (!doc) return sweep::cli::Fail(doc.failure());
      if (g.json) {
        std::cout << doc->json << "\n";
      } else {
        const auto j = nlohmann::json::parse(doc->json);
        std::cout << fmt::format("plan {}: {} ({}), cost {:.4f}, lower bound {:.4f}, gap {:.2e}\n",
                                 doc->id, j.value("status", "?"), j.value("solver", "?"),
                                 j.value("cost", 0.0), j.value("lower_bound", 0.0), j.value("gap", 0.0));
        sweep::cli::Table t({"#", "surface", "entry", "exit", "path length"});
        int k = 0;
        for (const auto& s : j.value("sequence", nlohmann::json::array())) {
          auto v = [](const nlohmann::json& p) {
            return fmt::format("({:.3f}, {:.3f}, {:.3f})", p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
          };
          t.Add({std::to_string(k++), s.value("surface", ""), v(s["entry"]), v(s["exit"]),
                 fmt::format("{:.3f}", s.value("path_length", 0.0))});
        }
        t.Print();
      }
      return 0;
    }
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
