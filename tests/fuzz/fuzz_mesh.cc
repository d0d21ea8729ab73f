// Fuzz target `obj` / `stl` (SWEEP_FUZZ_EXT): a mesh file as `sweep-plan coverage FILE` and the
// trajectory stage's `--scene FILE` read it (geometry::LoadMesh).
#include "fuzz_util.h"
#include "sweep/geometry/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sweep::fuzz::WriteScratch("input." SWEEP_FUZZ_EXT, data, size);
  sweep::fuzz::Accepting([&] { (void)sweep::geometry::LoadMesh(path); });
  return 0;
}
