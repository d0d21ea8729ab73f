// sweepd: the pipeline services. Each loads its inputs from the store, runs the planner stage
// (the same functions sweep-plan calls, so the documents are the same), stores what it made
// under a new id and replies with the contract document.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "daemon.h"
#include "paths.h"
#include "sweep/robot/load.h"
#include "sweep/core/check.h"
#include "sweep/core/ids.h"
#include "sweep/core/log.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/planner/coverage.h"
#include "sweep/planner/mission.h"
#include "sweep/planner/mission_paths.h"
#include "sweep/planner/perception.h"
#include "sweep/planner/execution.h"
#include "sweep/planner/trajectory.h"
#include "sweep/robot/kinematics.h"
#include "sweep/surface/surface.h"
#include "sweep/transport/bundle.h"
#include "sweep/transport/client.h"
#include "sweep/transport/robot_io.h"

namespace fs = std::filesystem;

namespace sweep::daemon {
namespace {

using planner::Json;

/// A scratch directory under the store that is removed when it goes out of scope.
class Scratch {
 public:
  explicit Scratch(const Daemon& d) : path_(d.store->dir() + "/tmp/" + NewId("job")) {
    fs::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

store::Item Need(const Daemon& d, const std::string& kind, const std::string& id) {
  SWEEP_THROW_UNLESS(!id.empty(), "no {} id given", kind);
  auto it = d.store->Get(kind, id);
  if (!it) SWEEP_THROW(Status::kNotFound, "no {} '{}' in the store", kind, id);
  return *it;
}

std::string ReadBlob(const Daemon& d, const std::string& kind, const std::string& id) {
  std::ifstream in(d.store->BlobPath(kind, id), std::ios::binary);
  SWEEP_THROW_UNLESS(in.good(), "{} '{}' has no data in the store", kind, id);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::optional<geometry::PointCloud> LoadSurfacePoints(const Daemon& d, const std::string& id);

/// The planner's mesh of a stored surface: re-meshed from its stored points when it has them
/// (the same computation as `sweep-plan coverage` of the saved selection, bit for bit; the
/// stored mesh file, written with float normals, is for viewers), else the stored mesh.
geometry::TriangleMesh LoadSurfaceMesh(const Daemon& d, const std::string& id) {
  Need(d, "surface", id);
  if (auto points = LoadSurfacePoints(d, id)) return surface::MeshPointCloud(*points, surface::MeshingOptions{});
  Scratch s(d);
  const std::string ply = s.path() + "/surface.ply";
  fs::copy_file(d.store->BlobPath("surface", id), ply);
  return geometry::LoadMesh(ply);
}

/// The selected points of a stored surface, when they were kept.
std::optional<geometry::PointCloud> LoadSurfacePoints(const Daemon& d, const std::string& id) {
  if (!d.store->Get("surface_points", id)) return std::nullopt;
  Scratch s(d);
  const std::string ply = s.path() + "/points.ply";
  fs::copy_file(d.store->BlobPath("surface_points", id), ply);
  return geometry::LoadPointCloud(ply);
}

/// The tool position p_WE of `model` at joint positions `q` (model order).
geometry::Vec3 ToolPosition(const robot::RobotModel& model, const std::vector<double>& q) {
  return robot::EndEffectorPose(model, Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())))
      .translation();
}

// Numbers in a request: NaN and infinities are refused naming the field (issue 13, one number
// policy); they never stand for "the default".
void RequireFinite(double v, const std::string& field) {
  SWEEP_THROW_UNLESS(std::isfinite(v), "request field {} is {}; a finite number is needed", field, v);
}
void RequireFinite(const geometry::Vec3& v, const std::string& field) {
  for (int k = 0; k < 3; ++k) RequireFinite(v[k], fmt::format("{}[{}]", field, k));
}

void Check(const CancelToken& t, const char* what) {
  if (t.cancelled()) SWEEP_THROW(Status::kCancelled, "{} cancelled by the client", what);
}

struct Pipeline {
  Daemon& d;
  std::shared_ptr<robot::RobotModel> robot;
  std::string robot_problem;
  std::unique_ptr<transport::JointStateMonitor> joints;
  std::mutex scene_mutex_;  // the distance field of the last plan's scene, reused
  std::string scene_key_;
  std::shared_ptr<const motion::DistanceField> scene_field_;
  std::mutex reach_mutex_;  // the robot arm's reachability map, built on first use
  std::shared_ptr<const motion::ReachabilityMap> reach_;

