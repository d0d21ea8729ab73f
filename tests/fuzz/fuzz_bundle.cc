// Fuzz target `bundle`: an uploaded scan bundle as sweepd unpacks it (transport::UnpackBundle)
// and then loads it as each kind of scan (planner::LoadScan for a TUM and an --rgbd directory;
// the frames' images and text files come from the bundle).
#include <filesystem>

#include "fuzz_util.h"
#include "sweep/planner/perception.h"
#include "sweep/transport/bundle.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  const std::string bundle = sweep::fuzz::WriteScratch("scan.swb", data, size);
  const fs::path out = sweep::fuzz::ScratchDir() / "scan";
  std::error_code ec;
  fs::remove_all(out, ec);
  sweep::fuzz::Accepting([&] {
    const auto files = sweep::transport::UnpackBundle(bundle, out.string());
    // Everything written must lie inside the bundle's own directory.
    for (const auto& f : files) {
      const auto canon = fs::weakly_canonical(out / f).string();
      if (canon.rfind(fs::weakly_canonical(out).string(), 0) != 0) __builtin_trap();
    }
    sweep::fuzz::Accepting([&] {
      sweep::planner::ScanSource s;
      s.tum_dir = out.string();
      (void)sweep::planner::LoadScan(s);
    });
    sweep::fuzz::Accepting([&] {
      sweep::planner::ScanSource s;
      s.rgbd_dir = out.string();
      (void)sweep::planner::LoadScan(s);
    });
  });
  return 0;
}
