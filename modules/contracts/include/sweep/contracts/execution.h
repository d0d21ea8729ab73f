#pragma once
// sweep.bridge_result.v1: what sweep-bridge answers sweepd for one execution (the document of
// its BridgeExecute action, docs/interfaces.md#topics): how the execution ended, the command
// loop's figures and the measured joint samples. sweepd keeps it as the execution's raw bytes
// and builds the execution document (docs/formats.md#execution) from it.

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/contracts/json.h"

namespace sweep::contracts {

struct BridgeResult {
  std::string execution;  ///< sweepd's execution id
  std::string status;     ///< completed | not_settled | cancelled | estopped | source_lost | backend_lost | fault | refused
  std::string message;
  std::string backend;              ///< sim | ros2
  std::vector<std::string> joints;  ///< model joint order
  double duration_s = 0, t_reached = 0;         ///< s
  double max_tracking_error = 0, final_error = 0;  ///< rad or m
  double max_command_velocity_ratio = 0, max_command_acceleration_ratio = 0;
  struct Clamps {
    std::int64_t position = 0, velocity = 0, acceleration = 0;
  } clamps;
  struct Stop {
    std::int64_t tick = -1, stamp_ns = 0, start_stamp_ns = 0, ticks = 0;
  } stop;
  struct Loop {
    std::int64_t ticks = 0;
    double nominal_period_us = 0, period_median_us = 0, period_p99_us = 0, period_max_us = 0;
    double jitter_p99_us = 0, jitter_max_us = 0;
    std::int64_t overruns = 0;
  } loop;
  struct Sample {
    double t = 0;           ///< trajectory time, s
    std::vector<double> q;  ///< measured, one per joint
    double tracking_error = 0;
  };
  std::vector<Sample> samples;
};

/// The document, with "format": "sweep.bridge_result.v1".
Json ToJson(const BridgeResult& result);
/// Parses it (a document without "format", from a bridge before this one, is read too); throws
/// sweep::Error (kInvalidArgument) naming the bad field, e.g. a sample with as many positions
/// as joints it does not have.
BridgeResult BridgeResultFromJson(const Json& j);

/// The `clamps`, `stop` and `loop` objects as they appear in the execution document.
Json ToJson(const BridgeResult::Clamps& c);
Json ToJson(const BridgeResult::Stop& s);
Json ToJson(const BridgeResult::Loop& l);

}  // namespace sweep::contracts
