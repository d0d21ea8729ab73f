#pragma once
// A scan bundle: the files of a scan (a TUM or --rgbd directory, or one cloud file) packed
// into one byte string for a chunked upload, and unpacked on the daemon's side.
//
// Format "SWB1": magic, u32 file count, then per file u32 path length, path (relative, '/'
// separated, no '..'), u64 size, bytes. Little endian.

#include <cstdint>
#include <string>
#include <vector>

namespace sweep::transport {

struct BundleFile {
  std::string path;   ///< relative to the scan root
  std::vector<std::uint8_t> data;
};

/// Packs `files`. Throws sweep::Error on an unsafe path.
std::vector<std::uint8_t> PackBundle(const std::vector<BundleFile>& files);
/// Packs every regular file below `dir` (recursively) whose path `accept` keeps (all if null).
std::vector<std::uint8_t> PackDirectory(const std::string& dir);
/// Packs a single file under its base name.
std::vector<std::uint8_t> PackFile(const std::string& file);
/// Bounds on what one bundle may unpack to (sweepd: `max_upload_file_mb`).
struct UnpackLimits {
  std::uint64_t max_file_bytes = 64ull << 20;  ///< per file (a TUM frame is ~0.5 MB)
  std::uint32_t max_files = 100000;
};

/// Unpacks a bundle file into `out_dir` (created), streaming. Returns the relative paths
/// written. Throws sweep::Error naming the problem for a truncated or malformed bundle, an
/// unsafe or repeated path, or a file over the limits. An empty `out_dir` only checks the
/// bundle (the daemon does so when an upload is committed) and writes nothing.
std::vector<std::string> UnpackBundle(const std::string& bundle_path, const std::string& out_dir,
                                      const UnpackLimits& limits = {});

}  // namespace sweep::transport
