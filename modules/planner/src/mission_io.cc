// JSON formats sweep.mission.v1 and sweep.mission_result.v1 (docs/formats.md#mission, #mission-result).
#include <cmath>
#include <filesystem>
#include <set>

#include "sweep/core/check.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/geometry/polygon.h"
#include "sweep/geometry/surface_map.h"
#include "sweep/planner/coverage.h"
#include "sweep/planner/mission.h"

namespace sweep::planner {

using geometry::Vec3;

std::string ToString(Objective o) { return o == Objective::kTotal ? "total" : "transit"; }

Objective ObjectiveFromString(const std::string& s, const std::string& field) {
  if (s == "transit") return Objective::kTransit;
  if (s == "total") return Objective::kTotal;
  SWEEP_THROW(Status::kInvalidArgument, "{} must be \"transit\" or \"total\", got \"{}\"", field, s);
}

void MissionOptions::Validate() const {
  std::string p;
  if (solver != "exact" && solver != "paper-milp")
    p += fmt::format("solver must be \"exact\" or \"paper-milp\", got \"{}\"; ", solver);
  if (!(time_limit_s > 0) || !std::isfinite(time_limit_s))
    p += fmt::format("time limit must be > 0 s and finite, got {}; ", time_limit_s);
  if (!p.empty()) throw Error(Status::kInvalidArgument, "mission options: " + p.substr(0, p.size() - 2));
}

namespace {

std::vector<Vec3> RingFromJson(const Json& j, const std::string& field) {
  SWEEP_THROW_UNLESS(j.is_array(), "{} must be an array of [x,y,z] points", field);
  SWEEP_THROW_UNLESS(j.size() >= 3, "{} must have at least 3 vertices, got {}", field, j.size());
  std::vector<Vec3> ring;
  for (std::size_t i = 0; i < j.size(); ++i) ring.push_back(Vec3FromJson(j[i], fmt::format("{}[{}]", field, i)));
  return ring;
}

geometry::TriangleMesh InlineMesh(const Json& j, const std::string& field) {
  geometry::TriangleMesh m;
  SWEEP_THROW_UNLESS(j.contains("vertices") && j["vertices"].is_array(), "{}.vertices must be an array", field);
  SWEEP_THROW_UNLESS(j.contains("faces") && j["faces"].is_array(), "{}.faces must be an array", field);
  for (std::size_t i = 0; i < j["vertices"].size(); ++i)
    m.vertices.push_back(Vec3FromJson(j["vertices"][i], fmt::format("{}.vertices[{}]", field, i)));
  for (std::size_t i = 0; i < j["faces"].size(); ++i) {
    const Json& f = j["faces"][i];
    SWEEP_THROW_UNLESS(f.is_array() && f.size() == 3, "{}.faces[{}] must be 3 vertex indices", field, i);
    std::array<int, 3> t;
    for (int k = 0; k < 3; ++k) {
      SWEEP_THROW_UNLESS(f[k].is_number_integer(), "{}.faces[{}][{}] must be an integer", field, i, k);
      t[k] = f[k].get<int>();
      SWEEP_THROW_UNLESS(t[k] >= 0 && t[k] < static_cast<int>(m.vertices.size()),
                         "{}.faces[{}][{}] = {} out of range (0..{})", field, i, k, t[k], m.vertices.size() - 1);
    }
    m.faces.push_back(t);
  }
  return m;
}

Json MeshJson(const geometry::TriangleMesh& m) {
  Json v = Json::array(), f = Json::array();
  for (const Vec3& p : m.vertices) v.push_back(ToJson(p));
  for (const auto& t : m.faces) f.push_back({t[0], t[1], t[2]});
  return {{"vertices", v}, {"faces", f}};
}

}  // namespace

namespace {

// A planar ring's area from the cross products of a fan (the ring need not lie in z = 0).
double RingArea(const std::vector<Vec3>& ring) {
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = 0; i < ring.size(); ++i) sum += ring[i].cross(ring[(i + 1) % ring.size()]);
  return sum.norm() / 2;
}

}  // namespace

