#include "sweep/geometry/image.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <memory>
#include <string>

#include "sweep/core/check.h"

static_assert(sizeof(sweep::geometry::Rgb) == 3, "Rgb must be 3 packed bytes");

namespace sweep::geometry {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors through longjmp; the message is kept here and rethrown as sweep::Error
// once control is back in C++ frames without pending destructors of libpng's.
struct ErrorState {
  std::string message;
};

void OnPngError(png_structp png, png_const_charp msg) {
  auto* st = static_cast<ErrorState*>(png_get_error_ptr(png));
  if (st) st->message = msg ? msg : "unknown libpng error";
  png_longjmp(png, 1);
}
void OnPngWarning(png_structp, png_const_charp) {}

std::string ColorTypeName(int t) {
  switch (t) {
    case PNG_COLOR_TYPE_GRAY: return "gray";
    case PNG_COLOR_TYPE_GRAY_ALPHA: return "gray+alpha";
    case PNG_COLOR_TYPE_RGB: return "RGB";
    case PNG_COLOR_TYPE_RGB_ALPHA: return "RGBA";
    case PNG_COLOR_TYPE_PALETTE: return "palette";
  }
  return "unknown";
}

struct RawPng {
  int width = 0, height = 0, bit_depth = 0, color_type = 0, channels = 0;
  std::vector<unsigned char> pixels;  // rows, after the transforms requested
};

// Reads a PNG. `want_depth`: 16-bit gray expected, kept as big-endian 16-bit samples.
// Otherwise: 8-bit, converted to RGB.
RawPng ReadPng(const std::string& path, bool want_depth, const ImageExpect& expect) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  SWEEP_THROW_UNLESS(f != nullptr, "cannot open PNG file '{}'", path);
  unsigned char sig[8] = {};
  const std::size_t got = std::fread(sig, 1, 8, f.get());
  SWEEP_THROW_UNLESS(got == 8 && png_sig_cmp(sig, 0, 8) == 0, "'{}' is not a PNG file", path);
  ErrorState st;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st, OnPngError, OnPngWarning);
  SWEEP_THROW_UNLESS(png != nullptr, "libpng: cannot create read struct for '{}'", path);
  png_infop info = png_create_info_struct(png);
  RawPng out;
  std::vector<png_bytep> rows;
  std::string problem;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    SWEEP_THROW(Status::kInvalidArgument, "PNG file '{}' is corrupt or truncated: {}", path, st.message);
  }
  png_init_io(png, f.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  out.width = static_cast<int>(png_get_image_width(png, info));
  out.height = static_cast<int>(png_get_image_height(png, info));
  out.bit_depth = png_get_bit_depth(png, info);
  out.color_type = png_get_color_type(png, info);
  if (want_depth) {
    if (out.bit_depth != 16 || out.color_type != PNG_COLOR_TYPE_GRAY)
      problem = fmt::format("depth PNG '{}' must be 16-bit single-channel gray, got {}-bit {}", path,
                            out.bit_depth, ColorTypeName(out.color_type));
  } else {
    if (out.bit_depth == 16)
      problem = fmt::format("colour PNG '{}' must be 8-bit, got 16-bit {}", path, ColorTypeName(out.color_type));
  }
  // A header may claim up to 2^31 x 2^31 pixels before a single pixel is read: refused above
  // 64 Mpx (a depth camera frame is 0.3-2 Mpx), before anything is allocated.
  if (problem.empty() && static_cast<double>(out.width) * out.height > 64.0 * 1024 * 1024)
    problem = fmt::format("PNG '{}' claims {}x{} pixels, more than the 64 Mpx an RGB-D frame may have", path,
                          out.width, out.height);
  if (problem.empty() && ((expect.width > 0 && out.width != expect.width) ||
                          (expect.height > 0 && out.height != expect.height)))
    problem = fmt::format("PNG '{}' is {}x{}, expected {}x{}", path, out.width, out.height, expect.width,
                          expect.height);
  if (!problem.empty()) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error(problem);
  }
  if (!want_depth) {
    if (out.color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (out.color_type == PNG_COLOR_TYPE_GRAY && out.bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (out.color_type == PNG_COLOR_TYPE_GRAY || out.color_type == PNG_COLOR_TYPE_GRAY_ALPHA)
      png_set_gray_to_rgb(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
    png_set_strip_alpha(png);
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const std::size_t rowbytes = png_get_rowbytes(png, info);
  out.channels = png_get_channels(png, info);
  out.pixels.resize(rowbytes * out.height);
  rows.resize(out.height);
  for (int v = 0; v < out.height; ++v) rows[v] = out.pixels.data() + rowbytes * v;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

void WritePng(const std::string& path, int width, int height, int bit_depth, int color_type,
              const std::vector<png_bytep>& rows) {
  FilePtr f(std::fopen(path.c_str(), "wb"));
  SWEEP_THROW_UNLESS(f != nullptr, "cannot write PNG file '{}'", path);
  ErrorState st;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, OnPngError, OnPngWarning);
  SWEEP_THROW_UNLESS(png != nullptr, "libpng: cannot create write struct for '{}'", path);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    SWEEP_THROW(Status::kInvalidArgument, "failed writing PNG file '{}': {}", path, st.message);
  }
  png_init_io(png, f.get());
  png_set_compression_level(png, 1);  // fast: scans are written often, read once
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth,
               color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, const_cast<png_bytepp>(rows.data()));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

}  // namespace

DepthImage LoadDepthPng(const std::string& path, const ImageExpect& expect) {
  RawPng raw = ReadPng(path, true, expect);
  DepthImage img;
  img.width = raw.width;
  img.height = raw.height;
  img.data.resize(static_cast<std::size_t>(raw.width) * raw.height);
  for (std::size_t i = 0; i < img.data.size(); ++i)  // PNG stores 16-bit samples big-endian
    img.data[i] = static_cast<std::uint16_t>((raw.pixels[2 * i] << 8) | raw.pixels[2 * i + 1]);
  return img;
}

ColorImage LoadColorPng(const std::string& path, const ImageExpect& expect) {
  RawPng raw = ReadPng(path, false, expect);
  SWEEP_CHECK(raw.channels == 3);
  ColorImage img;
  img.width = raw.width;
  img.height = raw.height;
  img.data.resize(static_cast<std::size_t>(raw.width) * raw.height);
  for (std::size_t i = 0; i < img.data.size(); ++i)
    img.data[i] = {raw.pixels[3 * i], raw.pixels[3 * i + 1], raw.pixels[3 * i + 2]};
  return img;
}

void SaveDepthPng(const std::string& path, const DepthImage& image) {
  SWEEP_THROW_UNLESS(image.width > 0 && image.height > 0 &&
                         image.data.size() == static_cast<std::size_t>(image.width) * image.height,
                     "SaveDepthPng('{}'): bad image {}x{} with {} samples", path, image.width, image.height,
                     image.data.size());
  std::vector<unsigned char> bytes(image.data.size() * 2);
  for (std::size_t i = 0; i < image.data.size(); ++i) {
    bytes[2 * i] = static_cast<unsigned char>(image.data[i] >> 8);
    bytes[2 * i + 1] = static_cast<unsigned char>(image.data[i] & 0xff);
  }
  std::vector<png_bytep> rows(image.height);
  for (int v = 0; v < image.height; ++v) rows[v] = bytes.data() + static_cast<std::size_t>(v) * image.width * 2;
  WritePng(path, image.width, image.height, 16, PNG_COLOR_TYPE_GRAY, rows);
}

void SaveColorPng(const std::string& path, const ColorImage& image) {
  SWEEP_THROW_UNLESS(image.width > 0 && image.height > 0 &&
                         image.data.size() == static_cast<std::size_t>(image.width) * image.height,
                     "SaveColorPng('{}'): bad image {}x{} with {} pixels", path, image.width, image.height,
                     image.data.size());
  std::vector<png_bytep> rows(image.height);
  auto* base = const_cast<unsigned char*>(reinterpret_cast<const unsigned char*>(image.data.data()));
  for (int v = 0; v < image.height; ++v) rows[v] = base + static_cast<std::size_t>(v) * image.width * 3;
  WritePng(path, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, rows);
}

}  // namespace sweep::geometry
