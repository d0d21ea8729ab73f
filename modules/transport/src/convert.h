#pragma once
// idl <-> domain conversions, all in one place (docs/design.md#layers). ToIdl allocates nested contents
// with dds_alloc/dds_string_dup; the Sample<T> wrapper frees them.

#include "sweep/transport/messages.h"
#include "types.h"

namespace sweep::transport::detail {

void ToIdl(const StatusInfo& d, sweep_v1_StatusReply& m);
StatusInfo FromIdl(const sweep_v1_StatusReply& m);

void ToIdl(const PlanSummary& d, sweep_v1_PlanSummary& m);
PlanSummary FromIdl(const sweep_v1_PlanSummary& m);

void ToIdl(const RobotStatusInfo& d, sweep_v1_RobotStatus& m);
RobotStatusInfo FromIdl(const sweep_v1_RobotStatus& m);

// Pipeline requests (client: ToIdl; server: FromIdl). ToIdl throws sweep::Error when an id
// does not fit its bounded field (the message names the field and the value).
void ToIdl(const ProcessScanArgs& d, sweep_v1_ProcessScanRequest& m);
ProcessScanArgs FromIdl(const sweep_v1_ProcessScanRequest& m);
void ToIdl(const SelectArgs& d, sweep_v1_SelectRequest& m);
SelectArgs FromIdl(const sweep_v1_SelectRequest& m);
void ToIdl(const CoverageArgs& d, sweep_v1_CoverageRequest& m);
CoverageArgs FromIdl(const sweep_v1_CoverageRequest& m);
void ToIdl(const MissionArgs& d, sweep_v1_MissionRequest& m);
MissionArgs FromIdl(const sweep_v1_MissionRequest& m);
void ToIdl(const TrajectoryArgs& d, sweep_v1_TrajectoryRequest& m);
TrajectoryArgs FromIdl(const sweep_v1_TrajectoryRequest& m);
void ToIdl(const ExecuteArgs& d, sweep_v1_ExecuteRequest& m);
ExecuteArgs FromIdl(const sweep_v1_ExecuteRequest& m);
void ToIdl(const GetDocumentArgs& d, sweep_v1_GetDocumentRequest& m);
GetDocumentArgs FromIdl(const sweep_v1_GetDocumentRequest& m);
void ToIdl(const StoreArgs& d, sweep_v1_StoreRequest& m);
StoreArgs FromIdl(const sweep_v1_StoreRequest& m);
void ToIdl(const BridgeExecuteArgs& d, sweep_v1_BridgeExecuteRequest& m);
BridgeExecuteArgs FromIdl(const sweep_v1_BridgeExecuteRequest& m);
void ToIdl(const JointStateInfo& d, sweep_v1_JointState& m);
JointStateInfo FromIdl(const sweep_v1_JointState& m);
void ToIdl(const EstopCommand& d, const std::string& robot, sweep_v1_EmergencyStop& m);
EstopCommand FromIdl(const sweep_v1_EmergencyStop& m);
void ToIdl(const EstopAckInfo& d, const std::string& robot, sweep_v1_EstopAck& m);
EstopAckInfo FromIdl(const sweep_v1_EstopAck& m);
void ToIdl(const Document& d, sweep_v1_DocumentReply& m);
Document FromIdl(const sweep_v1_DocumentReply& m);
void ToIdl(const ProgressUpdate& d, sweep_v1_Feedback& m);
ProgressUpdate FromIdl(const sweep_v1_Feedback& m);

template <typename Seq, typename Elem>
void AllocSeq(Seq& s, std::size_t n) {
  s._length = static_cast<std::uint32_t>(n);
  s._maximum = static_cast<std::uint32_t>(n);
  s._buffer = n ? static_cast<Elem*>(dds_alloc(n * sizeof(Elem))) : nullptr;
  if (n) std::memset(s._buffer, 0, n * sizeof(Elem));
  s._release = true;
}

}  // namespace sweep::transport::detail
