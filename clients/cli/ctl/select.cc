// sweepctl select: stored surfaces from a scene's segments and/or oriented boxes.
#include <fmt/format.h>

#include "ctl_common.h"
#include "table.h"

namespace {
struct Args {
  std::string scene;
  std::vector<int> segments;
  std::vector<std::vector<double>> boxes;
  bool merge = false;
};
const bool kRegistered = sweep::cli::Register(21, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto a = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "select",
      "Pick surfaces from a stored scene: one surface per --segment and per --box, or one in\n"
      "all with --merge. Each is meshed and stored; the ids go to `coverage` and `mission`.");
  sub->add_option("--scene", a->scene, "Scene id (from `scan upload`)")->required();
  sub->add_option("--segment", a->segments, "Segment id (repeatable)");
  sub->add_option("--box", a->boxes,
                  "Oriented box: cx cy cz ex ey ez roll pitch yaw (m, half extents, rad); repeatable")
      ->expected(9);
  sub->add_flag("--merge", a->merge, "One surface of everything selected");
  return sweep::cli::Registered{sub, [&g, a]() -> int {
    sweep::transport::SelectArgs s;
    s.scene = a->scene;
    s.segments = a->segments;
    for (const auto& b : a->boxes) {
      SWEEP_THROW_UNLESS(b.size() == 9, "--box takes 9 numbers (cx cy cz ex ey ez roll pitch yaw), got {}", b.size());
      sweep::transport::SelectBox x;
      x.center = {b[0], b[1], b[2]};
      x.half_extents = {b[3], b[4], b[5]};
      x.rpy = {b[6], b[7], b[8]};
      s.boxes.push_back(x);
    }
    s.merge = a->merge;
    SWEEP_THROW_UNLESS(!s.segments.empty() || !s.boxes.empty(), "empty selection: give --segment ID or --box ...");
    auto c = sweep::cli::MakeClient(g);
    sweep::transport::JobOptions o;
    o.timeout_s = std::max(g.timeout_s, 120.0);
    return sweep::cli::PrintDocument(g, c->raw().Select(s, o), [](const nlohmann::json& j) {
      sweep::cli::Table t({"surface", "from", "points", "area m2", "model"});
      for (const auto& s : j["surfaces"])
        t.Add({s.value("surface", ""), s.value("name", ""), std::to_string(s.value("points", 0)),
               fmt::format("{:.3f}", s.value("area", 0.0)), s.value("model", "")});
      t.Print();
    });
  }};
});
}  // namespace
