// sweepctl coverage: the coverage path of a stored surface (sweep.path.v1).
#include <fmt/format.h>

#include "ctl_common.h"

namespace {
const bool kRegistered = sweep::cli::Register(22, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto a = std::make_shared<sweep::transport::CoverageArgs>();
  CLI::App* sub = root.add_subcommand(
      "coverage",
      "Plan the full-coverage path of a stored surface (boustrophedon over its flattening) and\n"
      "measure its coverage on the real surface. Prints sweep.path.v1.");
  sub->add_option("--surface", a->surface, "Surface id (from `select`)")->required();
  sub->add_option("--width", a->width, "Sensor footprint width (m)")->capture_default_str();
  sub->add_option("--overlap", a->overlap, "Lane overlap as a fraction of the width, [0, 1)")->capture_default_str();
  sub->add_option("--standoff", a->standoff, "Tool tip distance from the surface (m)")->capture_default_str();
  return sweep::cli::Registered{sub, [&g, a]() -> int {
    auto c = sweep::cli::MakeClient(g);
    sweep::transport::JobOptions o;
    o.timeout_s = std::max(g.timeout_s, 300.0);
    return sweep::cli::PrintDocument(g, c->raw().Coverage(*a, o), [](const nlohmann::json& j) {
      fmt::print("surface {}: path {:.3f} m over {:.4f} m2, coverage {:.2f} %, largest gap {:.1f} mm, {} waypoints ({:.2f} s)\n",
                 j.value("surface", ""), j.value("length", 0.0), j.value("area", 0.0), 100 * j.value("coverage", 0.0),
                 1000 * j.value("max_gap", 0.0), j["waypoints"].size(), j.value("seconds", 0.0));
      if (j.value("pieces", 1) > 1)
        fmt::print("  {} separate pieces, covered one after the other: the tool lifts off {} times\n",
                   j.value("pieces", 1), j.value("lifts", nlohmann::json::array()).size());
      if (j.contains("model_fraction") && j.value("model_fraction", 1.0) < 0.9)
        fmt::print("  the planner's mesh stands for only {:.1f} % of the {} selected points: coverage is judged on "
                   "all of them\n", 100 * j.value("model_fraction", 1.0), j.value("input_points", 0));
    });
  }};
});
}  // namespace
