#include "upload.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>

#include "sweep/core/check.h"
#include "sweep/core/crc32.h"
#include "sweep/core/ids.h"
#include "sweep/core/log.h"

namespace fs = std::filesystem;

namespace sweep::transport::detail {

struct UploadSpool::Session {
  std::string id, kind, path, client;
  std::uint64_t total_size = 0;
  std::uint32_t chunk_size = 0, chunk_count = 0, total_crc32 = 0;
  std::vector<bool> have;
  int fd = -1;
  std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();
  std::mutex mu;
  ~Session() {
    if (fd >= 0) ::close(fd);
  }
  std::vector<std::uint32_t> Missing() const {
    std::vector<std::uint32_t> m;
    for (std::uint32_t i = 0; i < chunk_count; ++i)
      if (!have[i]) m.push_back(i);
    return m;
  }
};

UploadSpool::UploadSpool(std::string dir, double idle_timeout_s, std::uint64_t max_bytes, int max_per_client)
    : dir_(std::move(dir)), idle_timeout_s_(idle_timeout_s), max_bytes_(max_bytes), max_per_client_(max_per_client) {
  if (dir_.empty()) return;
  fs::create_directories(dir_);
  // Partial uploads of an earlier run cannot be resumed (their chunk maps were in memory):
  // discard them cleanly.
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (e.path().extension() == ".part") {
      log::Info("discarding partial upload {} of an earlier run", e.path().string());
      fs::remove(e.path());
    }
  }
}

UploadSpool::~UploadSpool() {
  std::lock_guard<std::mutex> lk(mu_);
  for (auto& [id, s] : sessions_) {
    std::error_code ec;
    fs::remove(s->path, ec);
  }
}

std::shared_ptr<UploadSpool::Session> UploadSpool::Find(const std::string& id) {
  std::lock_guard<std::mutex> lk(mu_);
  auto it = sessions_.find(id);
  SWEEP_THROW_UNLESS(it != sessions_.end(),
                     "upload '{}' is not in progress (unknown, committed, aborted or expired)", id);
  return it->second;
}

std::pair<std::string, std::vector<std::uint32_t>> UploadSpool::Begin(const BeginArgs& a) {
  SWEEP_THROW_UNLESS(!dir_.empty(), "this service takes no uploads (no spool directory)");
  if (!a.upload_id.empty()) {
    auto s = Find(a.upload_id);
    std::lock_guard<std::mutex> lk(s->mu);
    SWEEP_THROW_UNLESS(s->total_size == a.total_size && s->chunk_size == a.chunk_size &&
                           s->total_crc32 == a.total_crc32,
                       "upload '{}' cannot resume: size, chunk size or CRC differ from its start",
                       a.upload_id);
    s->last = std::chrono::steady_clock::now();
    return {s->id, s->Missing()};
  }
  SWEEP_THROW_UNLESS(a.kind == "tum" || a.kind == "rgbd" || a.kind == "cloud",
                     "upload kind must be tum, rgbd or cloud, got '{}'", a.kind);
  SWEEP_THROW_UNLESS(a.total_size > 0, "upload total_size must be > 0");
  SWEEP_THROW_UNLESS(a.total_size <= max_bytes_, "upload of {} bytes exceeds the limit of {} bytes",
                     a.total_size, max_bytes_);
  SWEEP_THROW_UNLESS(a.chunk_size >= 1024 && a.chunk_size <= (64u << 20),
                     "chunk_size must be in [1 KiB, 64 MiB], got {}", a.chunk_size);
  const std::uint64_t expect = (a.total_size + a.chunk_size - 1) / a.chunk_size;
  SWEEP_THROW_UNLESS(a.chunk_count == expect,
                     "chunk_count {} does not match total_size {} / chunk_size {} (expected {})",
                     a.chunk_count, a.total_size, a.chunk_size, expect);
  {
    // Bounded before the spool file is made: a client that begins uploads without finishing
    // them must not fill the disk or the session table.
    std::lock_guard<std::mutex> lk(mu_);
    int mine = 0;
    std::uint64_t reserved = 0;
    for (const auto& [sid, other] : sessions_) {
      if (other->client == a.client) ++mine;
      reserved += other->total_size;
    }
    SWEEP_THROW_UNLESS(mine < max_per_client_,
                       "client '{}' already has {} uploads in progress (at most {}: max_uploads_per_client); "
                       "finish or abort one, or wait {:.0f} s for an idle one to expire",
                       a.client, mine, max_per_client_, idle_timeout_s_);
    SWEEP_THROW_UNLESS(a.total_size <= max_bytes_ - std::min(reserved, max_bytes_),
                       "upload of {} bytes refused: uploads in progress already reserve {} of the {} bytes allowed "
                       "(max_upload_mb)",
                       a.total_size, reserved, max_bytes_);
  }
  {
    // The bytes must fit on the spool's file system with room to spare for the store (the
    // spool file is sparse: without this check a full disk shows only at some later chunk).
    std::error_code ec;
    const auto space = std::filesystem::space(dir_, ec);
    constexpr std::uint64_t kReserve = 16u << 20;
    SWEEP_THROW_UNLESS(ec || space.available >= a.total_size + kReserve,
                       "upload of {} bytes refused: the store's file system has {} bytes free ({} needed with "
                       "a reserve of {}); free space or lower the retention bounds (sweepctl store --gc)",
                       a.total_size, space.available, a.total_size + kReserve, kReserve);
  }
  auto s = std::make_shared<Session>();
  s->id = NewId("up");
  s->client = a.client;
  s->kind = a.kind;
  s->total_size = a.total_size;
  s->chunk_size = a.chunk_size;
  s->chunk_count = a.chunk_count;
  s->total_crc32 = a.total_crc32;
  s->have.assign(a.chunk_count, false);
  s->path = dir_ + "/" + s->id + ".part";
  s->fd = ::open(s->path.c_str(), O_CREAT | O_TRUNC | O_RDWR | O_CLOEXEC, 0600);
  SWEEP_THROW_UNLESS(s->fd >= 0, "cannot create spool file '{}'", s->path);
  if (::ftruncate(s->fd, static_cast<off_t>(a.total_size)) != 0) {
    SWEEP_THROW(Status::kInternal, "cannot size spool file '{}' to {} bytes", s->path, a.total_size);
  }
  std::lock_guard<std::mutex> lk(mu_);
  sessions_[s->id] = s;
  return {s->id, s->Missing()};
}

