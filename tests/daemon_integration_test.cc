// The real sweepd and the real client over DDS, loopback only, a private domain per test.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "daemon_harness.h"
#include "sweep/client/client.h"
#include "sweep/core/crc32.h"
#include "sweep/transport/bundle.h"
#include "sweep/transport/client.h"

namespace fs = std::filesystem;

namespace sweep::testing {
namespace {

class DaemonTest : public ::testing::Test {
 protected:
  void SetUp() override { UseLoopback(); }

  /// Starts sweepd on `domain` with a fresh (or the given) store.
  void StartDaemon(int domain, const std::string& store, const std::vector<std::string>& extra = {},
                   const std::vector<std::string>& env = {}) {
    domain_ = domain;
    store_ = store;
    std::vector<std::string> args = {"--domain", std::to_string(domain), "--store", store,
                                     "--log-level", "info"};
    args.insert(args.end(), extra.begin(), extra.end());
    daemon_.Start(Bin("sweepd"), args, env, store + "/../sweepd.log");
  }

  client::Client MakeClient(double timeout_s = 10) {
    client::Options o;
    o.domain = domain_;
    o.timeout_s = timeout_s;
    return client::Client(o);
  }

  int domain_ = 0;
  std::string store_;
  Process daemon_;
};

TEST_F(DaemonTest, StatusIsAnswered) {
  const auto dir = TempDir("status");
  StartDaemon(101, dir + "/store");
  client::Client c = [&] { client::Options o; o.domain = 101; return client::Client(o); }();
  auto s = c.Status();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->robot, "robot1");
  EXPECT_EQ(s->state, "idle");
  EXPECT_EQ(s->plans, 0u);
  auto plans = c.Plans();
  ASSERT_TRUE(plans.ok()) << plans.message();
  EXPECT_TRUE(plans->empty());
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, SixteenConcurrentClientsNoneLostOrCrossed) {
  const auto dir = TempDir("concurrent");
  StartDaemon(102, dir + "/store");
  constexpr int kClients = 16, kRequests = 50;
  std::atomic<int> ok{0}, failed{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&] {
      client::Options o;
      o.domain = 102;
      o.timeout_s = 20;
      client::Client c(o);
      for (int k = 0; k < kRequests; ++k) {
        // GetStatus checks that the reply echoes this request's nonce.
        auto s = c.Status();
        (s.ok() ? ok : failed)++;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok.load(), kClients * kRequests);
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, UploadStoresScanAndSurvivesSigkill) {
  const auto dir = TempDir("upload");
  StartDaemon(103, dir + "/store");
  // A made scan directory of ~3 MB (several chunks).
  const std::string scan = dir + "/scan";
  fs::create_directories(scan + "/depth");
  std::mt19937 rng(7);
  for (int f = 0; f < 3; ++f) {
    std::ofstream o(scan + "/depth/" + std::to_string(f) + ".bin", std::ios::binary);
    for (int i = 0; i < 1000000; ++i) o.put(static_cast<char>(rng() & 0xFF));
  }
  {
    std::ofstream o(scan + "/frames.txt");
    o << "# test\n";
  }
  std::string scan_id;
  {
    auto c = MakeClient(30);
    std::uint64_t last_done = 0;
    auto r = c.UploadScan("rgbd", scan, [&](std::uint64_t done, std::uint64_t) { last_done = done; });
    ASSERT_TRUE(r.ok()) << r.message();
    scan_id = *r;
    EXPECT_GT(last_done, 3000000u);
    auto s = c.Status();
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->scans, 1u);
  }
  // Killed without warning, restarted on the same store: the acknowledged scan is there.
  daemon_.Signal(SIGKILL);
  StartDaemon(103, dir + "/store");
  auto c = MakeClient(10);
  auto s = c.Status();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->scans, 1u);
  const std::string blob = dir + "/store/blobs/scan/" + scan_id;
  ASSERT_TRUE(fs::exists(blob));
  const auto files = transport::UnpackBundle(blob, dir + "/unpacked");
  EXPECT_EQ(files.size(), 4u);
  EXPECT_EQ(fs::file_size(dir + "/unpacked/depth/1.bin"), 1000000u);
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, MalformedRequestsGetErrorsAndDaemonKeepsServing) {
  const auto dir = TempDir("malformed");
  StartDaemon(104, dir + "/store");
  auto c = MakeClient(10);
  std::vector<std::uint8_t> junk(5000, 1);
  transport::ServiceClient::UploadOptions uo;
  uo.kind = "nonsense";
  auto r = c.raw().Upload(junk, uo);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kInvalidArgument);
  EXPECT_NE(r.message().find("nonsense"), std::string::npos) << r.message();
  uo.kind = "cloud";
  uo.resume_id = "up-does-not-exist";
  r = c.raw().Upload(junk, uo);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kInvalidArgument);
  EXPECT_NE(r.message().find("up-does-not-exist"), std::string::npos) << r.message();
  // Still serving, nothing stored.
  auto s = c.Status();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->scans, 0u);
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, ClientThatDiesMidUploadLeavesNothingBehind) {
  const auto dir = TempDir("vanish");
  StartDaemon(105, dir + "/store", {"--config", dir + "/sweepd.yaml"});
  {
    std::ofstream o(dir + "/sweepd.yaml");
    o << "upload_idle_timeout_s: 1\n";
  }
  daemon_.Kill();
  StartDaemon(105, dir + "/store", {"--config", dir + "/sweepd.yaml"});
  const pid_t child = ::fork();
  if (child == 0) {
    // Begin an upload, send a few chunks, and vanish without a word.
    client::Options o;
    o.domain = 105;
    client::Client c(o);
    std::vector<std::uint8_t> big(8u << 20, 3);
    transport::ServiceClient::UploadOptions uo;
    uo.kind = "cloud";
    uo.window = 1;
    int chunks = 0;
    (void)c.raw().Upload(big, uo, [&](std::uint64_t done, std::uint64_t) {
      if (done > 0 && ++chunks == 3) ::_exit(0);
    });
    ::_exit(1);
  }
  int st = 0;
  ::waitpid(child, &st, 0);
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  auto c = MakeClient(10);
  auto s = c.Status();
  ASSERT_TRUE(s.ok()) << s.message();
  // The abandoned upload is discarded after the idle timeout; no scan is stored.
  bool discarded = false;
  for (int i = 0; i < 50 && !discarded; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    auto s2 = c.Status();
    ASSERT_TRUE(s2.ok());
    discarded = s2->uploads_in_progress == 0;
  }
  EXPECT_TRUE(discarded);
  EXPECT_EQ(c.Status()->scans, 0u);
  std::size_t spool_files = 0;
  for (auto& e : fs::directory_iterator(dir + "/store/spool")) spool_files += e.is_regular_file();
  EXPECT_EQ(spool_files, 0u);
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

// Resident memory of a process in KiB (VmRSS of /proc/PID/status).
long RssKiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

TEST_F(DaemonTest, HundredMalformedUploadsLeaveSweepdServingAtItsBaselineMemory) {
  // Four kinds of bad bundle, 2 MiB each, each refused when committed (before it is stored):
  // not a bundle, a path with '..', a file over max_upload_file_mb, a size claim past the end.
  const auto dir = TempDir("malformed_rss");
  {
    std::ofstream o(dir + "/sweepd.yaml");
    o << "max_upload_file_mb: 1\n";
  }
  StartDaemon(111, dir + "/store", {"--config", dir + "/sweepd.yaml"});
  auto c = MakeClient(20);
  auto bundle_of = [](const std::string& path, std::uint64_t claimed, std::size_t bytes) {
    std::vector<std::uint8_t> b = {'S', 'W', 'B', '1', 1, 0, 0, 0};
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(path.size() >> (8 * i)));
    b.insert(b.end(), path.begin(), path.end());
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(claimed >> (8 * i)));
    b.resize(b.size() + bytes, 7);
    return b;
  };
  const std::size_t mb2 = 2u << 20;
  const std::vector<std::pair<std::string, std::vector<std::uint8_t>>> bad = {
      {"not a sweep scan bundle", std::vector<std::uint8_t>(mb2, 9)},
      {"must not contain '..'", bundle_of("../escape.pcd", mb2, mb2)},
      {"exceeds the per-file limit", bundle_of("cloud.pcd", mb2, mb2)},
      {"truncated", bundle_of("cloud.pcd", 900000, 800000)},
  };
  transport::ServiceClient::UploadOptions uo;
  uo.kind = "cloud";
  auto send = [&](int i) {
    const auto& [needle, bytes] = bad[static_cast<std::size_t>(i) % bad.size()];
    auto r = c.raw().Upload(bytes, uo);
    ASSERT_FALSE(r.ok()) << "bad bundle " << i << " was stored";
    EXPECT_EQ(r.status(), Status::kInvalidArgument);
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  for (int i = 0; i < 8; ++i) send(i);  // warm-up: allocator pools, DDS buffers
  const long baseline = RssKiB(daemon_.pid());
  ASSERT_GT(baseline, 0);
  for (int i = 0; i < 100; ++i) send(i);
  const long after = RssKiB(daemon_.pid());
  EXPECT_LE(after, baseline * 11 / 10) << "RSS " << baseline << " KiB before, " << after << " KiB after";
  std::printf("sweepd RSS after 8 malformed uploads %ld KiB, after 100 more %ld KiB\n", baseline, after);
  auto s = c.Status();
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->scans, 0u);
  EXPECT_EQ(s->uploads_in_progress, 0u);
  std::size_t spool_files = 0;
  for (auto& e : fs::directory_iterator(dir + "/store/spool")) spool_files += e.is_regular_file();
  EXPECT_EQ(spool_files, 0u);
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, StoreUsageRetentionPinningAndAFullDisk) {
  // The store on a 24 MiB file system of its own (tmpfs; the test needs to mount one).
  const auto dir = TempDir("store_full");
  const std::string fsdir = dir + "/fs";
  fs::create_directories(fsdir);
  if (RunCommand("mount -t tmpfs -o size=24m sweep-test-fs " + fsdir + " 2>/dev/null", nullptr) != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (needs root): the full-disk part of the store test is skipped";
  struct Unmount {
    std::string d;
    ~Unmount() { RunCommand("umount -l " + d + " 2>/dev/null", nullptr); }
  } unmount{fsdir};
  {
    std::ofstream o(dir + "/sweepd.yaml");
    o << "retention_max_scans: 2\nretention_min_age_s: 0\nretention_period_s: 0\n";
  }
  StartDaemon(112, fsdir + "/store", {"--config", dir + "/sweepd.yaml"});
  auto c = MakeClient(20);
  transport::ServiceClient::UploadOptions uo;
  uo.kind = "cloud";
  auto bundle = [](std::size_t bytes) {
    return transport::PackBundle({{"cloud.pcd", std::vector<std::uint8_t>(bytes, 5)}});
  };
  std::vector<std::string> scans;
  for (int i = 0; i < 3; ++i) {
    auto r = c.raw().Upload(bundle(100000), uo);
    ASSERT_TRUE(r.ok()) << r.message();
    scans.push_back(*r);
  }
  auto ctl = [&](const std::string& args, nlohmann::json* j) {
    std::string out;
    const int rc = RunCommand(Bin("sweepctl") + " --domain 112 --json store " + args + " 2>&1", &out);
    if (j) *j = nlohmann::json::parse(out, nullptr, false);
    return rc;
  };
  nlohmann::json j;
  ASSERT_EQ(ctl("", &j), 0) << j.dump();
  EXPECT_EQ(j["kinds"]["scan"]["count"], 3);
  EXPECT_EQ(j["integrity"], "ok");
  EXPECT_GT(j["free_bytes"].get<std::uint64_t>(), 0u);
  // Over the limit of 2 scans: the oldest would go; pinned, the next oldest goes instead.
  ASSERT_EQ(ctl("--gc --dry-run", &j), 0) << j.dump();
  ASSERT_EQ(j["removed"].size(), 1u);
  EXPECT_EQ(j["removed"][0]["id"], scans[0]);
  ASSERT_EQ(ctl("--pin scan " + scans[0], &j), 0) << j.dump();
  EXPECT_NE(ctl("--pin scan sc-none", nullptr), 0);
  ASSERT_EQ(ctl("--gc", &j), 0) << j.dump();
  ASSERT_EQ(j["removed"].size(), 1u);
  EXPECT_EQ(j["removed"][0]["id"], scans[1]);
  EXPECT_EQ(c.Status()->scans, 2u);

  // Fill the file system but for 4 MiB: an 8 MiB upload is refused at once, naming the space;
  // what is stored stays intact and the daemon serves on.
  const auto space = fs::space(fsdir);
  {
    std::ofstream filler(fsdir + "/filler", std::ios::binary);
    const std::vector<char> block(1 << 20, 0);
    for (std::uint64_t left = space.available - (4u << 20); left >= block.size(); left -= block.size())
      filler.write(block.data(), static_cast<std::streamsize>(block.size()));
  }
  auto r = c.raw().Upload(bundle(8u << 20), uo);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("file system has"), std::string::npos) << r.message();
  // Completely full: even a small upload is refused, the store still reads and checks out.
  {
    std::ofstream more(fsdir + "/filler2", std::ios::binary);
    const std::vector<char> block(64 << 10, 0);
    while (more.write(block.data(), static_cast<std::streamsize>(block.size()))) {
    }
  }
  r = c.raw().Upload(bundle(1000), uo);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("file system has"), std::string::npos) << r.message();
  ASSERT_EQ(ctl("", &j), 0) << j.dump();
  EXPECT_EQ(j["integrity"], "ok");
  EXPECT_EQ(j["kinds"]["scan"]["count"], 2);
  ASSERT_TRUE(c.Status().ok());
  // Space returns: uploads are stored again.
  fs::remove(fsdir + "/filler");
  fs::remove(fsdir + "/filler2");
  r = c.raw().Upload(bundle(100000), uo);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(ctl("", &j), 0);
  EXPECT_EQ(j["kinds"]["scan"]["count"], 3);
  EXPECT_EQ(j["integrity"], "ok");
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, SweepctlExitsFiveWithoutDaemon) {
  std::string out;
  const int rc = RunCommand(Bin("sweepctl") + " --domain 106 --timeout 0.5 status 2>&1", &out);
  EXPECT_EQ(rc, 5) << out;
  EXPECT_NE(out.find("unavailable"), std::string::npos) << out;
}

