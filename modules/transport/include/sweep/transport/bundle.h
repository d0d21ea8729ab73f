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

/// Where an upload reads its bytes, chunk by chunk.
class BundleSource {
 public:
  virtual ~BundleSource() = default;
  virtual std::uint64_t size() const = 0;
  /// Copies `len` bytes at `offset` into `dst`; throws sweep::Error naming what could not be read.
  virtual void Read(std::uint64_t offset, std::size_t len, std::uint8_t* dst) const = 0;
};

/// The bundle of a single file (the same bytes as PackFile), read from the file as the upload
/// sends each chunk: no buffer of the file's size (PackFile's two fresh buffers and copy cost a
/// 30 MB cloud 0.24 s on this machine, almost all of it page faults). A file that shrinks while
/// it is sent is an error naming it; one that changes fails the upload's CRC check.
class FileBundle : public BundleSource {
 public:
  explicit FileBundle(const std::string& file);  ///< throws naming the file when it cannot be opened
  ~FileBundle() override;
  FileBundle(const FileBundle&) = delete;
  FileBundle& operator=(const FileBundle&) = delete;
  std::uint64_t size() const override { return head_.size() + file_size_; }
  void Read(std::uint64_t offset, std::size_t len, std::uint8_t* dst) const override;

 private:
  std::string file_;
  std::vector<std::uint8_t> head_;  ///< magic, count, path, size: the bytes before the file's
  std::uint64_t file_size_ = 0;
  int fd_ = -1;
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