  explicit Pipeline(Daemon& daemon) : d(daemon) {
    if (d.participant) joints = std::make_unique<transport::JointStateMonitor>(*d.participant, d.config.robot);
    std::string urdf = d.config.robot_urdf.empty() ? DefaultRobotUrdf() : d.config.robot_urdf;
    try {
      SWEEP_THROW_UNLESS(!urdf.empty(), "no robot_urdf configured and no default robot installed");
      robot::BodyDofConfig body;
      body.pivot_height_m = d.config.robot_body_pivot_height;
      robot::RobotLoad how;
      how.ee = d.config.robot_ee;
      how.planar_base = d.config.robot_planar_base;
      how.mount_height_m = d.config.robot_mount_height_m;
      if (d.config.robot_body_dofs) how.body = body;
      robot = std::make_shared<robot::RobotModel>(robot::LoadRobot(urdf, how));
      log::Info("robot model {} from {}: {} joints, end effector {}", robot->name(), urdf,
                robot->num_joints(), robot->ee_link());
    } catch (const std::exception& e) {
      robot_problem = e.what();
      log::Warn("no robot model: {} (trajectory requests will fail)", robot_problem);
    }
  }

  const robot::RobotModel& Robot() const {
    if (!robot) SWEEP_THROW(Status::kUnavailable, "this daemon has no robot model: {}", robot_problem);
    return *robot;
  }

