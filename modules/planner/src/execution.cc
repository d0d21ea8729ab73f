#include "sweep/planner/execution.h"

#include <algorithm>
#include <utility>

#include "sweep/core/check.h"
#include "sweep/coverage/coverage.h"
#include "sweep/geometry/polygon.h"
#include "sweep/robot/kinematics.h"

namespace sweep::planner {

using geometry::Vec3;

ExecutionComparison CompareExecution(const robot::RobotModel& model, const motion::Trajectory& traj,
                                     const std::vector<contracts::BridgeResult::Sample>& samples,
                                     const MissionInstance* instance) {
  const auto n = static_cast<std::size_t>(model.num_joints());
  auto fk = [&](const std::vector<double>& q) -> Vec3 {  // a Vec3, not a view of the temporary pose
    return robot::EndEffectorPose(model, Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(n)))
        .translation();
  };
  ExecutionComparison out;
  std::vector<std::pair<double, Vec3>> performed;
  performed.reserve(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    SWEEP_THROW_UNLESS(samples[k].q.size() == n, "performed sample {} has {} joint positions, the robot {}", k,
                       samples[k].q.size(), n);
    performed.emplace_back(samples[k].t, fk(samples[k].q));
  }
  for (const auto& p : traj.points) {
    SWEEP_THROW_UNLESS(p.q.size() == n, "trajectory point at t = {} s has {} joint positions, the robot {}", p.t,
                       p.q.size(), n);
    out.planned_path.push_back(fk(p.q));
  }
  if (instance) {
    for (const auto& sf : instance->surfaces) {
      std::vector<Vec3> planned_path, performed_path;
      // The tool leaves the surface between pieces: both paths are broken there (a lift's
      // transfer, from the waypoint before it to the one after, is no footprint).
      std::vector<std::size_t> lifts, performed_lifts;
      std::vector<std::pair<double, double>> lift_spans;
      bool lifted = false;
      double last_waypoint_t = 0, t0 = 1e300, t1 = -1e300;
      for (std::size_t k = 0; k < traj.points.size(); ++k) {
        const auto& p = traj.points[k];
        if (p.surface != sf.id) continue;
        if (p.waypoint < 0) {
          lifted |= p.why == "lift";
          continue;
        }
        if (lifted && !planned_path.empty()) {
          lifts.push_back(planned_path.size());
          lift_spans.emplace_back(last_waypoint_t, p.t);
        }
        lifted = false;
        last_waypoint_t = p.t;
        planned_path.push_back(out.planned_path[k]);
        t0 = std::min(t0, p.t);
        t1 = std::max(t1, p.t);
      }
      if (planned_path.empty()) continue;
      auto within = [&](double a, double b) {  // a lift span overlaps (a, b)
        return std::any_of(lift_spans.begin(), lift_spans.end(), [&](const auto& sp) { return sp.first < b && a < sp.second; });
      };
      double prev_t = 0;
      for (const auto& [t, x] : performed) {
        if (t < t0 || t > t1 || within(t, t)) continue;  // off this surface, or inside a lift
        if (!performed_path.empty() && within(prev_t, t)) performed_lifts.push_back(performed_path.size());
        performed_path.push_back(x);
        prev_t = t;
      }
      const auto mesh = sf.is_mesh ? sf.mesh : geometry::TriangulatePolygon3(sf.polygon, sf.id);
      coverage::MeasureOptions mo;
      mo.width_m = instance->sensor_width;
      mo.samples_per_m2 = 2e5;
      coverage::MeasureOptions planned_mo = mo;
      planned_mo.lifts = lifts;
      const auto rp = coverage::MeasureCoverage(mesh, planned_path, planned_mo);
      coverage::MeasureOptions performed_mo = mo;
      performed_mo.lifts = performed_lifts;
      SurfaceExecution se;
      se.surface = sf.id;
      se.planned = rp.coverage;
      se.planned_max_gap = rp.max_gap_m;
      se.performed =
          performed_path.size() >= 2 ? coverage::MeasureCoverage(mesh, performed_path, performed_mo).coverage : 0.0;
      out.surfaces.push_back(se);
    }
  }
  double last_t = -1;
  for (const auto& [t, x] : performed)
    if (t - last_t >= 0.05) {
      out.performed_path.push_back(x);
      last_t = t;
    }
  if (!performed.empty()) out.end_effector = performed.back().second;
  out.performed_samples = performed.size();
  return out;
}

}  // namespace sweep::planner
