#pragma once
// PNG images for RGB-D scans: 16-bit single-channel depth and 8-bit RGB colour (libpng).

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::geometry {

/// A 16-bit single-channel image, row-major (`data[v * width + u]`); depth units are the
/// producer's (see the scan's depth_scale), 0 = no measurement.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> data;
  std::uint16_t at(int u, int v) const { return data[static_cast<std::size_t>(v) * width + u]; }
};

/// An 8-bit RGB image, row-major.
struct ColorImage {
  int width = 0;
  int height = 0;
  std::vector<Rgb> data;
};

/// Expected size of an image; 0 means any.
struct ImageExpect {
  int width = 0;
  int height = 0;
};

/// Reads a 16-bit grayscale PNG. Throws sweep::Error naming the file when it is missing, not a
/// PNG, truncated, not 16-bit single channel (bit depth and colour type are named), or of
/// another size than `expect`.
DepthImage LoadDepthPng(const std::string& path, const ImageExpect& expect = {});
/// Reads an 8-bit PNG as RGB (grayscale, palette and alpha are converted). Same errors; a
/// 16-bit colour PNG is an error.
ColorImage LoadColorPng(const std::string& path, const ImageExpect& expect = {});

/// Writes a 16-bit grayscale PNG; throws sweep::Error naming the file on failure.
void SaveDepthPng(const std::string& path, const DepthImage& image);
/// Writes an 8-bit RGB PNG; throws sweep::Error naming the file on failure.
void SaveColorPng(const std::string& path, const ColorImage& image);

}  // namespace sweep::geometry