  // ---- ProcessScan: scan -> scene --------------------------------------------------------
  transport::Document ProcessScan(const transport::ProcessScanArgs& a, transport::CallContext& ctx) {
    const auto scan = Need(d, "scan", a.scan);
    const auto meta = planner::ParseJson(scan.meta, "scan meta");
    const std::string kind = meta.value("kind", "");
    auto cfg = planner::PerceptionConfigFromJson(
        planner::ParseJson(a.options_json.empty() ? "{}" : a.options_json, "perception options"), "options");
    JobScope job(d, "scan " + a.scan);
    Scratch s(d);
    const auto files = transport::UnpackBundle(d.store->BlobPath("scan", a.scan), s.path() + "/scan", BundleLimits(d.config));
    planner::ScanSource src;
    if (kind == "tum") {
      src.tum_dir = s.path() + "/scan";
    } else if (kind == "rgbd") {
      src.rgbd_dir = s.path() + "/scan";
    } else if (kind == "cloud") {
      SWEEP_THROW_UNLESS(files.size() == 1, "cloud scan '{}' holds {} files, expected 1", a.scan, files.size());
      src.cloud_file = s.path() + "/scan/" + files[0];
    } else {
      SWEEP_THROW(Status::kInvalidArgument, "scan '{}' has unknown kind '{}'", a.scan, kind);
    }
    const std::string id = NewId("scene");
    const CancelToken cancel = ctx.stop.cancel;
    auto scene = planner::ReconstructScene(src, cfg, id, [&](double f) {
      Check(cancel, "scan processing");
      job.Progress(f);
      transport::ProgressUpdate u;
      u.progress = f;
      u.message = "reconstructing";
      ctx.Progress(u);
    });
    Json doc = planner::ToJson(scene);
    doc["scene"] = id;
    doc["scan"] = a.scan;
    const std::string bytes = planner::SerializeScene(scene);
    store::Item it;
    it.kind = "scene";
    it.id = id;
    it.meta = Json{{"scan", a.scan}, {"points", scene.points}, {"segments", scene.segments.size()}}.dump();
    it.doc = doc.dump();
    d.store->PutBytes(it, std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
    log::Info("scan {} -> scene {}: {} points, {} segments", a.scan, id, scene.points, scene.segments.size());
    return {id, it.doc};
  }

  // ---- Select: scene segments / boxes -> meshed surfaces ---------------------------------
  transport::Document Select(const transport::SelectArgs& a, transport::CallContext&) {
    Need(d, "scene", a.scene);
    const auto scene = planner::DeserializeScene(ReadBlob(d, "scene", a.scene), "scene " + a.scene);
    std::vector<perception::OrientedBox> boxes;
    for (std::size_t i = 0; i < a.boxes.size(); ++i) {
      const auto& b = a.boxes[i];
      RequireFinite(b.center, fmt::format("boxes[{}].center", i));
      RequireFinite(b.half_extents, fmt::format("boxes[{}].half_extents", i));
      RequireFinite(b.rpy, fmt::format("boxes[{}].rpy", i));
      perception::OrientedBox o;
      o.center = b.center;
      o.half_extents = b.half_extents;
      o.roll = b.rpy.x();
      o.pitch = b.rpy.y();
      o.yaw = b.rpy.z();
      boxes.push_back(o);
    }
    const auto sel = planner::SelectSurfaces(scene, a.segments, boxes, a.merge);
    Json out = {{"scene", a.scene}, {"surfaces", Json::array()}};
    Scratch s(d);
    std::string first;
    for (const auto& sf : sel) {
      std::string model;
      geometry::TriangleMesh mesh;
      try {
        mesh = surface::MeshPointCloud(sf.points, surface::MeshingOptions{}, &model);
      } catch (const Error& e) {
        SWEEP_THROW(e.status(), "{} of scene {} cannot be meshed: {}", sf.name, a.scene, e.what());
      }
      const std::string id = NewId("surf");
      const std::string ply = s.path() + "/" + id + ".ply";
      geometry::SaveMeshPly(ply, mesh);
      Json entry = {{"surface", id}, {"area", sf.area}, {"points", sf.points.points.size()},
                    {"name", sf.name}, {"model", model}, {"triangles", mesh.faces.size()}};
      store::Item it;
      it.kind = "surface";
      it.id = id;
      Json doc = entry;
      doc["scene"] = a.scene;
      it.meta = doc.dump();
      it.doc = doc.dump();
      // The selected points too: coverage is judged on them, not on the mesh (docs/formats.md#path).
      const std::string pts = s.path() + "/" + id + ".points.ply";
      geometry::SavePointsPly(pts, sf.points);
      store::Item pi;
      pi.kind = "surface_points";
      pi.id = id;
      pi.meta = Json{{"points", sf.points.points.size()}, {"surface", id}}.dump();
      pi.doc = pi.meta;
      d.store->Put(pi, pts);
      d.store->Put(it, ply);
      out["surfaces"].push_back(entry);
      if (first.empty()) first = id;
    }
    return {first, out.dump()};
  }

  // ---- Coverage of a stored surface ------------------------------------------------------
  transport::Document Coverage(const transport::CoverageArgs& a, transport::CallContext&) {
    Need(d, "surface", a.surface);
    RequireFinite(a.width, "width");
    RequireFinite(a.overlap, "overlap");
    RequireFinite(a.standoff, "standoff");
    planner::CoverageOptions o;
    o.width = a.width;
    o.overlap = a.overlap;
    o.standoff = a.standoff;
    o.floor_clearance = d.config.coverage_floor_clearance_m;
    const auto problems = o.Validate();
    SWEEP_THROW_UNLESS(problems.empty(), "coverage options: {}", fmt::join(problems, "; "));
    JobScope job(d, "coverage " + a.surface);
    // A selection is meshed from its points and judged on them, as `sweep-plan coverage` does
    // with the saved selection; a surface stored without them (before points were kept) is
    // planned on its stored mesh.
    const auto points = LoadSurfacePoints(d, a.surface);
    const auto path = points ? planner::PlanCoverageFromCloud(*points, a.surface, o)
                             : planner::PlanCoverage(LoadSurfaceMesh(d, a.surface), a.surface, o);
    Json doc = planner::ToJson(path);
    doc["surface"] = a.surface;
    return {a.surface, doc.dump()};
  }

  // ---- Mission ---------------------------------------------------------------------------
  geometry::Vec3 CurrentEndEffector() {
    // The end of the last execution when there is one, else the robot's rest pose.
    const auto execs = d.store->List("execution", true);
    if (!execs.empty()) {
      const auto j = Json::parse(execs.back().doc, nullptr, false);
      if (j.is_object() && j.contains("end_effector")) return planner::Vec3FromJson(j["end_effector"], "end_effector");
    }
    const auto& m = Robot();
    return ToolPosition(m, CurrentJoints(m));
  }

  transport::Document Mission(const transport::MissionArgs& a, transport::CallContext& ctx) {
    RequireFinite(a.sensor_width, "sensor_width");
    RequireFinite(a.time_limit_s, "time_limit_s");
    if (a.has_start) RequireFinite(a.start, "start");
    planner::MissionInstance inst;
    if (a.surfaces.empty()) {
      SWEEP_THROW_UNLESS(!a.instance_json.empty(), "a mission needs an instance or stored surfaces");
      inst = planner::MissionInstanceFromJson(planner::ParseJson(a.instance_json, "mission instance"), "");
    } else {
      SWEEP_THROW_UNLESS(a.surfaces.size() <= planner::kMaxMissionSurfaces,
                         "{} surfaces; a mission takes at most {}", a.surfaces.size(), planner::kMaxMissionSurfaces);
      for (const auto& id : a.surfaces) {
        planner::MissionSurface s;
        s.id = id;
        s.is_mesh = true;
        s.mesh = LoadSurfaceMesh(d, id);
        inst.surfaces.push_back(std::move(s));
      }
      inst.start = a.has_start ? a.start : CurrentEndEffector();
      inst.sensor_width = a.sensor_width > 0 ? a.sensor_width : 0.05;
      inst.floor_clearance = d.config.coverage_floor_clearance_m;
    }
    if (!a.objective.empty()) inst.objective = planner::ObjectiveFromString(a.objective);
    planner::ValidateMissionInstance(inst);
    planner::MissionOptions o;
    o.solver = a.solver.empty() ? "exact" : a.solver;
    o.time_limit_s = a.time_limit_s > 0 ? a.time_limit_s : d.config.mission_time_limit_s;
    o.seed = a.seed;
    o.Validate();
    JobScope job(d, "mission");
    StopCondition stop = ctx.stop;
    const Deadline limit = Deadline::In(o.time_limit_s + 5);
    if (limit.remaining_s() < stop.deadline.remaining_s()) stop.deadline = limit;
    auto r = planner::PlanMission(inst, o, stop, [&](const planner::MissionProgress& p) {
      transport::ProgressUpdate u;
      u.progress = std::min(1.0, p.elapsed_s / o.time_limit_s);
      u.incumbent = p.incumbent;
      u.lower_bound = p.lower_bound;
      u.gap = p.gap;
      u.elapsed_s = p.elapsed_s;
      job.Progress(u.progress);
      ctx.Progress(u);
    });
    if (!r) throw Error(r.failure().status, r.failure().message);
    const std::string id = NewId("plan");
    Json doc = planner::ToJson(*r);
    doc["plan"] = id;
    store::Item it;
    it.kind = "plan";
    it.id = id;
    it.meta = Json{{"surfaces", inst.surfaces.size()}, {"cost", r->cost}, {"status", r->status},
                   {"objective", planner::ToString(inst.objective)}}
                  .dump();
    it.doc = doc.dump();
    const std::string instance = planner::ToJson(inst).dump();  // the geometry, for trajectories
    d.store->PutBytes(it, std::vector<std::uint8_t>(instance.begin(), instance.end()));
    log::Info("plan {}: {} surfaces, {} cost {:.4f}", id, inst.surfaces.size(), r->status, r->cost);
    return {id, it.doc};
  }

  /// The robot's joints now (its bridge's joint_states, waited for up to 1.5 s: a daemon that
  /// just started has not heard them yet), in model order; the model's rest configuration
  /// (where a fresh sim bridge starts) when no bridge publishes. Throws kInfeasible when the
  /// robot reports a non-finite position: no plan starts from it.
  std::vector<double> CurrentJoints(const robot::RobotModel& model) {
    const auto mid = model.MidConfiguration();
    std::vector<double> q(mid.data(), mid.data() + mid.size());
    std::optional<transport::JointStateInfo> js;
    const Deadline patience = Deadline::In(1.5);
    while (joints && !(js = joints->Latest()) && !patience.expired())
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!js) {
      log::Info("no joint_states from the bridge of '{}': planning from the model's rest configuration",
                d.config.robot);
      return q;
    }
    if (js->names != model.joint_names() || js->position.size() != q.size()) {
      log::Warn("joint_states of '{}' name other joints than the robot model: planning from the rest configuration",
                d.config.robot);
      return q;
    }
    for (std::size_t i = 0; i < q.size(); ++i)
      if (!std::isfinite(js->position[i]))
        SWEEP_THROW(Status::kInfeasible,
                    "cannot plan from the robot's current state: {} is non-finite ({}) in rt/{}/joint_states",
                    js->names[i], js->position[i], d.config.robot);
    return js->position;
  }

