#include "sweep/transport/participant.h"

#include <dds/dds.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <mutex>
#include <random>
#include <set>

#include "dds_util.h"
#include "security.h"
#include "sweep/core/log.h"

namespace sweep::transport {

namespace {
// Domains created with an explicit configuration live until the process exits.
std::mutex g_domains_mu;
std::set<int> g_domains;

void WarnOnReceiveBuffer(const std::string& config) {
  // Cyclone fails participant creation when SocketReceiveBufferSize min exceeds rmem_max.
  std::ifstream f("/proc/sys/net/core/rmem_max");
  long rmem = 0;
  if (f >> rmem) log::Debug("net.core.rmem_max = {} bytes", rmem);
}
}  // namespace

Participant::Participant(const ParticipantOptions& options) : domain_(options.domain) {
  SWEEP_THROW_UNLESS(options.domain >= 0 && options.domain <= 230,
                     "DDS domain id must be in [0, 230], got {}", options.domain);
  if (!options.config.empty()) {
    std::lock_guard<std::mutex> lk(g_domains_mu);
    if (!g_domains.count(options.domain)) {
      const dds_entity_t d = dds_create_domain(static_cast<dds_domainid_t>(options.domain),
                                               options.config.c_str());
      if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {
        WarnOnReceiveBuffer(options.config);
        SWEEP_THROW(Status::kUnavailable, "cannot create DDS domain {} with configuration '{}': {}",
                    options.domain, options.config.substr(0, 200), dds_strretcode(d));
      }
      g_domains.insert(options.domain);
    }
  }
  ParticipantOptions o = options;
  SecurityFromEnv(o);
  if (!o.keystore.empty() || !o.enclave.empty()) {
    const EnclaveFiles files = ResolveEnclave(o.keystore, o.enclave);
    handle_ = detail::CreateSecureParticipant(options.domain, files, o.enclave);
    enclave_ = o.enclave;
    return;
  }
  handle_ = dds_create_participant(static_cast<dds_domainid_t>(options.domain), nullptr, nullptr);
  if (handle_ < 0) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    std::ifstream f("/proc/sys/net/core/rmem_max");
    long rmem = 0;
    f >> rmem;
    SWEEP_THROW(Status::kUnavailable,
                "cannot join DDS domain {}: {} (CYCLONEDDS_URI={}, net.core.rmem_max={}; a "
                "SocketReceiveBufferSize min above rmem_max makes this fail)",
                options.domain, dds_strretcode(handle_), uri ? uri : "(unset)", rmem);
  }
}

Participant::~Participant() {
  if (handle_ > 0) dds_delete(handle_);
}

int DomainFromEnv(int fallback) {
  const char* v = std::getenv("SWEEP_DOMAIN");
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const long d = std::strtol(v, &end, 10);
  SWEEP_THROW_UNLESS(end && *end == '\0' && d >= 0 && d <= 230,
                     "SWEEP_DOMAIN must be an integer in [0, 230], got '{}'", v);
  return static_cast<int>(d);
}

std::string NewClientId() {
  char host[64] = {0};
  ::gethostname(host, sizeof(host) - 1);
  std::random_device rd;
  const unsigned long r = (static_cast<unsigned long>(rd()) << 16) ^ rd();
  std::string h(host);
  if (h.size() > 24) h.resize(24);
  return fmt::format("{}-{}-{:x}", h, ::getpid(), r & 0xFFFFFFFFFFul);
}

}  // namespace sweep::transport
