#pragma once
// Private RAII helpers over the Cyclone DDS C API. Every negative return code is checked.

#include <dds/dds.h>

#include <chrono>
#include <cstring>
#include <string>
#include <utility>

#include "sweep/core/check.h"
#include "sweep/transport/participant.h"

namespace sweep::transport::detail {

/// Throws sweep::Error naming the call when a DDS return code is negative.
inline dds_return_t Check(dds_return_t rc, const char* what) {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    SWEEP_THROW(Status::kPermissionDenied, "enclave '{}' may not use {}: its permissions.p7s do not grant "
                "it (ask for an enclave that may, e.g. /sweep/operator)", CurrentEnclave(), what);
  }
  if (rc < 0) {
    SWEEP_THROW(rc == DDS_RETCODE_TIMEOUT ? Status::kDeadlineExceeded : Status::kInternal,
                "{} failed: {} ({})", what, dds_strretcode(rc), rc);
  }
  return rc;
}

/// Owns one DDS entity; deleting it deletes its children.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& o) noexcept : e_(std::exchange(o.e_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      Reset();
      e_ = std::exchange(o.e_, 0);
    }
    return *this;
  }
  ~Entity() { Reset(); }
  void Reset() {
    if (e_ > 0) dds_delete(e_);
    e_ = 0;
  }
  dds_entity_t get() const { return e_; }
  explicit operator bool() const { return e_ > 0; }

 private:
  dds_entity_t e_ = 0;
};

/// Owns a QoS object.
class Qos {
 public:
  Qos() : q_(dds_create_qos()) {}
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  ~Qos() { dds_delete_qos(q_); }
  dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_;
};

/// Binds an IDL C type to its descriptor.
template <typename T>
struct TypeTraits;

#define SWEEP_DDS_TYPE(T)                                                 \
  template <>                                                             \
  struct TypeTraits<T> {                                                  \
    static const dds_topic_descriptor_t* desc() { return &T##_desc; }     \
  }

/// A zero-initialised IDL sample whose nested contents are freed on destruction.
template <typename T>
class Sample {
 public:
  Sample() { std::memset(&v_, 0, sizeof(T)); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  ~Sample() { dds_sample_free(&v_, TypeTraits<T>::desc(), DDS_FREE_CONTENTS); }
  T& operator*() { return v_; }
  T* operator->() { return &v_; }
  T* get() { return &v_; }
  const T& operator*() const { return v_; }
  const T* operator->() const { return &v_; }
  /// Frees the contents and zeroes the sample for reuse.
  void Clear() {
    dds_sample_free(&v_, TypeTraits<T>::desc(), DDS_FREE_CONTENTS);
    std::memset(&v_, 0, sizeof(T));
  }

 private:
  T v_;
};

inline void CopyBounded(char* dst, std::size_t cap_with_nul, const std::string& s) {
  const std::size_t n = std::min(s.size(), cap_with_nul - 1);
  std::memcpy(dst, s.data(), n);
  dst[n] = '\0';
}
#define SWEEP_SET_BOUNDED(field, str) \
  ::sweep::transport::detail::CopyBounded((field), sizeof(field), (str))

inline char* DupString(const std::string& s) { return dds_string_dup(s.c_str()); }
inline std::string Str(const char* s) { return s ? std::string(s) : std::string(); }

inline std::int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace sweep::transport::detail
