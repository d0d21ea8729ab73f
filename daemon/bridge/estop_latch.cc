#include "estop_latch.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace fs = std::filesystem;

namespace sweep::daemon {

namespace {
std::string WallTime(std::int64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / 1000000000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}
bool WriteAll(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t w = ::write(fd, s.data() + off, s.size() - off);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    off += static_cast<std::size_t>(w);
  }
  return true;
}
}  // namespace

EstopLatch::EstopLatch(const std::string& dir) : dir_(dir), path_((fs::path(dir) / "estop.state").string()) {
  SWEEP_THROW_UNLESS(!dir.empty(), "the bridge needs a state directory for its latched e-stop (state_dir)");
  std::error_code ec;
  fs::create_directories(dir, ec);
  SWEEP_THROW_UNLESS(fs::is_directory(dir), "state directory '{}' cannot be created: {}", dir, ec.message());
  SWEEP_THROW_UNLESS(::access(dir.c_str(), W_OK) == 0, "state directory '{}' is not writable: {}", dir,
                     std::strerror(errno));
  std::ifstream in(path_);
  if (!in) {
    if (fs::exists(path_)) {
      engaged_ = true;
      source_ = "unreadable state file";
      log::Error("e-stop state file {} exists but cannot be read: the e-stop counts as ENGAGED", path_);
    }
    return;
  }
  std::string format, line;
  std::getline(in, format);
  int engaged = -1;
  std::string source;
  std::int64_t stamp = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string k;
    ls >> k;
    if (k == "engaged") ls >> engaged;
    else if (k == "stamp_ns") ls >> stamp;
    else if (k == "source") std::getline(ls >> std::ws, source);
  }
  if (format != "sweep.estop.v1" || (engaged != 0 && engaged != 1)) {
    engaged_ = true;
    source_ = "corrupt state file";
    log::Error("e-stop state file {} is corrupt: the e-stop counts as ENGAGED until released", path_);
    return;
  }
  engaged_ = engaged == 1;
  source_ = source;
  stamp_ns_ = stamp;
  if (engaged_) log::Warn("EMERGENCY STOP latched (from {}): engaged by {}", path_, source_);
}

bool EstopLatch::Save(bool engaged, const std::string& source, std::int64_t stamp_ns, std::string* error) {
  const std::string tmp = path_ + ".tmp";
  std::ostringstream os;
  os << "sweep.estop.v1\nengaged " << (engaged ? 1 : 0) << "\nstamp_ns " << stamp_ns << "\nsource " << source
     << "\nchanged " << WallTime(stamp_ns) << "\n";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  bool ok = fd >= 0 && WriteAll(fd, os.str()) && ::fsync(fd) == 0;
  int err = ok ? 0 : errno;
  if (fd >= 0) ::close(fd);
  if (ok && ::rename(tmp.c_str(), path_.c_str()) != 0) {
    ok = false;
    err = errno;
  }
  if (!ok) ::unlink(tmp.c_str());
  if (ok) {
    const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
  } else if (error) {
    *error = fmt::format("cannot write {}: {}", path_, std::strerror(err));
  }
  return ok;
}

transport::EstopAckInfo EstopLatch::Apply(const transport::EstopCommand& c) {
  std::lock_guard<std::mutex> lk(mu_);
  transport::EstopAckInfo a;
  a.command_stamp_ns = c.stamp_ns;
  if (c.engaged) {
    engaged_ = true;  // first: the loop holds at its next tick
    source_ = c.source;
    stamp_ns_ = std::max(stamp_ns_, c.stamp_ns);
    std::string err;
    persisted_ = Save(true, source_, stamp_ns_, &err);
    detail_ = persisted_ ? "engaged and latched in " + path_ : "engaged, but NOT latched on disk: " + err;
  } else if (engaged_ && c.stamp_ns <= stamp_ns_) {
    // An older release (history from a writer that outlived the engage): ignored.
    detail_ = fmt::format("release from {} ignored: older than the engage by {} at {}", c.source, source_,
                          WallTime(stamp_ns_));
  } else if (engaged_) {
    std::string err;
    if (Save(false, c.source, c.stamp_ns, &err)) {
      engaged_ = false;  // only once the release is on disk
      source_ = c.source;
      stamp_ns_ = c.stamp_ns;
      persisted_ = true;
      detail_ = "released";
    } else {
      detail_ = "release NOT applied: " + err;
    }
  } else {
    detail_ = "was not engaged";
  }
  a.engaged = engaged_;
  a.source = source_;
  a.persisted = persisted_;
  a.detail = detail_;
  return a;
}

bool EstopLatch::RetryPersist() {
  std::lock_guard<std::mutex> lk(mu_);
  if (!engaged_ || persisted_) return false;
  std::string err;
  persisted_ = Save(true, source_, stamp_ns_, &err);
  if (persisted_) detail_ = "engaged and latched in " + path_;
  return persisted_;
}

transport::EstopAckInfo EstopLatch::Current() const {
  std::lock_guard<std::mutex> lk(mu_);
  transport::EstopAckInfo a;
  a.engaged = engaged_;
  a.source = source_;
  a.persisted = persisted_;
  a.detail = engaged_ ? "latched" : "released";
  return a;
}

std::string EstopLatch::Describe() const {
  std::lock_guard<std::mutex> lk(mu_);
  if (!engaged_) return "released";
  return fmt::format("engaged by {}{}", source_.empty() ? "?" : source_,
                     stamp_ns_ > 0 ? " at " + WallTime(stamp_ns_) : std::string());
}

}  // namespace sweep::daemon
