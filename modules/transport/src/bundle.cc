#include "sweep/transport/bundle.h"

#include <algorithm>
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
  fs::path fp(p);
  for (const auto& part : fp)
    SWEEP_THROW_UNLESS(part != "..", "bundle path '{}' must not contain '..'", p);
}

std::vector<std::uint8_t> ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  SWEEP_THROW_UNLESS(in.good(), "cannot read '{}'", p.string());
  in.seekg(0, std::ios::end);
  const auto n = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  std::vector<std::uint8_t> d(n);
  if (n) in.read(reinterpret_cast<char*>(d.data()), static_cast<std::streamsize>(n));
  SWEEP_THROW_UNLESS(in.good() || n == 0, "cannot read '{}'", p.string());
  return d;
}
}  // namespace

std::vector<std::uint8_t> PackBundle(const std::vector<BundleFile>& files) {
  SWEEP_THROW_UNLESS(!files.empty(), "a scan bundle needs at least one file");
  std::vector<std::uint8_t> b(kMagic, kMagic + 4);
  Put32(b, static_cast<std::uint32_t>(files.size()));
  for (const auto& f : files) {
    CheckPath(f.path);
    Put32(b, static_cast<std::uint32_t>(f.path.size()));
    b.insert(b.end(), f.path.begin(), f.path.end());
    Put64(b, f.data.size());
    b.insert(b.end(), f.data.begin(), f.data.end());
  }
  return b;
}

std::vector<std::uint8_t> PackDirectory(const std::string& dir) {
  SWEEP_THROW_UNLESS(fs::is_directory(dir), "scan directory '{}' does not exist", dir);
  std::vector<BundleFile> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    BundleFile f;
    f.path = fs::relative(e.path(), dir).generic_string();
    f.data = ReadAll(e.path());
    files.push_back(std::move(f));
  }
  SWEEP_THROW_UNLESS(!files.empty(), "scan directory '{}' holds no files", dir);
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.path < b.path; });
  return PackBundle(files);
}

std::vector<std::uint8_t> PackFile(const std::string& file) {
  SWEEP_THROW_UNLESS(fs::is_regular_file(file), "cloud file '{}' does not exist", file);
  return PackBundle({BundleFile{fs::path(file).filename().string(), ReadAll(file)}});
}

std::vector<std::string> UnpackBundle(const std::string& bundle_path, const std::string& out_dir) {
  const auto b = ReadAll(bundle_path);
  std::size_t pos = 0;
  auto need = [&](std::size_t n, const char* what) {
    SWEEP_THROW_UNLESS(pos + n <= b.size(), "scan bundle truncated at byte {} while reading {}", pos,
                       what);
  };
  auto get32 = [&](const char* what) {
    need(4, what);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(b[pos + i]) << (8 * i);
    pos += 4;
    return v;
  };
  auto get64 = [&](const char* what) {
    need(8, what);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t(b[pos + i]) << (8 * i);
    pos += 8;
    return v;
  };
  need(4, "the magic");
  SWEEP_THROW_UNLESS(std::memcmp(b.data(), kMagic, 4) == 0, "not a sweep scan bundle (bad magic)");
  pos = 4;
  const std::uint32_t n = get32("the file count");
  SWEEP_THROW_UNLESS(n >= 1 && n <= 1000000, "scan bundle file count {} out of range", n);
  fs::create_directories(out_dir);
  std::vector<std::string> out;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t len = get32("a path length");
    SWEEP_THROW_UNLESS(len >= 1 && len < 4096, "scan bundle path length {} out of range", len);
    need(len, "a path");
    std::string p(reinterpret_cast<const char*>(b.data() + pos), len);
    pos += len;
    CheckPath(p);
    const std::uint64_t size = get64("a file size");
    need(size, "file data");
    const fs::path dst = fs::path(out_dir) / p;
    fs::create_directories(dst.parent_path());
    std::ofstream o(dst, std::ios::binary);
    o.write(reinterpret_cast<const char*>(b.data() + pos), static_cast<std::streamsize>(size));
    SWEEP_THROW_UNLESS(o.good(), "cannot write '{}'", dst.string());
    pos += size;
    out.push_back(p);
  }
  SWEEP_THROW_UNLESS(pos == b.size(), "scan bundle has {} trailing bytes", b.size() - pos);
  return out;
}

}  // namespace sweep::transport