TEST_F(DaemonTest, SweepctlTalksToDaemon) {
  const auto dir = TempDir("ctl");
  StartDaemon(107, dir + "/store");
  std::string out;
  ASSERT_EQ(RunCommand(Bin("sweepctl") + " --domain 107 --json status", &out), 0) << out;
  EXPECT_NE(out.find("\"robot\":\"robot1\""), std::string::npos) << out;
  ASSERT_EQ(RunCommand(Bin("sweepctl") + " --domain 107 --json plans", &out), 0) << out;
  EXPECT_EQ(out, "[]\n");
  ASSERT_EQ(RunCommand(Bin("sweepctl") + " --domain 107 --json fleet", &out), 0) << out;
  EXPECT_NE(out.find("\"alive\":true"), std::string::npos) << out;
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, FleetSeesBridgeAndDaemonAndMarksLostRobots) {
  const auto dir = TempDir("fleet");
  StartDaemon(108, dir + "/store");
  Process bridge;
  bridge.Start(Bin("sweep-bridge"), {"--domain", "108", "--robot", "robot1", "--state-dir", dir + "/bridge-state"});
  Process other;
  other.Start(Bin("sweepd"), {"--domain", "108", "--robot", "robot2", "--store", dir + "/store2"});
  auto c = MakeClient(10);
  ASSERT_TRUE(c.Status().ok());
  std::vector<client::RobotStatusInfo> fleet;
  for (int i = 0; i < 20; ++i) {
    fleet = c.Fleet(1.0);
    if (fleet.size() >= 3) break;
  }
  ASSERT_EQ(fleet.size(), 3u);
  std::set<std::string> seen;
  for (const auto& f : fleet) seen.insert(f.robot + "/" + f.component);
  EXPECT_TRUE(seen.count("robot1/sweepd"));
  EXPECT_TRUE(seen.count("robot1/sweep-bridge"));
  EXPECT_TRUE(seen.count("robot2/sweepd"));
  // robot2 dies hard: its liveliness lease (3 s) runs out and the monitor says so.
  other.Kill();
  bool lost = false;
  for (int i = 0; i < 60 && !lost; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    for (const auto& f : c.Fleet(0.2))
      if (f.robot == "robot2" && !f.alive) lost = true;
  }
  EXPECT_TRUE(lost);
  EXPECT_EQ(bridge.Signal(SIGTERM), 0);
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

TEST_F(DaemonTest, SdNotifyReadyWatchdogStopping) {
  const auto dir = TempDir("notify");
  const std::string sock = dir + "/notify.sock";
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  timeval tv{0, 200000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  StartDaemon(109, dir + "/store", {}, {"NOTIFY_SOCKET=" + sock, "WATCHDOG_USEC=400000"});
  std::string all;
  auto drain = [&](double seconds, const std::string& until) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(int(seconds * 1000));
    char buf[4096];
    while (std::chrono::steady_clock::now() < end) {
      const ssize_t n = ::recv(fd, buf, sizeof(buf), 0);
      if (n > 0) all.append(buf, static_cast<std::size_t>(n)).append("\n");
      if (!until.empty() && all.find(until) != std::string::npos) return;
    }
  };
  drain(10, "WATCHDOG=1");
  EXPECT_NE(all.find("READY=1"), std::string::npos) << all;
  EXPECT_NE(all.find("WATCHDOG=1"), std::string::npos) << all;
  EXPECT_LT(all.find("READY=1"), all.find("WATCHDOG=1"));
  ::kill(daemon_.pid(), SIGTERM);
  drain(5, "STOPPING=1");
  EXPECT_NE(all.find("STOPPING=1"), std::string::npos) << all;
  EXPECT_EQ(daemon_.Wait(15), 0);
  ::close(fd);
}

TEST_F(DaemonTest, BadConfigReportsEveryProblemAndExitsTwo) {
  const auto dir = TempDir("badcfg");
  {
    std::ofstream o(dir + "/sweepd.yaml");
    o << "workers: 0\nlog_level: loud\nstatus_perod_s: 1\n";
  }
  std::string out;
  const int rc = RunCommand(Bin("sweepd") + " --config " + dir + "/sweepd.yaml --check-config 2>&1", &out);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("workers"), std::string::npos) << out;
  EXPECT_NE(out.find("log_level"), std::string::npos) << out;
  EXPECT_NE(out.find("status_perod_s"), std::string::npos) << out;
}

}  // namespace
}  // namespace sweep::testing