void ValidateMissionInstance(const MissionInstance& in) {
  SWEEP_THROW_UNLESS(in.start.allFinite(), "start must be finite");
  for (int k = 0; k < 3; ++k)
    SWEEP_THROW_UNLESS(std::isfinite(in.weights[k]) && in.weights[k] > 0, "weights[{}] must be > 0 and finite, got {}", k,
                       in.weights[k]);
  SWEEP_THROW_UNLESS(std::isfinite(in.sensor_width) && in.sensor_width > 0, "sensor_width must be > 0, got {}",
                     in.sensor_width);
  SWEEP_THROW_UNLESS(in.floor_clearance >= 0 && in.floor_clearance <= 1, "floor_clearance must be in [0, 1] m, got {}",
                     in.floor_clearance);
  SWEEP_THROW_UNLESS(!in.surfaces.empty(), "surfaces must not be empty");
  SWEEP_THROW_UNLESS(in.surfaces.size() <= kMaxMissionSurfaces,
                     "{} surfaces; a mission takes at most {} (split the work into several missions)",
                     in.surfaces.size(), kMaxMissionSurfaces);
  std::set<std::string> ids;
  double area = 0;
  for (std::size_t i = 0; i < in.surfaces.size(); ++i) {
    const MissionSurface& s = in.surfaces[i];
    const std::string where = fmt::format("surfaces[{}]", i);
    SWEEP_THROW_UNLESS(!s.id.empty(), "{}.id must be a non-empty string", where);
    SWEEP_THROW_UNLESS(ids.insert(s.id).second, "{}.id \"{}\" is a duplicate surface id", where, s.id);
    if (s.is_mesh) {
      geometry::ValidateMesh(s.mesh, where + ".mesh");
    } else {
      SWEEP_THROW_UNLESS(s.polygon.outer.size() >= 3, "{}.polygon must have at least 3 vertices, got {}", where,
                         s.polygon.outer.size());
      geometry::ValidatePolygon3(s.polygon, where + ".polygon");
    }
    if (s.is_mesh) {
      area += geometry::MeshArea(s.mesh);
    } else {
      area += RingArea(s.polygon.outer);
      for (const auto& h : s.polygon.holes) area -= RingArea(h);
    }
  }
  // The size of the work, before it is done: every surface's coverage path is planned (by the
  // `total` objective now, by the trajectory stage later) at this sensor width.
  CoverageOptions co;
  co.width = in.sensor_width;
  const double waypoints = EstimateCoverageWaypoints(area, co);
  SWEEP_THROW_UNLESS(waypoints <= static_cast<double>(co.max_waypoints),
                     "the mission's surfaces ({:.4g} m^2 in all) at sensor_width {} m would need about {:.3g} coverage "
                     "waypoints, more than {}; use a wider sensor width, fewer surfaces per mission, or check the "
                     "unit (a mesh in millimetres?)", area, in.sensor_width, waypoints, co.max_waypoints);
}

