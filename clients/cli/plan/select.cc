// sweep-plan select: surfaces from a scene saved by `reconstruct --save-scene`.
#include <iostream>

#include "command.h"
#include "sweep/core/check.h"
#include "sweep/geometry/cloud_io.h"
#include "sweep/planner/formats.h"
#include "sweep/planner/perception.h"

namespace {
struct Args {
  std::string scene;
  std::vector<int> segments;
  std::vector<double> boxes;  // groups of 9
  bool merge = false;
  std::string out_prefix;
};

const bool kRegistered = sweep::cli::Register(25, [](CLI::App& root, const sweep::cli::GlobalOptions&) {
  auto a = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "select",
      "Pick surfaces of a saved scene: one per --segment ID and one per --box (centre, half\n"
      "extents, roll pitch yaw in rad), or one in all with --merge. Prints\n"
      "{\"surfaces\": [{\"surface\", \"area\", \"points\"}]} and with --out-prefix writes each\n"
      "surface's points as PREFIX<name>.ply for `sweep-plan coverage`.");
  sub->add_option("--scene", a->scene, "scene file written by `reconstruct --save-scene`")->required();
  sub->add_option("--segment", a->segments, "segment id (repeatable)");
  sub->add_option("--box", a->boxes, "cx cy cz ex ey ez roll pitch yaw (repeatable)")->expected(9)->allow_extra_args(false);
  sub->add_flag("--merge", a->merge, "one surface of all selected points");
  sub->add_option("--out-prefix", a->out_prefix, "write PREFIX<name>.ply per surface");
  return sweep::cli::Registered{sub, [a]() -> int {
    const sweep::planner::Scene scene = sweep::planner::LoadScene(a->scene);
    SWEEP_THROW_UNLESS(a->boxes.size() % 9 == 0, "--box takes 9 numbers: cx cy cz ex ey ez roll pitch yaw");
    std::vector<sweep::perception::OrientedBox> boxes;
    for (std::size_t k = 0; k + 9 <= a->boxes.size(); k += 9) {
      const double* b = &a->boxes[k];
      sweep::perception::OrientedBox ob;
      ob.center = {b[0], b[1], b[2]};
      ob.half_extents = {b[3], b[4], b[5]};
      ob.roll = b[6];
      ob.pitch = b[7];
      ob.yaw = b[8];
      boxes.push_back(ob);
    }
    const auto surfaces = sweep::planner::SelectSurfaces(scene, a->segments, boxes, a->merge);
    sweep::planner::Json arr = sweep::planner::Json::array();
    for (const auto& s : surfaces) {
      arr.push_back({{"surface", s.name}, {"area", s.area}, {"points", s.points.size()}});
      if (!a->out_prefix.empty()) sweep::geometry::SaveCloudPly(a->out_prefix + s.name + ".ply", s.points);
    }
    std::cout << sweep::planner::Json{{"scene", scene.scene}, {"surfaces", arr}}.dump(2) << "\n";
    return 0;
  }};
});
}  // namespace
