#include "sweep/core/status.h"

#include <array>
#include <utility>

namespace sweep {
namespace {
constexpr std::array<std::pair<Status, std::string_view>, 11> kNames{{
    {Status::kOk, "ok"},
    {Status::kInvalidArgument, "invalid_argument"},
    {Status::kNotFound, "not_found"},
    {Status::kInfeasible, "infeasible"},
    {Status::kUnreachable, "unreachable"},
    {Status::kTimeLimit, "time_limit"},
    {Status::kCancelled, "cancelled"},
    {Status::kDeadlineExceeded, "deadline_exceeded"},
    {Status::kUnavailable, "unavailable"},
    {Status::kInternal, "internal"},
    {Status::kPermissionDenied, "permission_denied"},
}};
}  // namespace

std::string_view ToString(Status s) {
  for (const auto& [k, n] : kNames)
    if (k == s) return n;
  return "internal";
}

Status StatusFromString(std::string_view name) {
  for (const auto& [k, n] : kNames)
    if (n == name) return k;
  return Status::kInternal;
}

int ExitCode(Status s) {
  switch (s) {
    case Status::kOk: return 0;
    case Status::kInvalidArgument:
    case Status::kNotFound: return 2;
    case Status::kInfeasible:
    case Status::kUnreachable: return 3;
    case Status::kTimeLimit:
    case Status::kCancelled: return 4;
    case Status::kDeadlineExceeded:
    case Status::kUnavailable: return 5;
    case Status::kInternal: return 1;
    case Status::kPermissionDenied: return 6;
  }
  return 1;
}

}  // namespace sweep
