#include "sweep/transport/bundle.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sweep/core/check.h"

namespace fs = std::filesystem;

namespace sweep::transport {
namespace {
constexpr char kMagic[4] = {'S', 'W', 'B', '1'};

void Put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void Put64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void CheckPath(const std::string& p) {
  SWEEP_THROW_UNLESS(!p.empty() && p.size() < 4096, "bundle path must be 1..4095 characters");
  SWEEP_THROW_UNLESS(p[0] != '/', "bundle path '{}' must be relative", p);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto c = static_cast<unsigned char>(p[i]);
    SWEEP_THROW_UNLESS(c >= 0x20, "bundle path '{}' contains a control character (0x{:02x} at {})",
                       p.substr(0, i), c, i);
  }
  fs::path fp(p);
  for (const auto& part : fp)
    SWEEP_THROW_UNLESS(part != "..", "bundle path '{}' must not contain '..'", p);
}

// The bytes before a file's data: its path length, path and size.
void PutEntryHeader(std::vector<std::uint8_t>& b, const std::string& path, std::uint64_t size) {
  Put32(b, static_cast<std::uint32_t>(path.size()));
  b.insert(b.end(), path.begin(), path.end());
  Put64(b, size);
}

// The bundle's magic and file count.
std::vector<std::uint8_t> BundleHeader(std::size_t files) {
  std::vector<std::uint8_t> b(kMagic, kMagic + 4);
  Put32(b, static_cast<std::uint32_t>(files));
  return b;
}
}  // namespace

std::vector<std::uint8_t> PackBundle(const std::vector<BundleFile>& files) {
  SWEEP_THROW_UNLESS(!files.empty(), "a scan bundle needs at least one file");
  std::vector<std::uint8_t> b = BundleHeader(files.size());
  for (const auto& f : files) {
    CheckPath(f.path);
    PutEntryHeader(b, f.path, f.data.size());
    b.insert(b.end(), f.data.begin(), f.data.end());
  }
  return b;
}

std::vector<std::uint8_t> PackDirectory(const std::string& dir) {
  SWEEP_THROW_UNLESS(fs::is_directory(dir), "scan directory '{}' does not exist", dir);
  struct Entry {
    std::string path;
    fs::path file;
    std::uint64_t size;
  };
  std::vector<Entry> files;
  std::uint64_t total = 8;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    Entry f{fs::relative(e.path(), dir).generic_string(), e.path(), e.file_size()};
    CheckPath(f.path);
    total += 4 + f.path.size() + 8 + f.size;
    files.push_back(std::move(f));
  }
  SWEEP_THROW_UNLESS(!files.empty(), "scan directory '{}' holds no files", dir);
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.path < b.path; });
  // One buffer, each file read straight into its place (PackBundle of read files copies twice).
  std::vector<std::uint8_t> b = BundleHeader(files.size());
  b.reserve(static_cast<std::size_t>(total));
  for (const auto& f : files) {
    PutEntryHeader(b, f.path, f.size);
    const std::size_t at = b.size();
    b.resize(at + static_cast<std::size_t>(f.size));
    std::ifstream in(f.file, std::ios::binary);
    if (f.size) in.read(reinterpret_cast<char*>(b.data() + at), static_cast<std::streamsize>(f.size));
    SWEEP_THROW_UNLESS(in.good() || f.size == 0, "cannot read '{}' ({} bytes; did it change while it was packed?)",
                       f.file.string(), f.size);
  }
  return b;
}

std::vector<std::uint8_t> PackFile(const std::string& file) {
  const FileBundle source(file);
  std::vector<std::uint8_t> b(static_cast<std::size_t>(source.size()));
  source.Read(0, b.size(), b.data());
  return b;
}

FileBundle::FileBundle(const std::string& file) : file_(file) {
  SWEEP_THROW_UNLESS(fs::is_regular_file(file), "cloud file '{}' does not exist", file);
  const std::string name = fs::path(file).filename().string();
  CheckPath(name);
  fd_ = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  SWEEP_THROW_UNLESS(fd_ >= 0, "cannot read '{}': {}", file, std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    SWEEP_THROW(Status::kInvalidArgument, "cannot read '{}': {}", file, std::strerror(e));
  }
  file_size_ = static_cast<std::uint64_t>(st.st_size);
  head_ = BundleHeader(1);
  PutEntryHeader(head_, name, file_size_);
}

FileBundle::~FileBundle() {
  if (fd_ >= 0) ::close(fd_);
}

