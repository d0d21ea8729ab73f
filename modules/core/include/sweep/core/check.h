#pragma once
// Errors (docs/design.md#errors): bad input at a public function throws sweep::Error with a
// message that names the value; a broken internal invariant aborts (always on).

#include <fmt/format.h>

#include <stdexcept>
#include <string>

#include "sweep/core/status.h"

namespace sweep {

/// The exception for bad input (and the few other failures that cross a public API).
class Error : public std::runtime_error {
 public:
  Error(Status status, const std::string& message) : std::runtime_error(message), status_(status) {}
  explicit Error(const std::string& message) : Error(Status::kInvalidArgument, message) {}
  Status status() const { return status_; }

 private:
  Status status_;
};

namespace detail {
[[noreturn]] void CheckFailed(const char* expr, const char* file, int line, const std::string& msg);
}  // namespace detail

}  // namespace sweep

/// Throws sweep::Error(kInvalidArgument) with a formatted message unless `cond` holds.
#define SWEEP_THROW_UNLESS(cond, ...)                                        \
  do {                                                                       \
    if (!(cond)) throw ::sweep::Error(::fmt::format(__VA_ARGS__));           \
  } while (0)

/// Throws sweep::Error with an explicit status.
#define SWEEP_THROW(status, ...) throw ::sweep::Error((status), ::fmt::format(__VA_ARGS__))

/// Always-on invariant check: aborts with file and line.
#define SWEEP_CHECK(cond)                                                    \
  do {                                                                       \
    if (!(cond)) ::sweep::detail::CheckFailed(#cond, __FILE__, __LINE__, {}); \
  } while (0)

#define SWEEP_CHECK_MSG(cond, msg)                                             \
  do {                                                                         \
    if (!(cond)) ::sweep::detail::CheckFailed(#cond, __FILE__, __LINE__, (msg)); \
  } while (0)
