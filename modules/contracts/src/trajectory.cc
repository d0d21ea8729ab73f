#include "sweep/contracts/trajectory.h"

#include <fmt/format.h>

#include <cmath>

#include "sweep/core/check.h"

namespace sweep::contracts {

using motion::Trajectory;
using motion::TrajectoryPoint;

Json ToJson(const Trajectory& tr) {
  Json points = Json::array();
  for (const auto& p : tr.points) {
    points.push_back({{"t", p.t},
                      {"q", p.q},
                      {"waypoint", p.waypoint},
                      {"surface", p.surface},
                      {"pos_err", p.pos_err},
                      {"ang_err", p.ang_err},
                      {"limit_violation", p.limit_violation},
                      {"reached", p.reached}});
    if (!p.why.empty()) points.back()["why"] = p.why;
    if (std::isfinite(p.clearance)) points.back()["clearance"] = p.clearance;
  }
  Json out{{"format", "sweep.trajectory.v1"}, {"robot", tr.robot},   {"mode", tr.mode},
           {"ee", tr.ee},                     {"joints", tr.joints}, {"seconds", tr.seconds},
           {"points", std::move(points)}};
  if (!tr.transits.empty()) {
    Json t = Json::array();
    for (const auto& r : tr.transits) {
      t.push_back({{"point", r.point},
                   {"planner", r.planner},
                   {"solved", r.solved},
                   {"seconds", r.seconds},
                   {"length", r.length},
                   {"base_length_m", r.base_length_m},
                   {"vertices", r.vertices}});
      if (!r.failure.empty()) t.back()["failure"] = r.failure;
    }
    out["transits"] = std::move(t);
  }
  return out;
}

Trajectory TrajectoryFromJson(const Json& j) {
  SWEEP_THROW_UNLESS(j.is_object(), "trajectory: expected a JSON object");
  const std::string format = StringField(j, "format", "trajectory");
  SWEEP_THROW_UNLESS(format == "sweep.trajectory.v1", "trajectory.format must be sweep.trajectory.v1, got '{}'", format);
  Trajectory tr;
  tr.robot = StringField(j, "robot", "trajectory");
  tr.mode = StringField(j, "mode", "trajectory");
  tr.ee = StringField(j, "ee", "trajectory");
  tr.seconds = NumberField(j, "seconds", "trajectory", 0.0);
  SWEEP_THROW_UNLESS(j.contains("joints") && j["joints"].is_array(), "trajectory.joints must be an array");
  for (std::size_t i = 0; i < j["joints"].size(); ++i) {
    SWEEP_THROW_UNLESS(j["joints"][i].is_string(), "trajectory.joints[{}] must be a string", i);
    tr.joints.push_back(j["joints"][i].get<std::string>());
  }
  SWEEP_THROW_UNLESS(j.contains("points") && j["points"].is_array(), "trajectory.points must be an array");
  for (std::size_t k = 0; k < j["points"].size(); ++k) {
    const Json& pj = j["points"][k];
    const std::string where = fmt::format("trajectory.points[{}]", k);
    TrajectoryPoint p;
    p.t = NumberField(pj, "t", where);
    SWEEP_THROW_UNLESS(pj.contains("q") && pj["q"].is_array(), "{}.q must be an array", where);
    for (std::size_t i = 0; i < pj["q"].size(); ++i) {
      SWEEP_THROW_UNLESS(pj["q"][i].is_number(), "{}.q[{}] must be a number", where, i);
      p.q.push_back(pj["q"][i].get<double>());
    }
    p.waypoint = static_cast<int>(IntField(pj, "waypoint", where, -1, 2147483647, -1));
    if (pj.contains("surface")) p.surface = StringField(pj, "surface", where);
    p.pos_err = NumberField(pj, "pos_err", where, 0.0);
    p.ang_err = NumberField(pj, "ang_err", where, 0.0);
    p.limit_violation = NumberField(pj, "limit_violation", where, 0.0);
    if (pj.contains("why")) p.why = StringField(pj, "why", where);
    if (pj.contains("clearance")) p.clearance = NumberField(pj, "clearance", where);
    if (pj.contains("reached")) {
      SWEEP_THROW_UNLESS(pj["reached"].is_boolean(), "{}.reached must be true or false", where);
      p.reached = pj["reached"].get<bool>();
    }
    tr.points.push_back(std::move(p));
  }
  if (j.contains("transits")) {
    SWEEP_THROW_UNLESS(j["transits"].is_array(), "trajectory.transits must be an array");
    for (std::size_t k = 0; k < j["transits"].size(); ++k) {
      const Json& tj = j["transits"][k];
      const std::string where = fmt::format("trajectory.transits[{}]", k);
      SWEEP_THROW_UNLESS(tj.is_object(), "{} must be an object", where);
      motion::TransitRecord r;
      r.point = static_cast<int>(IntField(tj, "point", where, 0, 2147483647));
      r.planner = StringField(tj, "planner", where);
      if (tj.contains("solved")) {
        SWEEP_THROW_UNLESS(tj["solved"].is_boolean(), "{}.solved must be true or false", where);
        r.solved = tj["solved"].get<bool>();
      }
      r.seconds = NumberField(tj, "seconds", where, 0.0);
      r.length = NumberField(tj, "length", where, 0.0);
      r.base_length_m = NumberField(tj, "base_length_m", where, 0.0);
      r.vertices = static_cast<int>(IntField(tj, "vertices", where, 0, 2147483647, 2));
      if (tj.contains("failure")) r.failure = StringField(tj, "failure", where);
      tr.transits.push_back(std::move(r));
    }
  }
  return tr;
}

}  // namespace sweep::contracts
