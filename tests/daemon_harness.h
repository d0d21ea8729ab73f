#pragma once
// Starts the real sweepd (and sweep-bridge) as child processes on a private DDS domain with
// the loopback-only profile, each test in its own domain and store directory.

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace sweep::testing {

inline std::string LoopbackUri() {
  return std::string("file://") + SWEEP_SOURCE_DIR + "/config/cyclonedds-loopback.xml";
}

/// Every process of the test (and this one) uses the loopback profile.
inline void UseLoopback() { ::setenv("CYCLONEDDS_URI", LoopbackUri().c_str(), 1); }

inline std::string TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("sweep_it_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

class Process {
 public:
  Process() = default;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() { Kill(); }

  /// Starts `exe` with `args`; `env` entries ("K=V") are added to this process's environment.
  void Start(const std::string& exe, const std::vector<std::string>& args,
             const std::vector<std::string>& env = {}, const std::string& log_file = "",
             const std::string& stdout_file = "") {
    pid_ = ::fork();
    if (pid_ == 0) {
      for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
      if (!log_file.empty()) {
        FILE* f = std::freopen(log_file.c_str(), "a", stderr);
        (void)f;
      }
      if (!stdout_file.empty()) {
        FILE* f = std::freopen(stdout_file.c_str(), "w", stdout);
        (void)f;
      }
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(exe.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
  }
  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0) return false;
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      status_ = st;
      pid_ = -1;
      return false;
    }
    return true;
  }
  /// Sends `sig` and waits up to `timeout_s`; returns the exit status (or -1 on timeout).
  int Signal(int sig, double timeout_s = 15) {
    if (pid_ <= 0) return status_;
    ::kill(pid_, sig);
    return Wait(timeout_s);
  }
  int Wait(double timeout_s) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(int(timeout_s * 1000));
    while (std::chrono::steady_clock::now() < until) {
      if (!running()) return status_;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }
  void Kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

inline std::string Bin(const std::string& name) { return std::string(SWEEP_BIN_DIR) + "/" + name; }

/// Runs a command line, returns its exit code (stdout to `out` when given).
inline int RunCommand(const std::string& cmd, std::string* out = nullptr) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  std::string s;
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) s.append(buf, n);
  const int st = ::pclose(p);
  if (out) *out = s;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// A sweep.mission.v1 instance: one 0.3 x 0.25 m wall panel in front of the default robot at
/// w = 0.1 m, whose trajectory lasts seconds (for execution tests and the bridge bench).
inline const char* WallPanelMission() {
  return R"({"format": "sweep.mission.v1", "objective": "transit", "sensor_width": 0.1, "start": [0.5, 0, 0.7],
    "surfaces": [{"id": "panel", "polygon": [[0.9, -0.15, 0.55], [0.9, 0.15, 0.55], [0.9, 0.15, 0.8], [0.9, -0.15, 0.8]]}]})";
}

/// CLOCK_MONOTONIC in ns: the clock std::chrono::steady_clock uses in every process here, so
/// stamps from the daemons (the bridge's stop tick) compare with the test's own.
inline std::int64_t MonoNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// How often `what` occurs in `text`.
inline std::size_t CountOf(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// Polls `f` every 5 ms until it holds or `timeout_s` passed; its last answer.
inline bool WaitFor(const std::function<bool()>& f, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < until) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return f();
}

/// A DDS domain of its own for this test process (a lock file per domain id, so tests running
/// at once never share one).
class DomainLock {
 public:
  explicit DomainLock(int first = 210, int last = 229) {
    for (int d = first; d <= last; ++d) {
      const std::string p = "/tmp/sweep_test_domain_" + std::to_string(d) + ".lock";
      const int fd = ::open(p.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
        fd_ = fd;
        domain_ = d;
        return;
      }
      ::close(fd);
    }
  }
  ~DomainLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  int domain() const { return domain_; }

 private:
  int fd_ = -1, domain_ = -1;
};

}  // namespace sweep::testing
