// Fuzz target `json_<reader>` (SWEEP_FUZZ_JSON selects the reader): a contract document as
// sweepd and sweep-plan read it: text -> planner::ParseJson -> the document's reader.
//   scene            sweep.scene.v1 (planner::SceneFromJson)
//   mission          a mission instance as sent to sweepd (no file names allowed)
//   mission_result   a stored plan (planner::MissionResultFromJson)
//   path             sweep.path.v1 (planner::CoveragePathFromJson, planner::PathInputFromJson)
//   trajectory       sweep.trajectory.v1 (planner::TrajectoryFromJson)
//   perception       perception options of a ProcessScan request (PerceptionConfigFromJson)
#include <string_view>

#include "fuzz_util.h"
#include "sweep/planner/coverage.h"
#include "sweep/planner/formats.h"
#include "sweep/planner/mission.h"
#include "sweep/planner/perception.h"
#include "sweep/planner/trajectory.h"

namespace {
void Read(const sweep::planner::Json& j) {
  using namespace sweep::planner;
  constexpr std::string_view kind = SWEEP_FUZZ_JSON;
  static_assert(kind == "scene" || kind == "mission" || kind == "mission_result" || kind == "path" ||
                    kind == "trajectory" || kind == "perception",
                "unknown SWEEP_FUZZ_JSON reader");
  if constexpr (kind == "scene") {
    (void)SceneFromJson(j, "scene");
  } else if constexpr (kind == "mission") {
    (void)MissionInstanceFromJson(j, "");
  } else if constexpr (kind == "mission_result") {
    (void)MissionResultFromJson(j);
  } else if constexpr (kind == "path") {
    sweep::fuzz::Accepting([&] { (void)CoveragePathFromJson(j); });
    (void)PathInputFromJson(j);
  } else if constexpr (kind == "trajectory") {
    (void)TrajectoryFromJson(j);
  } else if constexpr (kind == "perception") {
    (void)PerceptionConfigFromJson(j, "options");
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sweep::fuzz::Accepting([&] { Read(sweep::planner::ParseJson(text, "input")); });
  return 0;
}
