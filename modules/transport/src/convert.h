#pragma once
// idl <-> domain conversions, all in one place (STYLE.md). ToIdl allocates nested contents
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

template <typename Seq, typename Elem>
void AllocSeq(Seq& s, std::size_t n) {
  s._length = static_cast<std::uint32_t>(n);
  s._maximum = static_cast<std::uint32_t>(n);
  s._buffer = n ? static_cast<Elem*>(dds_alloc(n * sizeof(Elem))) : nullptr;
  if (n) std::memset(s._buffer, 0, n * sizeof(Elem));
  s._release = true;
}

}  // namespace sweep::transport::detail
