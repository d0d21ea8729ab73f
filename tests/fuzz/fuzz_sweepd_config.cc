// Fuzz target `sweepd_config`: sweepd's YAML configuration (robot, store, limits), as read at
// start-up (LoadSweepdConfig; drop-ins are not followed from a scratch file).
#include "config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sweep::fuzz::WriteScratch("sweepd.yaml", data, size);
  sweep::fuzz::Accepting([&] { (void)sweep::daemon::LoadSweepdConfig(path); });
  return 0;
}