  /// The scene a plan's robot must not touch (docs/formats.md#obstacle-scene): the stored clouds of
  /// the scans its surfaces were selected from, as a distance field (kept for the next call).
  /// Null when no surface names a stored scene (a plan from an uploaded instance).
  std::shared_ptr<const motion::DistanceField> PlanScene(const planner::MissionInstance& inst) {
    std::set<std::string> scenes;
    for (const auto& s : inst.surfaces) {
      const auto item = d.store->Get("surface", s.id);
      if (!item) continue;
      const Json j = planner::ParseJson(item->doc, "surface " + s.id);
      if (j.contains("scene") && j["scene"].is_string() && d.store->Get("scene", j["scene"].get<std::string>()))
        scenes.insert(j["scene"].get<std::string>());
    }
    if (scenes.empty()) {
      log::Info("the plan's surfaces name no stored scan: the trajectory is planned without a scene");
      return nullptr;
    }
    const std::string key = fmt::format("{}", fmt::join(scenes, "+"));
    {
      std::lock_guard<std::mutex> lock(scene_mutex_);
      if (scene_key_ == key) return scene_field_;
    }
    std::vector<geometry::Vec3> pts;
    for (const auto& id : scenes) {
      const auto sc = planner::DeserializeScene(ReadBlob(d, "scene", id), "scene " + id);
      pts.insert(pts.end(), sc.cloud.points.begin(), sc.cloud.points.end());
    }
    auto field = planner::SceneFromPoints(pts);
    log::Info("scene of {}: {} points, distance field of {} nodes at {:.3f} m", key, pts.size(),
              field->num_nodes(), field->voxel());
    std::lock_guard<std::mutex> lock(scene_mutex_);
    scene_key_ = key;
    scene_field_ = field;
    return field;
  }

