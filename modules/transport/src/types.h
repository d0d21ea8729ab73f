#pragma once
// The IDL C types and their descriptors (private to transport).
#include "dds_util.h"
#include "sweep/v1/common.h"
#include "sweep/v1/robot.h"
#include "sweep/v1/services.h"

namespace sweep::transport::detail {
SWEEP_DDS_TYPE(sweep_v1_GoalStatus);
SWEEP_DDS_TYPE(sweep_v1_Feedback);
SWEEP_DDS_TYPE(sweep_v1_CancelRequest);
SWEEP_DDS_TYPE(sweep_v1_CancelReply);
SWEEP_DDS_TYPE(sweep_v1_RobotStatus);
SWEEP_DDS_TYPE(sweep_v1_JointState);
SWEEP_DDS_TYPE(sweep_v1_JointCommand);
SWEEP_DDS_TYPE(sweep_v1_EmergencyStop);
SWEEP_DDS_TYPE(sweep_v1_Heartbeat);
SWEEP_DDS_TYPE(sweep_v1_EstopAck);
SWEEP_DDS_TYPE(sweep_v1_StatusRequest);
SWEEP_DDS_TYPE(sweep_v1_StatusReply);
SWEEP_DDS_TYPE(sweep_v1_ListPlansRequest);
SWEEP_DDS_TYPE(sweep_v1_ListPlansReply);
SWEEP_DDS_TYPE(sweep_v1_DocumentReply);
SWEEP_DDS_TYPE(sweep_v1_ProcessScanRequest);
SWEEP_DDS_TYPE(sweep_v1_SelectRequest);
SWEEP_DDS_TYPE(sweep_v1_CoverageRequest);
SWEEP_DDS_TYPE(sweep_v1_MissionRequest);
SWEEP_DDS_TYPE(sweep_v1_TrajectoryRequest);
SWEEP_DDS_TYPE(sweep_v1_ExecuteRequest);
SWEEP_DDS_TYPE(sweep_v1_GetDocumentRequest);
SWEEP_DDS_TYPE(sweep_v1_StoreRequest);
SWEEP_DDS_TYPE(sweep_v1_BridgeExecuteRequest);
SWEEP_DDS_TYPE(sweep_v1_UploadRequest);
SWEEP_DDS_TYPE(sweep_v1_UploadReply);
}  // namespace sweep::transport::detail
