#include "sweep/planner/mission_paths.h"

#include <algorithm>
#include <string>

#include "sweep/core/check.h"
#include "sweep/planner/coverage.h"

namespace sweep::planner {

Expected<std::vector<PathInput>> MissionPaths(const MissionInstance& in, const MissionResult& plan,
                                              long max_waypoints, const StopCondition& stop) {
  std::vector<PathInput> paths;
  std::size_t waypoints = 0;
  for (std::size_t i = 0; i < plan.sequence.size(); ++i) {
    const MissionStep& step = plan.sequence[i];
    if (stop.should_stop())
      return Expected<std::vector<PathInput>>(stop.reason(),
                                              "stopped while planning the plan's coverage paths");
    const auto it = std::find_if(in.surfaces.begin(), in.surfaces.end(),
                                 [&](const MissionSurface& s) { return s.id == step.surface; });
    SWEEP_THROW_UNLESS(it != in.surfaces.end(), "sequence[{}]: surface '{}' is not in the mission instance", i,
                       step.surface);
    CoverageOptions co;
    co.width = in.sensor_width;
    co.floor_clearance = in.floor_clearance;
    co.measure = false;
    co.variant = std::max(0, step.variant);  // the `total` objective's choice; the shortest for `transit`
    CoveragePath path;
    try {
      path = it->is_mesh ? PlanCoverage(it->mesh, it->id, co) : PlanCoverage(it->polygon, it->id, co);
    } catch (const Error& e) {
      throw Error(e.status(), fmt::format("sequence[{}]: {}", i, e.what()));
    }
    SWEEP_THROW_UNLESS(step.variant < 0 || path.variants[co.variant].name == step.variant_name,
                       "sequence[{}]: surface {}'s path variant {} is '{}' now, the plan chose '{}' (the coverage "
                       "stage differs from the one the plan was made with); plan the mission again",
                       i, it->id, step.variant, path.variants[co.variant].name, step.variant_name);
    PathInput p;
    p.surface = it->id;
    for (const auto& w : path.waypoints) {
      if (w.lift) p.lifts.push_back(p.p.size());
      p.p.push_back(w.p);
      p.n.push_back(w.n);
    }
    SWEEP_THROW_UNLESS(!p.p.empty(), "sequence[{}]: surface {} has an empty coverage path", i, it->id);
    waypoints += p.p.size();
    SWEEP_THROW_UNLESS(waypoints <= static_cast<std::size_t>(std::max(0L, max_waypoints)),
                       "the plan's coverage paths have more than {} waypoints together (the trajectory stage's "
                       "max_waypoints); plan fewer surfaces per mission or a wider sensor width",
                       max_waypoints);
    // `total`: in the orientation the plan chose; `transit`: from the end nearer the entry.
    const bool reverse = step.variant >= 0 ? step.reversed
                                           : (p.p.back() - step.entry).norm() < (p.p.front() - step.entry).norm();
    if (reverse) {
      std::reverse(p.p.begin(), p.p.end());
      std::reverse(p.n.begin(), p.n.end());
      for (auto& l : p.lifts) l = p.p.size() - l;  // the step into l is the step out of N - 1 - l
      std::reverse(p.lifts.begin(), p.lifts.end());
    }
    // `total`: the path must start and end where the plan's cost put them (its ends were
    // snapped onto the surface, within millimetres); a coverage stage that now joins a surface's
    // pieces differently keeps the variant's name but moves its end.
    const double tol = std::max(0.005, 0.25 * in.sensor_width);
    const double off = std::max((p.p.front() - step.entry).norm(), (p.p.back() - step.exit).norm());
    SWEEP_THROW_UNLESS(step.variant < 0 || off <= tol,
                       "sequence[{}]: surface {}'s path variant {} ('{}') now runs {:.3f} m away from the plan's "
                       "entry or exit (more than {:.3f} m; the coverage stage differs from the one the plan was "
                       "made with); plan the mission again",
                       i, it->id, step.variant, step.variant_name, off, tol);
    paths.push_back(std::move(p));
  }
  return paths;
}

}  // namespace sweep::planner