  /// The arm's reachability map for base placement: built once (about a second) and cached in
  /// the store's folder beside the database, so a restarted daemon reads it back.
  std::shared_ptr<const motion::ReachabilityMap> ReachMap(const robot::RobotModel& model, const StopCondition& stop) {
    if (!model.has_planar_base()) return nullptr;
    std::lock_guard<std::mutex> lock(reach_mutex_);
    if (reach_) return reach_;
    auto m = std::make_shared<const motion::ReachabilityMap>(motion::ReachabilityMap::LoadOrBuild(
        model, motion::ReachabilityConfig{}, d.config.store_dir + "/cache", stop));
    log::Info("reachability map of {}: {} bins from {} samples, reach radius {:.2f} m", model.name(),
              m->marked_bins(), m->samples(), m->reach_radius_m());
    if (m->samples() >= motion::ReachabilityConfig{}.samples) reach_ = m;  // not one cut short by a stop
    return m;
  }

  // ---- Trajectory of a plan --------------------------------------------------------------
  transport::Document Trajectory(const transport::TrajectoryArgs& a, transport::CallContext& ctx) {
    const auto plan = Need(d, "plan", a.plan);
    RequireFinite(a.dt, "dt");
    const auto& model = Robot();
    const auto result = planner::MissionResultFromJson(planner::ParseJson(plan.doc, "plan " + a.plan));
    const auto inst = planner::MissionInstanceFromJson(
        planner::ParseJson(ReadBlob(d, "plan", a.plan), "plan instance"), "");
    JobScope job(d, "trajectory " + a.plan);
    const auto paths = [&] {
      try {
        auto r = planner::MissionPaths(inst, result, planner::TrajectoryOptions{}.max_waypoints, ctx.stop);
        if (!r) throw Error(r.failure().status, r.failure().message);
        return std::move(*r);
      } catch (const Error& e) {
        throw Error(e.status(), fmt::format("plan {}: {}", a.plan, e.what()));
      }
    }();
    planner::TrajectoryOptions o;
    o.scene = PlanScene(inst);
    o.base_planner = d.config.trajectory_base_planner;
    o.reachability = ReachMap(model, ctx.stop);
    o.q_start = CurrentJoints(model);
    o.mode = a.mode.empty() ? "onestep" : a.mode;
    o.dt = a.dt > 0 ? a.dt : 0;
    const auto problems = o.Validate();
    SWEEP_THROW_UNLESS(problems.empty(), "trajectory options: {}", fmt::join(problems, "; "));
    auto t = planner::PlanTrajectory(model, paths, o, ctx.stop, [&](double f) {
      transport::ProgressUpdate u;
      u.progress = f;
      job.Progress(f);
      ctx.Progress(u);
    });
    if (!t) throw Error(t.failure().status, t.failure().message);
    const std::string id = NewId("traj");
    Json doc = planner::ToJson(*t);
    doc["trajectory"] = id;
    doc["plan"] = a.plan;
    const int unreached = planner::CountUnreached(*t);
    store::Item it;
    it.kind = "trajectory";
    it.id = id;
    it.meta = Json{{"plan", a.plan}, {"points", t->points.size()}, {"unreached", unreached}}.dump();
    it.doc = doc.dump();
    d.store->Put(it);
    log::Info("trajectory {} of plan {}: {} points, {} waypoints unreached", id, a.plan, t->points.size(), unreached);
    return {id, it.doc};
  }

