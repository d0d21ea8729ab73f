#include "sweep/core/version.h"
namespace sweep {
std::string_view Version() { return "0.1.0"; }
}  // namespace sweep
