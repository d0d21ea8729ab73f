#include "convert.h"

namespace sweep::transport::detail {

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
