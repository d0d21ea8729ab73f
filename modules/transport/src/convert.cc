#include "convert.h"

#include "sweep/core/check.h"

namespace sweep::transport::detail {

namespace {
template <std::size_t N>
void SetChecked(char (&field)[N], const std::string& value, const char* what) {
  SWEEP_THROW_UNLESS(value.size() < N, "{} '{}' is longer than {} characters", what, value, N - 1);
  CopyBounded(field, N, value);
}
void ToIdl(const geometry::Vec3& v, sweep_v1_Vec3& m) {
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
}
geometry::Vec3 FromIdl(const sweep_v1_Vec3& m) { return {m.x, m.y, m.z}; }
void SetString(char*& field, const std::string& value) {
  dds_free(field);
  field = DupString(value);
}
}  // namespace

void ToIdl(const ProcessScanArgs& d, sweep_v1_ProcessScanRequest& m) {
  SetChecked(m.scan, d.scan, "scan id");
  SetString(m.options_json, d.options_json);
}
ProcessScanArgs FromIdl(const sweep_v1_ProcessScanRequest& m) {
  return ProcessScanArgs{m.scan, Str(m.options_json)};
}

void ToIdl(const SelectArgs& d, sweep_v1_SelectRequest& m) {
  SetChecked(m.scene, d.scene, "scene id");
  AllocSeq<dds_sequence_long, std::int32_t>(m.segments, d.segments.size());
  for (std::size_t i = 0; i < d.segments.size(); ++i) m.segments._buffer[i] = d.segments[i];
  AllocSeq<dds_sequence_sweep_v1_SelectBox, sweep_v1_SelectBox>(m.boxes, d.boxes.size());
  for (std::size_t i = 0; i < d.boxes.size(); ++i) {
    ToIdl(d.boxes[i].center, m.boxes._buffer[i].center);
    ToIdl(d.boxes[i].half_extents, m.boxes._buffer[i].half_extents);
    ToIdl(d.boxes[i].rpy, m.boxes._buffer[i].rpy);
  }
  m.merge = d.merge;
}
SelectArgs FromIdl(const sweep_v1_SelectRequest& m) {
  SelectArgs d;
  d.scene = m.scene;
  for (std::uint32_t i = 0; i < m.segments._length; ++i) d.segments.push_back(m.segments._buffer[i]);
  for (std::uint32_t i = 0; i < m.boxes._length; ++i) {
    SelectBox b;
    b.center = FromIdl(m.boxes._buffer[i].center);
    b.half_extents = FromIdl(m.boxes._buffer[i].half_extents);
    b.rpy = FromIdl(m.boxes._buffer[i].rpy);
    d.boxes.push_back(b);
  }
  d.merge = m.merge;
  return d;
}

void ToIdl(const CoverageArgs& d, sweep_v1_CoverageRequest& m) {
  SetChecked(m.surface, d.surface, "surface id");
  m.width = d.width;
  m.overlap = d.overlap;
  m.standoff = d.standoff;
}
CoverageArgs FromIdl(const sweep_v1_CoverageRequest& m) {
  return CoverageArgs{m.surface, m.width, m.overlap, m.standoff};
}

void ToIdl(const MissionArgs& d, sweep_v1_MissionRequest& m) {
  SetString(m.instance_json, d.instance_json);
  AllocSeq<dds_sequence_string64, char[65]>(m.surfaces, d.surfaces.size());
  for (std::size_t i = 0; i < d.surfaces.size(); ++i)
    SetChecked(m.surfaces._buffer[i], d.surfaces[i], "surface id");
  m.has_start = d.has_start;
  ToIdl(d.start, m.start);
  SetChecked(m.solver, d.solver, "solver");
  SetChecked(m.objective, d.objective, "objective");
  m.sensor_width = d.sensor_width;
  m.time_limit_s = d.time_limit_s;
  m.seed = d.seed;
}
MissionArgs FromIdl(const sweep_v1_MissionRequest& m) {
  MissionArgs d;
  d.instance_json = Str(m.instance_json);
  for (std::uint32_t i = 0; i < m.surfaces._length; ++i) d.surfaces.emplace_back(m.surfaces._buffer[i]);
  d.has_start = m.has_start;
  d.start = FromIdl(m.start);
  d.solver = m.solver;
  d.objective = m.objective;
  d.sensor_width = m.sensor_width;
  d.time_limit_s = m.time_limit_s;
  d.seed = m.seed;
  return d;
}

void ToIdl(const TrajectoryArgs& d, sweep_v1_TrajectoryRequest& m) {
  SetChecked(m.plan, d.plan, "plan id");
  SetChecked(m.mode, d.mode, "mode");
  m.dt = d.dt;
}
TrajectoryArgs FromIdl(const sweep_v1_TrajectoryRequest& m) { return TrajectoryArgs{m.plan, m.mode, m.dt}; }

void ToIdl(const ExecuteArgs& d, sweep_v1_ExecuteRequest& m) {
  SetChecked(m.trajectory, d.trajectory, "trajectory id");
}
ExecuteArgs FromIdl(const sweep_v1_ExecuteRequest& m) { return ExecuteArgs{m.trajectory}; }

void ToIdl(const GetDocumentArgs& d, sweep_v1_GetDocumentRequest& m) {
  SetChecked(m.kind, d.kind, "kind");
  SetChecked(m.id, d.id, "id");
}
GetDocumentArgs FromIdl(const sweep_v1_GetDocumentRequest& m) { return GetDocumentArgs{m.kind, m.id}; }

void ToIdl(const StoreArgs& d, sweep_v1_StoreRequest& m) {
  SetChecked(m.op, d.op, "store op");
  SetChecked(m.kind, d.kind, "kind");
  SetChecked(m.id, d.id, "id");
}
StoreArgs FromIdl(const sweep_v1_StoreRequest& m) { return StoreArgs{m.op, m.kind, m.id}; }

void ToIdl(const BridgeExecuteArgs& d, sweep_v1_BridgeExecuteRequest& m) {
  SetChecked(m.execution, d.execution, "execution id");
  SetString(m.trajectory_json, d.trajectory_json);
}
BridgeExecuteArgs FromIdl(const sweep_v1_BridgeExecuteRequest& m) {
  return BridgeExecuteArgs{m.execution, Str(m.trajectory_json)};
}

void ToIdl(const JointStateInfo& d, sweep_v1_JointState& m) {
  SetChecked(m.robot, d.robot, "robot id");
  m.stamp_ns = d.stamp_ns;
  AllocSeq<dds_sequence_string64, char[65]>(m.names, d.names.size());
  for (std::size_t i = 0; i < d.names.size(); ++i) SetChecked(m.names._buffer[i], d.names[i], "joint name");
  AllocSeq<dds_sequence_double, double>(m.position, d.position.size());
  std::copy(d.position.begin(), d.position.end(), m.position._buffer);
  AllocSeq<dds_sequence_double, double>(m.velocity, d.velocity.size());
  std::copy(d.velocity.begin(), d.velocity.end(), m.velocity._buffer);
}
JointStateInfo FromIdl(const sweep_v1_JointState& m) {
  JointStateInfo d;
  d.robot = m.robot;
  d.stamp_ns = m.stamp_ns;
  for (std::uint32_t i = 0; i < m.names._length; ++i) d.names.emplace_back(m.names._buffer[i]);
  d.position.assign(m.position._buffer, m.position._buffer + m.position._length);
  d.velocity.assign(m.velocity._buffer, m.velocity._buffer + m.velocity._length);
  return d;
}

void ToIdl(const EstopCommand& d, const std::string& robot, sweep_v1_EmergencyStop& m) {
  SWEEP_SET_BOUNDED(m.robot, robot);
  m.engaged = d.engaged;
  SWEEP_SET_BOUNDED(m.source, d.source);
  m.stamp_ns = d.stamp_ns;
}
EstopCommand FromIdl(const sweep_v1_EmergencyStop& m) { return EstopCommand{m.engaged, m.source, m.stamp_ns}; }

void ToIdl(const EstopAckInfo& d, const std::string& robot, sweep_v1_EstopAck& m) {
  SWEEP_SET_BOUNDED(m.robot, robot);
  m.engaged = d.engaged;
  SWEEP_SET_BOUNDED(m.source, d.source);
  m.command_stamp_ns = d.command_stamp_ns;
  m.stamp_ns = d.stamp_ns;
  m.persisted = d.persisted;
  SetString(m.detail, d.detail);
}
EstopAckInfo FromIdl(const sweep_v1_EstopAck& m) {
  EstopAckInfo d;
  d.engaged = m.engaged;
  d.source = m.source;
  d.command_stamp_ns = m.command_stamp_ns;
  d.stamp_ns = m.stamp_ns;
  d.persisted = m.persisted;
  d.detail = Str(m.detail);
  return d;
}

void ToIdl(const Document& d, sweep_v1_DocumentReply& m) {
  SetChecked(m.id, d.id, "stored id");
  SetString(m.document, d.json);
}
Document FromIdl(const sweep_v1_DocumentReply& m) { return Document{m.id, Str(m.document)}; }

void ToIdl(const ProgressUpdate& d, sweep_v1_Feedback& m) {
  m.progress = d.progress;
  m.elapsed_s = d.elapsed_s;
  m.incumbent = d.incumbent;
  m.lower_bound = d.lower_bound;
  m.gap = d.gap;
  SetString(m.message, d.message);
}
ProgressUpdate FromIdl(const sweep_v1_Feedback& m) {
  ProgressUpdate d;
  d.progress = m.progress;
  d.elapsed_s = m.elapsed_s;
  d.incumbent = m.incumbent;
  d.lower_bound = m.lower_bound;
  d.gap = m.gap;
  d.message = Str(m.message);
  return d;
}

void ToIdl(const StatusInfo& d, sweep_v1_StatusReply& m) {
  SWEEP_SET_BOUNDED(m.robot, d.robot);
  SWEEP_SET_BOUNDED(m.state, d.state);
  SWEEP_SET_BOUNDED(m.version, d.version);
  m.uptime_s = d.uptime_s;
  m.scans = d.scans;
  m.scenes = d.scenes;
  m.surfaces = d.surfaces;
  m.plans = d.plans;
  m.trajectories = d.trajectories;
  m.executions = d.executions;
  m.workers = d.workers;
  m.requests_served = d.requests_served;
  m.uploads_in_progress = d.uploads_in_progress;
  dds_free(m.store_path);
  m.store_path = DupString(d.store_path);
}

StatusInfo FromIdl(const sweep_v1_StatusReply& m) {
  StatusInfo d;
  d.robot = m.robot;
  d.state = m.state;
  d.version = m.version;
  d.uptime_s = m.uptime_s;
  d.scans = m.scans;
  d.scenes = m.scenes;
  d.surfaces = m.surfaces;
  d.plans = m.plans;
  d.trajectories = m.trajectories;
  d.executions = m.executions;
  d.workers = m.workers;
  d.requests_served = m.requests_served;
  d.uploads_in_progress = m.uploads_in_progress;
  d.store_path = Str(m.store_path);
  return d;
}

void ToIdl(const PlanSummary& d, sweep_v1_PlanSummary& m) {
  SWEEP_SET_BOUNDED(m.plan, d.plan);
  SWEEP_SET_BOUNDED(m.created, d.created);
  m.surfaces = d.surfaces;
  m.cost = d.cost;
  SWEEP_SET_BOUNDED(m.status, d.status);
}

PlanSummary FromIdl(const sweep_v1_PlanSummary& m) {
  return PlanSummary{m.plan, m.created, m.surfaces, m.cost, m.status};
}

void ToIdl(const RobotStatusInfo& d, sweep_v1_RobotStatus& m) {
  SWEEP_SET_BOUNDED(m.robot, d.robot);
  SWEEP_SET_BOUNDED(m.component, d.component);
  SWEEP_SET_BOUNDED(m.state, d.state);
  SWEEP_SET_BOUNDED(m.version, d.version);
  SWEEP_SET_BOUNDED(m.plan, d.plan);
  m.uptime_s = d.uptime_s;
  m.progress = d.progress;
  m.stamp_ns = d.stamp_ns;
  dds_free(m.detail);
  m.detail = DupString(d.detail);
}

RobotStatusInfo FromIdl(const sweep_v1_RobotStatus& m) {
  RobotStatusInfo d;
  d.robot = m.robot;
  d.component = m.component;
  d.state = m.state;
  d.version = m.version;
  d.plan = m.plan;
  d.uptime_s = m.uptime_s;
  d.progress = m.progress;
  d.stamp_ns = m.stamp_ns;
  d.detail = Str(m.detail);
  return d;
}

}  // namespace sweep::transport::detail
