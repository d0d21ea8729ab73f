#pragma once
// Expected<T>: a value, or a Status with a message, for expected outcomes
// (unreachable, infeasible, time limit, cancelled). Bad input throws instead (check.h).

#include <string>
#include <utility>
#include <variant>

#include "sweep/core/check.h"
#include "sweep/core/status.h"

namespace sweep {

struct Failure {
  Status status = Status::kInternal;
  std::string message;
};

template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Expected(Failure f) : v_(std::move(f)) {     // NOLINT: implicit by design
    SWEEP_CHECK(std::get<Failure>(v_).status != Status::kOk);
  }
  Expected(Status s, std::string message) : Expected(Failure{s, std::move(message)}) {}

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }
  Status status() const { return ok() ? Status::kOk : std::get<Failure>(v_).status; }
  const std::string& message() const {
    static const std::string kEmpty;
    return ok() ? kEmpty : std::get<Failure>(v_).message;
  }
  const Failure& failure() const {
    SWEEP_CHECK(!ok());
    return std::get<Failure>(v_);
  }
  T& value() & {
    SWEEP_CHECK_MSG(ok(), message());
    return std::get<T>(v_);
  }
  const T& value() const& {
    SWEEP_CHECK_MSG(ok(), message());
    return std::get<T>(v_);
  }
  T&& value() && {
    SWEEP_CHECK_MSG(ok(), message());
    return std::get<T>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Failure> v_;
};

}  // namespace sweep
