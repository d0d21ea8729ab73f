#pragma once
// Private: the secured participant (security.cc).
#include <dds/dds.h>

#include <string>

#include "sweep/transport/participant.h"

namespace sweep::transport::detail {

/// Creates a participant that runs as `enclave` with DDS Security (authentication, access
/// control, encryption); throws sweep::Error(kInvalidArgument) naming the file and the reason
/// when the plugins refuse it.
dds_entity_t CreateSecureParticipant(int domain, const EnclaveFiles& files, const std::string& enclave);

}  // namespace sweep::transport::detail