void UploadSpool::Chunk(const std::string& id, std::uint32_t index, std::uint32_t crc,
                        const std::uint8_t* data, std::size_t size) {
  auto s = Find(id);
  std::lock_guard<std::mutex> lk(s->mu);
  s->last = std::chrono::steady_clock::now();
  SWEEP_THROW_UNLESS(index < s->chunk_count, "chunk index {} out of range (upload '{}' has {} chunks)",
                     index, id, s->chunk_count);
  const std::uint64_t offset = std::uint64_t(index) * s->chunk_size;
  const std::uint64_t expect = std::min<std::uint64_t>(s->chunk_size, s->total_size - offset);
  SWEEP_THROW_UNLESS(size == expect, "chunk {} of upload '{}' has {} bytes, expected {}", index, id,
                     size, expect);
  const std::uint32_t got = Crc32(data, size);
  SWEEP_THROW_UNLESS(got == crc, "chunk {} of upload '{}': CRC mismatch (sent {:08x}, got {:08x})",
                     index, id, crc, got);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t w = ::pwrite(s->fd, data + done, size - done, static_cast<off_t>(offset + done));
    if (w <= 0) {
      const int e = errno;
      SWEEP_THROW(Status::kInternal, "writing spool file '{}' failed: {}{}", s->path, std::strerror(e),
                  e == ENOSPC ? " (the store's file system is full)" : "");
    }
    done += static_cast<std::size_t>(w);
  }
  s->have[index] = true;
}

std::string UploadSpool::Commit(const std::string& id, std::uint32_t total_crc32,
                                const UploadCommitFn& commit, std::vector<std::uint32_t>* missing) {
  auto s = Find(id);
  std::string path, kind;
  {
    std::lock_guard<std::mutex> lk(s->mu);
    s->last = std::chrono::steady_clock::now();
    *missing = s->Missing();
    if (!missing->empty()) {
      SWEEP_THROW(Status::kInvalidArgument, "upload '{}' is incomplete: {} of {} chunks missing", id,
                  missing->size(), s->chunk_count);
    }
    SWEEP_THROW_UNLESS(total_crc32 == s->total_crc32,
                       "upload '{}': COMMIT CRC {:08x} differs from BEGIN CRC {:08x}", id,
                       total_crc32, s->total_crc32);
    // Verify the whole file as written.
    std::vector<std::uint8_t> buf(1 << 20);
    std::uint32_t crc = 0;
    std::uint64_t off = 0;
    while (off < s->total_size) {
      const ssize_t r = ::pread(s->fd, buf.data(), buf.size(), static_cast<off_t>(off));
      if (r <= 0) SWEEP_THROW(Status::kInternal, "reading spool file '{}' failed", s->path);
      crc = Crc32(buf.data(), static_cast<std::size_t>(r), crc);
      off += static_cast<std::uint64_t>(r);
    }
    if (crc != s->total_crc32) {
      Remove(id);
      SWEEP_THROW(Status::kInvalidArgument,
                  "upload '{}': whole-bundle CRC mismatch (expected {:08x}, got {:08x}); discarded",
                  id, s->total_crc32, crc);
    }
    ::fsync(s->fd);
    ::close(s->fd);
    s->fd = -1;
    path = s->path;
    kind = s->kind;
  }
  {
    std::lock_guard<std::mutex> lk(mu_);
    sessions_.erase(id);
  }
  try {
    return commit(path, kind);
  } catch (...) {
    std::error_code ec;
    fs::remove(path, ec);
    throw;
  }
}

void UploadSpool::Remove(const std::string& id) {
  std::shared_ptr<Session> s;
  {
    std::lock_guard<std::mutex> lk(mu_);
    auto it = sessions_.find(id);
    if (it == sessions_.end()) return;
    s = it->second;
    sessions_.erase(it);
  }
  std::error_code ec;
  fs::remove(s->path, ec);
}

void UploadSpool::Abort(const std::string& id) {
  Find(id);
  Remove(id);
}

int UploadSpool::Expire() {
  std::vector<std::string> stale;
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lk(mu_);
    for (auto& [id, s] : sessions_) {
      std::unique_lock<std::mutex> sl(s->mu, std::try_to_lock);
      if (sl.owns_lock() && std::chrono::duration<double>(now - s->last).count() > idle_timeout_s_)
        stale.push_back(id);
    }
  }
  for (const auto& id : stale) {
    log::Warn("upload {} idle for more than {:.0f} s: discarded", id, idle_timeout_s_);
    Remove(id);
  }
  return static_cast<int>(stale.size());
}

std::size_t UploadSpool::size() const {
  std::lock_guard<std::mutex> lk(mu_);
  return sessions_.size();
}

}  // namespace sweep::transport::detail