  // ---- Execute: through the bridge, then the performed path and its coverage ------------
  transport::Document Execute(const transport::ExecuteArgs& a, transport::CallContext& ctx) {
    const auto titem = Need(d, "trajectory", a.trajectory);
    const auto& model = Robot();
    const Json tdoc = planner::ParseJson(titem.doc, "trajectory " + a.trajectory);
    const std::string plan_id = tdoc.value("plan", "");
    const auto traj = planner::TrajectoryFromJson(tdoc);
    SWEEP_THROW_UNLESS(traj.joints == model.joint_names(),
                       "trajectory {} is for other joints than this robot's", a.trajectory);
    const std::string id = NewId("exec");
    // One execution at a time: a second is refused at once, whatever the bridge would say.
    struct ExecutingScope {
      Daemon& d;
      ExecutingScope(Daemon& dd, const std::string& id) : d(dd) {
        std::lock_guard<std::mutex> lk(d.exec_mu);
        if (!d.executing.empty())
          SWEEP_THROW(Status::kUnavailable,
                      "robot '{}' is already executing {}: a second execution is refused (cancel it first)",
                      d.config.robot, d.executing);
        d.executing = id;
      }
      ~ExecutingScope() {
        std::lock_guard<std::mutex> lk(d.exec_mu);
        d.executing.clear();
      }
    } executing(d, id);
    JobScope job(d, "execution " + id);
    transport::ClientOptions co;
    co.robot = d.config.robot;
    co.ns = d.config.robot + "/bridge";
    co.peer = "sweep-bridge";
    co.timeout_s = 10;
    transport::ServiceClient bridge(*d.participant, co);
    // The bridge follows this heartbeat: if sweepd dies mid-execution, the robot stops. It is
    // also the fallback of a cancel: 1 s after one, the beats end whatever became of the
    // Cancel request, and the bridge stops on its own within its heartbeat timeout.
    struct Beat {
      transport::HeartbeatPublisher* h;
      Beat(transport::HeartbeatPublisher* hb, const std::string& id, CancelToken cancel) : h(hb) {
        if (h) h->Begin(id, std::move(cancel), 1.0);
      }
      ~Beat() {
        if (h) h->End();
      }
    } beat(d.heartbeat, id, ctx.stop.cancel);
    transport::JobOptions o;
    o.timeout_s = (traj.points.empty() ? 0 : traj.points.back().t) + 60;
    o.cancel = ctx.stop.cancel;
    o.feedback = [&](const transport::ProgressUpdate& u) {
      job.Progress(u.progress);
      ctx.Progress(u);
    };
    if (ctx.stop.cancel.cancelled()) SWEEP_THROW(Status::kCancelled, "execution {} cancelled before it started", id);
    log::Info("execution {} of trajectory {}: {} points, {:.1f} s", id, a.trajectory, traj.points.size(),
              traj.points.empty() ? 0.0 : traj.points.back().t);
    auto r = bridge.BridgeExecute({id, titem.doc}, o);
    if (!r) throw Error(r.failure().status, "sweep-bridge: " + r.failure().message);
    contracts::BridgeResult res;
    try {
      res = contracts::BridgeResultFromJson(planner::ParseJson(r->json, "bridge result"));
    } catch (const Error& e) {  // the robot may have moved: say so, this is no bad request
      SWEEP_THROW(Status::kInternal, "execution {}: sweep-bridge's answer is malformed ({}); the robot may have moved, "
                  "see sweep-bridge's log", id, e.what());
    }
    std::optional<planner::MissionInstance> inst;
    if (!plan_id.empty() && d.store->Get("plan", plan_id))
      inst = planner::MissionInstanceFromJson(planner::ParseJson(ReadBlob(d, "plan", plan_id), "plan instance"), "");
    const planner::ExecutionComparison cmp = planner::CompareExecution(model, traj, res.samples, inst ? &*inst : nullptr);
    Json cov = Json::array();
    for (const auto& sf : cmp.surfaces)
      cov.push_back({{"surface", sf.surface}, {"planned", sf.planned}, {"performed", sf.performed},
                     {"planned_max_gap", sf.planned_max_gap}});
    Json doc = {{"execution", id}, {"status", res.status}, {"message", res.message},
                {"trajectory", a.trajectory}, {"plan", plan_id}, {"coverage", cov},
                {"duration_s", res.duration_s}, {"max_tracking_error", res.max_tracking_error},
                {"clamps", contracts::ToJson(res.clamps)}, {"loop", contracts::ToJson(res.loop)},
                {"stop", contracts::ToJson(res.stop)}, {"backend", res.backend},
                {"final_error", res.final_error},
                {"performed_samples", cmp.performed_samples}};
    if (cmp.end_effector) doc["end_effector"] = planner::ToJson(*cmp.end_effector);
    // Planned and performed tool paths (W, m; performed decimated to 20 Hz) for the report.
    Json planned_xyz = Json::array(), performed_xyz = Json::array();
    for (const auto& x : cmp.planned_path) planned_xyz.push_back(planner::ToJson(x));
    for (const auto& x : cmp.performed_path) performed_xyz.push_back(planner::ToJson(x));
    doc["planned_path"] = planned_xyz;
    doc["performed_path"] = performed_xyz;
    store::Item it;
    it.kind = "execution";
    it.id = id;
    it.meta = Json{{"trajectory", a.trajectory}, {"plan", plan_id}, {"status", doc["status"]}}.dump();
    it.doc = doc.dump();
    const std::string raw = r->json;
    d.store->PutBytes(it, std::vector<std::uint8_t>(raw.begin(), raw.end()));
    log::Info("execution {}: {}", id, doc["status"].get<std::string>());
    return {id, it.doc};
  }
};

const bool kPipeline = RegisterHandlers([](Daemon& d, transport::ServiceHost& host) {
  auto p = std::make_shared<Pipeline>(d);
  host.OnProcessScan([p](const auto& a, auto& ctx) { return p->ProcessScan(a, ctx); });
  host.OnSelect([p](const auto& a, auto& ctx) { return p->Select(a, ctx); });
  host.OnCoverage([p](const auto& a, auto& ctx) { return p->Coverage(a, ctx); });
  host.OnMission([p](const auto& a, auto& ctx) { return p->Mission(a, ctx); });
  host.OnTrajectory([p](const auto& a, auto& ctx) { return p->Trajectory(a, ctx); });
  host.OnExecute([p](const auto& a, auto& ctx) { return p->Execute(a, ctx); });
});

}  // namespace
}  // namespace sweep::daemon
