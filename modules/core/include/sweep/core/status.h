#pragma once
// The project-wide outcome codes. The IDL enum sweep::v1::StatusCode mirrors this one to one.

#include <cstdint>
#include <string_view>

namespace sweep {

enum class Status : std::int32_t {
  kOk = 0,
  kInvalidArgument = 1,   ///< bad input: names the offending value
  kNotFound = 2,          ///< an id that is not stored
  kInfeasible = 3,        ///< well-formed, but no solution exists
  kUnreachable = 4,       ///< the robot cannot reach (a kind of infeasible)
  kTimeLimit = 5,         ///< stopped at the time limit without a usable result
  kCancelled = 6,         ///< cancelled by the caller
  kDeadlineExceeded = 7,  ///< a request's deadline passed before an answer
  kUnavailable = 8,       ///< the peer (daemon, bridge) is not there
  kInternal = 9,          ///< anything else: a bug or an environment failure
  kPermissionDenied = 10, ///< DDS Security: the caller's enclave may not make this call
};

/// Stable lower-case name ("ok", "invalid_argument", ...), used in JSON and logs.
std::string_view ToString(Status s);
/// Parses the name produced by ToString; kInternal for an unknown name.
Status StatusFromString(std::string_view name);
/// Process exit code for a CLI (docs/interfaces.md#exit-codes): 0, 2, 3, 4, 5, 6 or 1.
int ExitCode(Status s);

}  // namespace sweep