MissionInstance MissionInstanceFromJson(const Json& j, const std::string& base_dir) {
  SWEEP_THROW_UNLESS(j.is_object(), "mission instance must be a JSON object");
  if (j.contains("format")) {
    SWEEP_THROW_UNLESS(j["format"].is_string() && j["format"].get<std::string>() == "sweep.mission.v1",
                       "format must be \"sweep.mission.v1\", got {}", j["format"].dump());
  }
  MissionInstance in;
  SWEEP_THROW_UNLESS(j.contains("start"), "start is missing");
  in.start = Vec3FromJson(j["start"], "start");
  if (j.contains("weights")) in.weights = Vec3FromJson(j["weights"], "weights");
  if (j.contains("objective")) {
    SWEEP_THROW_UNLESS(j["objective"].is_string(), "objective must be a string");
    in.objective = ObjectiveFromString(j["objective"].get<std::string>());
  }
  in.sensor_width = NumberField(j, "sensor_width", "instance", 0.05);
  in.floor_clearance = NumberField(j, "floor_clearance", "instance", 0.0);
  SWEEP_THROW_UNLESS(j.contains("surfaces") && j["surfaces"].is_array(), "surfaces must be an array");
  const Json& ss = j["surfaces"];
  for (std::size_t i = 0; i < ss.size(); ++i) {
    const std::string where = fmt::format("surfaces[{}]", i);
    const Json& s = ss[i];
    SWEEP_THROW_UNLESS(s.is_object(), "{} must be an object", where);
    MissionSurface m;
    SWEEP_THROW_UNLESS(s.contains("id") && s["id"].is_string(), "{}.id must be a string", where);
    m.id = s["id"].get<std::string>();
    const bool has_poly = s.contains("polygon"), has_mesh = s.contains("mesh");
    SWEEP_THROW_UNLESS(has_poly != has_mesh, "{} must have exactly one of \"polygon\" or \"mesh\"", where);
    if (has_poly) {
      m.polygon.outer = RingFromJson(s["polygon"], where + ".polygon");
      if (s.contains("holes")) {
        SWEEP_THROW_UNLESS(s["holes"].is_array(), "{}.holes must be an array of rings", where);
        for (std::size_t h = 0; h < s["holes"].size(); ++h)
          m.polygon.holes.push_back(RingFromJson(s["holes"][h], fmt::format("{}.holes[{}]", where, h)));
      }
    } else {
      m.is_mesh = true;
      if (s["mesh"].is_string()) {
        const std::string file = s["mesh"].get<std::string>();
        // Without a base directory (a request from the network) no file is read: a request
        // must not make the daemon open files of its host (issue 13).
        SWEEP_THROW_UNLESS(!base_dir.empty(),
                           "{}.mesh: a file name ('{}') is not accepted here: no file named by a request is read; "
                           "give the mesh inline {{\"vertices\", \"faces\"}} (sweepctl mission does) or use stored surfaces",
                           where, file);
        std::filesystem::path p(file);
        if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
        SWEEP_THROW_UNLESS(std::filesystem::exists(p), "{}.mesh: file '{}' does not exist", where, p.string());
        m.mesh = geometry::LoadMesh(p.string());
        m.mesh_file = p.string();
      } else {
        SWEEP_THROW_UNLESS(s["mesh"].is_object(), "{}.mesh must be a file name or {{\"vertices\", \"faces\"}}", where);
        m.mesh = InlineMesh(s["mesh"], where + ".mesh");
      }
    }
    in.surfaces.push_back(std::move(m));
  }
  ValidateMissionInstance(in);
  return in;
}

