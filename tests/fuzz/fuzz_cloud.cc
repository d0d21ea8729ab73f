// Fuzz target `pcd` / `ply` (SWEEP_FUZZ_EXT): a point-cloud file as `sweepctl scan upload
// --cloud` and `sweep-plan reconstruct --cloud` read it (geometry::LoadCloud), and the same
// bytes as a mesh or surface-point file (geometry::LoadMesh / LoadPointCloud, the readers of
// `sweep-plan coverage FILE` and of the daemon's stored selections).
#include "fuzz_util.h"
#include "sweep/geometry/cloud_io.h"
#include "sweep/geometry/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sweep::fuzz::WriteScratch("input." SWEEP_FUZZ_EXT, data, size);
  sweep::fuzz::Accepting([&] {
    std::size_t invalid = 0;
    sweep::geometry::CloudLoadOptions o;
    o.invalid_points = &invalid;
    (void)sweep::geometry::LoadCloud(path, o);
  });
  sweep::fuzz::Accepting([&] { (void)sweep::geometry::LoadPointCloud(path); });
  sweep::fuzz::Accepting([&] { (void)sweep::geometry::LoadMesh(path); });
  return 0;
}