void FileBundle::Read(std::uint64_t offset, std::size_t len, std::uint8_t* dst) const {
  SWEEP_THROW_UNLESS(offset <= size() && len <= size() - offset, "'{}': read of {} bytes at {} beyond the bundle's {}",
                     file_, len, offset, size());
  while (len > 0 && offset < head_.size()) {
    const std::size_t k = std::min<std::size_t>(len, head_.size() - static_cast<std::size_t>(offset));
    std::memcpy(dst, head_.data() + offset, k);
    dst += k;
    offset += k;
    len -= k;
  }
  std::uint64_t at = offset - head_.size();
  while (len > 0) {
    const ssize_t k = ::pread(fd_, dst, len, static_cast<off_t>(at));
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      SWEEP_THROW(Status::kInvalidArgument, "cannot read '{}' at byte {} of {}: {}", file_, at, file_size_,
                  k < 0 ? std::strerror(errno) : "it ended early (changed while it was sent?)");
    }
    dst += k;
    at += static_cast<std::uint64_t>(k);
    len -= static_cast<std::size_t>(k);
  }
}

std::vector<std::string> UnpackBundle(const std::string& bundle_path, const std::string& out_dir,
                                      const UnpackLimits& limits) {
  // Streamed file by file (a bundle may be gigabytes); every size is checked against the
  // bytes left in the file and the limits before anything is written.
  std::ifstream in(bundle_path, std::ios::binary);
  SWEEP_THROW_UNLESS(in.good(), "cannot read '{}'", bundle_path);
  in.seekg(0, std::ios::end);
  const auto total = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  std::uint64_t pos = 0;
  auto need = [&](std::uint64_t n, const char* what) {
    SWEEP_THROW_UNLESS(n <= total - pos, "scan bundle truncated at byte {} while reading {} ({} bytes, {} left)",
                       pos, what, n, total - pos);
  };
  auto read = [&](void* dst, std::size_t n, const char* what) {
    need(n, what);
    in.read(static_cast<char*>(dst), static_cast<std::streamsize>(n));
    SWEEP_THROW_UNLESS(in.good(), "cannot read '{}' at byte {}", bundle_path, pos);
    pos += n;
  };
  auto get = [&](auto v, const char* what) {
    unsigned char b[sizeof(v)];
    read(b, sizeof(v), what);
    v = 0;
    for (std::size_t i = 0; i < sizeof(v); ++i) v |= static_cast<decltype(v)>(b[i]) << (8 * i);
    return v;
  };
  char magic[4];
  read(magic, 4, "the magic");
  SWEEP_THROW_UNLESS(std::memcmp(magic, kMagic, 4) == 0, "not a sweep scan bundle (bad magic)");
  const std::uint32_t n = get(std::uint32_t{}, "the file count");
  SWEEP_THROW_UNLESS(n >= 1 && n <= limits.max_files, "scan bundle file count {} out of range (1..{})", n,
                     limits.max_files);
  std::vector<std::string> out;
  std::vector<char> buf;
  try {
    if (!out_dir.empty()) fs::create_directories(out_dir);
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t len = get(std::uint32_t{}, "a path length");
      SWEEP_THROW_UNLESS(len >= 1 && len < 4096, "scan bundle path length {} out of range (1..4095)", len);
      std::string p(len, '\0');
      read(p.data(), len, "a path");
      CheckPath(p);
      const std::uint64_t size = get(std::uint64_t{}, "a file size");
      SWEEP_THROW_UNLESS(size <= limits.max_file_bytes,
                         "scan bundle file '{}' of {} bytes exceeds the per-file limit of {} bytes", p, size,
                         limits.max_file_bytes);
      need(size, "file data");
      if (out_dir.empty()) {  // a check only
        SWEEP_THROW_UNLESS(std::find(out.begin(), out.end(), p) == out.end(), "scan bundle names '{}' twice", p);
        in.seekg(static_cast<std::streamoff>(size), std::ios::cur);
        pos += size;
        out.push_back(p);
        continue;
      }
      const fs::path dst = fs::path(out_dir) / p;
      SWEEP_THROW_UNLESS(!fs::exists(dst), "scan bundle names '{}' twice", p);
      fs::create_directories(dst.parent_path());
      std::ofstream o(dst, std::ios::binary);
      SWEEP_THROW_UNLESS(o.good(), "cannot write '{}'", dst.string());
      for (std::uint64_t left = size; left > 0;) {
        const std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(left, 1 << 20));
        buf.resize(k);
        read(buf.data(), k, "file data");
        o.write(buf.data(), static_cast<std::streamsize>(k));
        left -= k;
      }
      SWEEP_THROW_UNLESS(o.good(), "cannot write '{}'", dst.string());
      out.push_back(p);
    }
  } catch (const fs::filesystem_error& e) {  // a file where a directory must go, a full disk
    SWEEP_THROW(Status::kInvalidArgument, "cannot unpack scan bundle into '{}': {}", out_dir, e.what());
  }
  SWEEP_THROW_UNLESS(pos == total, "scan bundle has {} trailing bytes", total - pos);
  return out;
}

}  // namespace sweep::transport
