#pragma once
// Domain types of the service-level messages that belong to no algorithm module.

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::transport {

/// `sweepctl status`.
struct StatusInfo {
  std::string robot, state, version;
  double uptime_s = 0;
  std::uint32_t scans = 0, scenes = 0, surfaces = 0, plans = 0, trajectories = 0, executions = 0;
  std::uint32_t workers = 0;
  std::uint64_t requests_served = 0;
  std::uint32_t uploads_in_progress = 0;
  std::string store_path;
};

/// One stored plan in `sweepctl plans`.
struct PlanSummary {
  std::string plan, created;
  std::uint32_t surfaces = 0;
  double cost = 0;
  std::string status;
};

/// The fleet topic (one per robot and component).
struct RobotStatusInfo {
  std::string robot, component, state, version, plan, detail;
  double uptime_s = 0;
  double progress = -1;
  std::int64_t stamp_ns = 0;
  bool alive = true;  ///< false once the liveliness lease of its writer expired
};

/// Progress of a long job (action feedback).
struct ProgressUpdate {
  double progress = -1;  ///< 0..1, < 0 unknown
  double elapsed_s = 0;
  double incumbent = 0, lower_bound = 0, gap = 0;
  std::string message;
};

// ---- Pipeline services: typed arguments, the answer is a stored id + the contract document.

/// A pipeline service's answer: the id of what it stored and its JSON document
/// (docs/formats.md: sweep.scene.v1, {"surfaces": ...}, sweep.path.v1, ...).
struct Document {
  std::string id;
  std::string json;
};

struct ProcessScanArgs {
  std::string scan;                 ///< an uploaded scan's id
  std::string options_json = "{}";  ///< perception options, {} = daemon defaults
};

/// An oriented box in W: centre (m), half extents (m), roll/pitch/yaw (rad).
struct SelectBox {
  geometry::Vec3 center = geometry::Vec3::Zero();
  geometry::Vec3 half_extents = geometry::Vec3::Zero();
  geometry::Vec3 rpy = geometry::Vec3::Zero();
};

struct SelectArgs {
  std::string scene;
  std::vector<int> segments;
  std::vector<SelectBox> boxes;
  bool merge = false;
};

struct CoverageArgs {
  std::string surface;
  double width = 0.05;     ///< sensor width, m
  double overlap = 0.0;    ///< fraction of the width, [0, 1)
  double standoff = 0.0;   ///< m
};

struct MissionArgs {
  std::string instance_json;          ///< sweep.mission.v1, meshes inline; used if surfaces empty
  std::vector<std::string> surfaces;  ///< stored surface ids
  bool has_start = false;
  geometry::Vec3 start = geometry::Vec3::Zero();
  std::string solver = "exact";
  std::string objective;              ///< "" = the instance's / transit
  double sensor_width = 0.05;         ///< m
  double time_limit_s = 10.0;
  std::uint64_t seed = 1;
};

struct TrajectoryArgs {
  std::string plan;
  std::string mode = "onestep";  ///< onestep | trajopt
  double dt = 0;                 ///< s, <= 0: daemon default
};

struct ExecuteArgs {
  std::string trajectory;
};

/// sweepd -> sweep-bridge: a trajectory document to stream.
struct BridgeExecuteArgs {
  std::string execution;
  std::string trajectory_json;  ///< sweep.trajectory.v1
};

/// The robot's joints (rt/<robot>/joint_states).
struct JointStateInfo {
  std::string robot;
  std::int64_t stamp_ns = 0;
  std::vector<std::string> names;
  std::vector<double> position, velocity;
};

/// One e-stop command or acknowledgement as it travels (rt/<robot>/estop, rt/<robot>/estop_ack).
struct EstopCommand {
  bool engaged = false;
  std::string source;
  std::int64_t stamp_ns = 0;  ///< the sender's wall clock; identifies the command
};
struct EstopAckInfo {
  bool engaged = false;
  std::string source;
  std::int64_t command_stamp_ns = 0;  ///< the command acknowledged (0: state loaded at start)
  std::int64_t stamp_ns = 0;
  bool persisted = false;
  std::string detail;
};

struct GetDocumentArgs {
  std::string kind, id;
};

/// The store service (sweepctl store): op usage | gc | gc-dry-run | pin | unpin.
struct StoreArgs {
  std::string op, kind, id;
};

}  // namespace sweep::transport
