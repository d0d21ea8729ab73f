// Fuzz target `png`: a frame of an RGB-D scan, read as a 16-bit depth image and as a colour
// image (geometry::LoadDepthPng / LoadColorPng, the readers of every TUM and --rgbd frame).
#include "fuzz_util.h"
#include "sweep/geometry/image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sweep::fuzz::WriteScratch("frame.png", data, size);
  sweep::fuzz::Accepting([&] { (void)sweep::geometry::LoadDepthPng(path); });
  sweep::fuzz::Accepting([&] { (void)sweep::geometry::LoadColorPng(path); });
  return 0;
}