MissionInstance LoadMissionInstance(const std::string& path) {
  Json j;
  try {
    j = LoadJsonFile(path);
  } catch (const nlohmann::json::exception& e) {
    // nlohmann reports a number beyond double range (1e999) as out_of_range, not parse_error.
    SWEEP_THROW(Status::kInvalidArgument, "{}: not valid JSON: {}", path, e.what());
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  try {
    return MissionInstanceFromJson(j, dir.string());
  } catch (const Error& e) {
    throw Error(e.status(), fmt::format("{}: {}", path, e.what()));
  }
}

Json ToJson(const MissionInstance& in) {
  Json ss = Json::array();
  for (const MissionSurface& s : in.surfaces) {
    Json o{{"id", s.id}};
    if (s.is_mesh) {
      o["mesh"] = MeshJson(s.mesh);
    } else {
      Json ring = Json::array();
      for (const Vec3& p : s.polygon.outer) ring.push_back(ToJson(p));
      o["polygon"] = ring;
      if (!s.polygon.holes.empty()) {
        Json hs = Json::array();
        for (const auto& h : s.polygon.holes) {
          Json r = Json::array();
          for (const Vec3& p : h) r.push_back(ToJson(p));
          hs.push_back(r);
        }
        o["holes"] = hs;
      }
    }
    ss.push_back(o);
  }
  Json out{{"format", "sweep.mission.v1"}, {"start", ToJson(in.start)}, {"weights", ToJson(in.weights)},
           {"objective", ToString(in.objective)}, {"sensor_width", in.sensor_width}, {"surfaces", ss}};
  if (in.floor_clearance > 0) out["floor_clearance"] = in.floor_clearance;
  return out;
}

Json ToJson(const MissionResult& r) {
  Json seq = Json::array();
  for (const MissionStep& s : r.sequence) {
    Json o{{"surface", s.surface}, {"entry", ToJson(s.entry)}, {"exit", ToJson(s.exit)}, {"path_length", s.path_length}};
    if (s.variant >= 0) o["variant"] = s.variant, o["variant_name"] = s.variant_name, o["reversed"] = s.reversed;
    seq.push_back(o);
  }
  Json j{{"format", "sweep.mission_result.v1"},
         {"status", r.status},
         {"solver", r.solver},
         {"objective", r.objective},
         {"start", ToJson(r.start)},
         {"weights", ToJson(r.weights)},
         {"cost", r.cost},
         {"lower_bound", r.lower_bound},
         {"gap", r.gap},
         {"seconds", r.seconds},
         {"sequence", seq}};
  if (!r.method.empty()) j["method"] = r.method;
  if (!r.bound_method.empty()) j["bound_method"] = r.bound_method;
  if (r.solver == "paper-milp") j["milp_proven"] = r.milp_proven, j["milp_objective"] = r.milp_objective;
  return j;
}

MissionResult MissionResultFromJson(const Json& j) {
  SWEEP_THROW_UNLESS(j.is_object(), "mission result must be a JSON object");
  SWEEP_THROW_UNLESS(StringField(j, "format", "result") == "sweep.mission_result.v1",
                     "result.format must be \"sweep.mission_result.v1\"");
  MissionResult r;
  r.status = StringField(j, "status", "result");
  SWEEP_THROW_UNLESS(r.status == "optimal" || r.status == "feasible" || r.status == "infeasible" || r.status == "error",
                     "result.status \"{}\" is not optimal|feasible|infeasible|error", r.status);
  r.solver = StringField(j, "solver", "result");
  r.objective = StringField(j, "objective", "result");
  ObjectiveFromString(r.objective, "result.objective");
  SWEEP_THROW_UNLESS(j.contains("start"), "result.start is missing");
  r.start = Vec3FromJson(j["start"], "result.start");
  SWEEP_THROW_UNLESS(j.contains("weights"), "result.weights is missing");
  r.weights = Vec3FromJson(j["weights"], "result.weights");
  r.cost = NumberField(j, "cost", "result");
  r.lower_bound = NumberField(j, "lower_bound", "result");
  r.gap = NumberField(j, "gap", "result");
  r.seconds = NumberField(j, "seconds", "result");
  if (j.contains("method") && j["method"].is_string()) r.method = j["method"].get<std::string>();
  if (j.contains("bound_method") && j["bound_method"].is_string()) r.bound_method = j["bound_method"].get<std::string>();
  if (j.contains("milp_proven") && j["milp_proven"].is_boolean()) r.milp_proven = j["milp_proven"].get<bool>();
  if (j.contains("milp_objective") && j["milp_objective"].is_number()) r.milp_objective = j["milp_objective"].get<double>();
  SWEEP_THROW_UNLESS(j.contains("sequence") && j["sequence"].is_array(), "result.sequence must be an array");
  for (std::size_t i = 0; i < j["sequence"].size(); ++i) {
    const Json& s = j["sequence"][i];
    const std::string where = fmt::format("result.sequence[{}]", i);
    MissionStep st;
    st.surface = StringField(s, "surface", where);
    SWEEP_THROW_UNLESS(s.contains("entry") && s.contains("exit"), "{} needs entry and exit", where);
    st.entry = Vec3FromJson(s["entry"], where + ".entry");
    st.exit = Vec3FromJson(s["exit"], where + ".exit");
    st.path_length = NumberField(s, "path_length", where, 0.0);
    if (s.contains("variant") && s["variant"].is_number_integer()) st.variant = s["variant"].get<int>();
    if (s.contains("variant_name") && s["variant_name"].is_string()) st.variant_name = s["variant_name"].get<std::string>();
    if (s.contains("reversed") && s["reversed"].is_boolean()) st.reversed = s["reversed"].get<bool>();
    r.sequence.push_back(st);
  }
  return r;
}

}  // namespace sweep::planner
