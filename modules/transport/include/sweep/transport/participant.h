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
  /// DDS Security (docs/interfaces.md#security): a keystore made by `scripts/sweep-keys` and the
  /// enclave to run as ("/sweep/robot1/sweepd"). Both empty: SWEEP_KEYSTORE / SWEEP_ENCLAVE
  /// from the environment, and if those are unset too, no security. One without the other is
  /// an error. One enclave per process and domain (Cyclone keeps one security configuration
  /// per domain in a process): asking for another one is an error.
  std::string keystore;
  std::string enclave;
};

/// The files of one enclave of a keystore (SROS2 layout: KEYSTORE/enclaves/<enclave>/...).
struct EnclaveFiles {
  std::string dir, identity_ca, certificate, private_key, permissions_ca, governance, permissions;
};
/// Resolves and checks the enclave's files (each must exist and be readable); throws
/// sweep::Error(kInvalidArgument) naming the missing or unreadable file.
EnclaveFiles ResolveEnclave(const std::string& keystore, const std::string& enclave);

/// Fills keystore/enclave from SWEEP_KEYSTORE/SWEEP_ENCLAVE where they are empty.
void SecurityFromEnv(ParticipantOptions& options);

/// For a robot's service ("sweepd", "bridge"): SecurityFromEnv, then with a keystore but no
/// enclave the robot's own /sweep/<robot>/<service>; warns when asked to run as another one.
void UseServiceEnclave(ParticipantOptions& options, const std::string& robot, const std::string& service);

/// The enclave this process's secured participants run as ("" without security).
std::string CurrentEnclave();

class Participant {
 public:
  /// Joins the domain; throws sweep::Error(kUnavailable) naming the domain and the reason, or
  /// kInvalidArgument when the security files are refused (naming the file and why).
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  std::int32_t handle() const { return handle_; }
  int domain() const { return domain_; }
  /// The enclave it runs as, "" when not secured.
  const std::string& enclave() const { return enclave_; }

 private:
  std::int32_t handle_ = 0;
  int domain_ = 0;
  std::string enclave_;
};

/// Reads SWEEP_DOMAIN if set (validated 0..230), else `fallback`.
int DomainFromEnv(int fallback);

/// A process-unique client id: "<host>-<pid>-<random hex>".
std::string NewClientId();

}  // namespace sweep::transport
