#pragma once
// A DDS domain participant (RAII). No DDS types in this header.

#include <cstdint>
#include <memory>
#include <string>

namespace sweep::transport {

struct ParticipantOptions {
  int domain = 0;          ///< DDS domain id (0..230 fit the default port mapping)
  /// Cyclone configuration: a file URI ("file:///etc/sweep/cyclonedds.xml"), inline XML, or
  /// empty to use the environment's CYCLONEDDS_URI.
  std::string config;
};

class Participant {
 public:
  /// Joins the domain; throws sweep::Error(kUnavailable) naming the domain and the reason.
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  std::int32_t handle() const { return handle_; }
  int domain() const { return domain_; }

 private:
  std::int32_t handle_ = 0;
  int domain_ = 0;
};

/// Reads SWEEP_DOMAIN if set (validated 0..230), else `fallback`.
int DomainFromEnv(int fallback);

/// A process-unique client id: "<host>-<pid>-<random hex>".
std::string NewClientId();

}  // namespace sweep::transport
