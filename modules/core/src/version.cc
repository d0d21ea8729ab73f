#include "sweep/core/version.h"

#ifndef SWEEP_VERSION
#error "SWEEP_VERSION is set by modules/core/CMakeLists.txt from the project's version"
#endif

namespace sweep {
std::string_view Version() { return SWEEP_VERSION; }
}  // namespace sweep
