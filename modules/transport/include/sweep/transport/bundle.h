#pragma once
// A scan bundle: the files of a scan (a TUM or --rgbd directory, or one cloud file) packed
// into one byte string for a chunked upload, and unpacked on the daemon's side.
//
// Format "SWB1": magic, u32 file count, then per file u32 path length, path (relative, '/'
// separated, no '..'), u64 size, bytes. Little endian.

#include <cstddef>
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

/// The bundle of a single file (the same bytes as PackFile) without reading or copying the
/// file: its pages are mapped read-only right behind the bundle's header, so the upload reads
/// them from the page cache as the chunks go out (a 30 MB cloud cost 0.24 s to pack on this
/// machine, almost all of it page faults of two fresh 30 MB buffers). Throws sweep::Error
/// naming the file when it cannot be opened or mapped.
class MappedBundle {
 public:
  explicit MappedBundle(const std::string& file);
  ~MappedBundle();
  MappedBundle(const MappedBundle&) = delete;
  MappedBundle& operator=(const MappedBundle&) = delete;
  const std::uint8_t* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  void* region_ = nullptr;  ///< the whole mapping: header page(s), then the file
  std::size_t region_size_ = 0;
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  std::vector<std::uint8_t> small_;  ///< an empty file: the header alone
};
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
