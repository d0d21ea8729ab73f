// transport: bundles, the upload spool, idl <-> domain round trips, and in-process request/reply
// (dedup against the reply cache, documents, action feedback and cancel) on a private domain.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <thread>

#include "client_impl.h"
#include "convert.h"
#include "sweep/core/check.h"
#include "sweep/core/crc32.h"
#include "sweep/transport/bundle.h"
#include "sweep/transport/fleet.h"
#include "sweep/transport/client.h"
#include "sweep/transport/host.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/robot_io.h"
#include "upload.h"

namespace fs = std::filesystem;
using namespace sweep;
using namespace sweep::transport;

namespace {

std::string TempDir(const std::string& tag) {
  const auto d = fs::temp_directory_path() / ("sweep_transport_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::vector<std::uint8_t> RandomBytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

void WriteFile(const std::string& path, const std::vector<std::uint8_t>& data) {
  std::ofstream o(path, std::ios::binary);
  o.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
}

std::vector<std::uint8_t> ReadFile(const std::string& path) {
  std::ifstream i(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(i), {});
}

}  // namespace

TEST(Bundle, PackUnpackRoundTrip) {
  const auto dir = TempDir("bundle");
  const std::vector<BundleFile> files = {{"frames.txt", {'a', 'b'}},
                                         {"depth/000.png", RandomBytes(1000, 1)},
                                         {"rgb/000.png", {}}};
  const auto b = PackBundle(files);
  WriteFile(dir + "/b.swb", b);
  const auto out = UnpackBundle(dir + "/b.swb", dir + "/out");
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(ReadFile(dir + "/out/depth/000.png"), files[1].data);
  EXPECT_EQ(ReadFile(dir + "/out/frames.txt"), files[0].data);
  EXPECT_TRUE(fs::exists(dir + "/out/rgb/000.png"));
}

TEST(Bundle, DirectoryFileAndStreamedPackingGiveTheSameBytesAsPackBundle) {
  const auto dir = TempDir("bundle_forms");
  const std::vector<BundleFile> files = {{"depth/000.png", RandomBytes(70000, 7)},
                                         {"frames.txt", {'a', 'b'}},
                                         {"rgb/000.png", {}}};
  for (const auto& f : files) {
    fs::create_directories(fs::path(dir + "/scan/" + f.path).parent_path());
    WriteFile(dir + "/scan/" + f.path, f.data);
  }
  EXPECT_EQ(PackDirectory(dir + "/scan"), PackBundle(files));  // sorted by path, read in place
  // One file, mapped behind its header: at page-sized, odd and zero lengths.
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{4096}, std::size_t{300001}}) {
    const auto bytes = RandomBytes(n, static_cast<int>(n % 97) + 1);
    WriteFile(dir + "/cloud.pcd", bytes);
    const auto packed = PackFile(dir + "/cloud.pcd");
    EXPECT_EQ(packed, PackBundle({{"cloud.pcd", bytes}})) << n;
    const FileBundle source(dir + "/cloud.pcd");
    ASSERT_EQ(source.size(), packed.size()) << n;
    std::vector<std::uint8_t> got(static_cast<std::size_t>(source.size()));
    // In pieces that straddle the header and the file, as chunks do.
    for (std::uint64_t off = 0; off < source.size();) {
      const std::size_t len = static_cast<std::size_t>(std::min<std::uint64_t>(7 + off % 5000, source.size() - off));
      source.Read(off, len, got.data() + off);
      off += len;
    }
    EXPECT_EQ(got, packed) << n;
  }
  EXPECT_THROW(FileBundle(dir + "/no_such.pcd"), Error);
  // A file that shrinks while it is sent is an error naming it, not a crash.
  WriteFile(dir + "/cloud.pcd", RandomBytes(5000, 3));
  const FileBundle shrinking(dir + "/cloud.pcd");
  WriteFile(dir + "/cloud.pcd", RandomBytes(10, 3));
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(shrinking.size()));
  try {
    shrinking.Read(0, buf.size(), buf.data());
    ADD_FAILURE() << "a shrunk file was read whole";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cloud.pcd"), std::string::npos) << e.what();
  }
}

TEST(Bundle, RejectsUnsafePathsAndTruncation) {
  const auto dir = TempDir("bundle_bad");
  EXPECT_THROW(PackBundle({{"../etc/passwd", {1}}}), Error);
  EXPECT_THROW(PackBundle({{"/abs", {1}}}), Error);
  auto b = PackBundle({{"a.bin", RandomBytes(100, 2)}});
  b.resize(b.size() - 10);
  WriteFile(dir + "/t.swb", b);
  try {
    UnpackBundle(dir + "/t.swb", dir + "/out");
    ADD_FAILURE() << "a truncated bundle was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  WriteFile(dir + "/m.swb", {'X', 'Y', 'Z', 'W', 0, 0, 0, 0});
  EXPECT_THROW(UnpackBundle(dir + "/m.swb", dir + "/out2"), Error);
}

TEST(Bundle, SizesAreClaimsCheckedAgainstTheFileAndTheLimits) {
  const auto dir = TempDir("bundle_claims");
  auto message = [&](const std::vector<std::uint8_t>& bytes, const UnpackLimits& limits = {}) {
    WriteFile(dir + "/c.swb", bytes);
    try {
      UnpackBundle(dir + "/c.swb", dir + "/out", limits);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // A file size of 2^64 - 1 must not wrap the bounds check (it used to pass it).
  std::vector<std::uint8_t> huge = {'S', 'W', 'B', '1', 1, 0, 0, 0, 1, 0, 0, 0, 'a'};
  for (int i = 0; i < 8; ++i) huge.push_back(0xff);
  EXPECT_NE(message(huge).find("per-file limit"), std::string::npos) << message(huge);
  EXPECT_NE(message(huge, UnpackLimits{~0ull, 10}).find("truncated"), std::string::npos);
  // Per-file limit, repeated names, a file where a directory must go, control characters.
  const auto big = PackBundle({{"cloud.pcd", RandomBytes(3000, 4)}});
  EXPECT_NE(message(big, UnpackLimits{2048, 10}).find("'cloud.pcd' of 3000 bytes exceeds the per-file limit of 2048"),
            std::string::npos);
  EXPECT_EQ(message(big, UnpackLimits{4096, 10}), "accepted");
  fs::remove_all(dir + "/out");
  EXPECT_NE(message(PackBundle({{"a", {1}}, {"a", {2}}})).find("names 'a' twice"), std::string::npos);
  fs::remove_all(dir + "/out");
  EXPECT_NE(message(PackBundle({{"a", {1}}, {"a/b", {2}}})).find("cannot unpack"), std::string::npos);
  std::vector<std::uint8_t> ctl = {'S', 'W', 'B', '1', 1, 0, 0, 0, 3, 0, 0, 0, 'a', 0, 'b', 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_NE(message(ctl).find("control character"), std::string::npos) << message(ctl);
  // The check-only form writes nothing and sees the same problems.
  WriteFile(dir + "/d.swb", PackBundle({{"x/y.txt", {1, 2}}}));
  EXPECT_EQ(UnpackBundle(dir + "/d.swb", ""), std::vector<std::string>{"x/y.txt"});
  WriteFile(dir + "/e.swb", PackBundle({{"x", {1}}, {"x", {1}}}));
  EXPECT_THROW(UnpackBundle(dir + "/e.swb", ""), Error);
}

TEST(UploadSpool, UploadsInProgressAreCappedPerClientAndInBytes) {
  const auto dir = TempDir("spool_caps");
  transport::detail::UploadSpool spool(dir, 60, 10000, 2);
  auto begin = [&](const std::string& client, std::uint64_t size) {
    transport::detail::UploadSpool::BeginArgs a;
    a.kind = "cloud";
    a.total_size = size;
    a.chunk_size = 1024;
    a.chunk_count = static_cast<std::uint32_t>((size + 1023) / 1024);
    a.client = client;
    return spool.Begin(a).first;
  };
  auto refusal = [&](const std::string& client, std::uint64_t size) {
    try {
      begin(client, size);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string a1 = begin("a", 3000);
  begin("a", 3000);
  EXPECT_NE(refusal("a", 100).find("client 'a' already has 2 uploads in progress (at most 2"), std::string::npos);
  begin("b", 3000);  // 9000 of 10000 bytes reserved now
  EXPECT_NE(refusal("b", 2000).find("already reserve 9000 of the 10000 bytes"), std::string::npos)
      << refusal("b", 2000);
  spool.Abort(a1);
  EXPECT_EQ(spool.size(), 2u);
  begin("a", 4000);  // room again, for the client and in bytes
  EXPECT_EQ(spool.size(), 3u);
}

TEST(UploadSpool, ChunksCommitResumeAndCrc) {
  const auto dir = TempDir("spool");
  transport::detail::UploadSpool spool(dir, 60, 1u << 30);
  const auto data = RandomBytes(10000, 3);
  transport::detail::UploadSpool::BeginArgs a;
  a.kind = "cloud";
  a.total_size = data.size();
  a.chunk_size = 4096;
  a.chunk_count = 3;
  a.total_crc32 = Crc32(data.data(), data.size());
  const auto begun = spool.Begin(a);
  const std::string id = begun.first;
  EXPECT_EQ(begun.second, (std::vector<std::uint32_t>{0, 1, 2}));
  auto chunk = [&](std::uint32_t i) {
    const std::size_t off = std::size_t(i) * 4096, len = std::min<std::size_t>(4096, data.size() - off);
    spool.Chunk(id, i, Crc32(data.data() + off, len), data.data() + off, len);
  };
  chunk(0);
  chunk(2);
  // A corrupted chunk is refused and stays missing.
  EXPECT_THROW(spool.Chunk(id, 1, 12345, data.data() + 4096, 4096), Error);
  // Resume reports what is still missing.
  a.upload_id = id;
  EXPECT_EQ(spool.Begin(a).second, (std::vector<std::uint32_t>{1}));
  // Commit before all chunks are in names the missing ones and keeps the session.
  std::vector<std::uint32_t> miss;
  auto commit = [&](const std::string& path, const std::string& kind) {
    EXPECT_EQ(kind, "cloud");
    EXPECT_EQ(ReadFile(path), data);
    fs::remove(path);
    return std::string("scan-1");
  };
  EXPECT_THROW(spool.Commit(id, a.total_crc32, commit, &miss), Error);
  EXPECT_EQ(miss, (std::vector<std::uint32_t>{1}));
  chunk(1);
  EXPECT_EQ(spool.Commit(id, a.total_crc32, commit, &miss), "scan-1");
  EXPECT_EQ(spool.size(), 0u);
  EXPECT_THROW(spool.Chunk(id, 0, 0, data.data(), 1), Error);  // committed: gone
}

TEST(UploadSpool, IdleSessionsExpireAndLeaveNoFiles) {
  const auto dir = TempDir("spool_idle");
  transport::detail::UploadSpool spool(dir, 0.05, 1u << 30);
  transport::detail::UploadSpool::BeginArgs a;
  a.kind = "rgbd";
  a.total_size = 100;
  a.chunk_size = 1024;
  a.chunk_count = 1;
  a.total_crc32 = 1;
  spool.Begin(a);
  EXPECT_EQ(spool.size(), 1u);
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  EXPECT_EQ(spool.Expire(), 1);
  EXPECT_EQ(spool.size(), 0u);
  EXPECT_TRUE(fs::is_empty(dir));
  a.total_size = 0;
  EXPECT_THROW(spool.Begin(a), Error);  // names total_size
  a.total_size = 100;
  a.chunk_size = 100;
  EXPECT_THROW(spool.Begin(a), Error);  // chunk size below 1 KiB
  a.chunk_size = 1024;
  a.kind = "zip";
  EXPECT_THROW(spool.Begin(a), Error);
}

TEST(Convert, PipelineRequestsRoundTrip) {
  using namespace transport::detail;
  SelectArgs s;
  s.scene = "scene-7";
  s.segments = {3, 0, 12};
  SelectBox b;
  b.center = {1, 2, 3};
  b.half_extents = {0.1, 0.2, 0.3};
  b.rpy = {0, 0.5, -1};
  s.boxes = {b};
  s.merge = true;
  Sample<sweep_v1_SelectRequest> sm;
  ToIdl(s, *sm);
  const auto s2 = FromIdl(*sm);
  EXPECT_EQ(s2.scene, s.scene);
  EXPECT_EQ(s2.segments, s.segments);
  ASSERT_EQ(s2.boxes.size(), 1u);
  EXPECT_EQ(s2.boxes[0].rpy, b.rpy);
  EXPECT_EQ(s2.boxes[0].half_extents, b.half_extents);
  EXPECT_TRUE(s2.merge);

  MissionArgs m;
  m.instance_json = R"({"format":"sweep.mission.v1"})";
  m.surfaces = {"s1", "s2"};
  m.has_start = true;
  m.start = {0.5, -1, 2};
  m.solver = "paper-milp";
  m.objective = "total";
  m.sensor_width = 0.1;
  m.time_limit_s = 3;
  m.seed = 42;
  Sample<sweep_v1_MissionRequest> mm;
  ToIdl(m, *mm);
  const auto m2 = FromIdl(*mm);
  EXPECT_EQ(m2.instance_json, m.instance_json);
  EXPECT_EQ(m2.surfaces, m.surfaces);
  EXPECT_EQ(m2.start, m.start);
  EXPECT_EQ(m2.solver, m.solver);
  EXPECT_EQ(m2.objective, m.objective);
  EXPECT_EQ(m2.seed, 42u);
  EXPECT_TRUE(m2.has_start);

  CoverageArgs c{"surf", 0.07, 0.1, 0.02};
  Sample<sweep_v1_CoverageRequest> cm;
  ToIdl(c, *cm);
  const auto c2 = FromIdl(*cm);
  EXPECT_EQ(c2.surface, "surf");
  EXPECT_EQ(c2.width, 0.07);
  EXPECT_EQ(c2.standoff, 0.02);

  Document d{"plan-1", std::string(100000, 'x')};
  Sample<sweep_v1_DocumentReply> dm;
  ToIdl(d, *dm);
  EXPECT_EQ(FromIdl(*dm).json, d.json);

  StatusInfo st;
  st.robot = "r9";
  st.plans = 4;
  st.uploads_in_progress = 2;
  st.store_path = "/var/lib/sweep";
  Sample<sweep_v1_StatusReply> stm;
  ToIdl(st, *stm);
  const auto st2 = FromIdl(*stm);
  EXPECT_EQ(st2.robot, "r9");
  EXPECT_EQ(st2.plans, 4u);
  EXPECT_EQ(st2.uploads_in_progress, 2u);
  EXPECT_EQ(st2.store_path, st.store_path);

  // Ids that do not fit their bounded field are refused, never cut silently.
  CoverageArgs longid{std::string(80, 'a')};
  Sample<sweep_v1_CoverageRequest> lm;
  EXPECT_THROW(ToIdl(longid, *lm), Error);
}

TEST(Convert, EstopCommandAndAckRoundTrip) {
  using namespace transport::detail;
  const EstopCommand c{true, "sweepctl@host", 1234567890123};
  Sample<sweep_v1_EmergencyStop> cm;
  ToIdl(c, "r4", *cm);
  EXPECT_STREQ(cm->robot, "r4");
  const EstopCommand c2 = FromIdl(*cm);
  EXPECT_EQ(c2.engaged, c.engaged);
  EXPECT_EQ(c2.source, c.source);
  EXPECT_EQ(c2.stamp_ns, c.stamp_ns);
  EstopAckInfo a;
  a.engaged = true;
  a.source = "op";
  a.command_stamp_ns = 42;
  a.stamp_ns = 43;
  a.persisted = true;
  a.detail = "engaged and latched in /var/lib/sweep-bridge/estop.state";
  Sample<sweep_v1_EstopAck> am;
  ToIdl(a, "r4", *am);
  const EstopAckInfo a2 = FromIdl(*am);
  EXPECT_EQ(a2.engaged, a.engaged);
  EXPECT_EQ(a2.source, a.source);
  EXPECT_EQ(a2.command_stamp_ns, a.command_stamp_ns);
  EXPECT_EQ(a2.stamp_ns, a.stamp_ns);
  EXPECT_EQ(a2.persisted, a.persisted);
  EXPECT_EQ(a2.detail, a.detail);
}

class InProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    ParticipantOptions po;
    po.domain = 110 + static_cast<int>(::getpid() % 30);  // 110..139
    po.config = "file://" SWEEP_SOURCE_DIR "/config/cyclonedds-loopback.xml";
    server_p_ = std::make_unique<Participant>(po);
    client_p_ = std::make_unique<Participant>(po);
    HostOptions ho;
    ho.robot = "rt1";
    ho.workers = 2;
    host_ = std::make_unique<ServiceHost>(*server_p_, ho);
  }
  void TearDown() override {
    if (host_) host_->Stop();
  }
  ClientOptions Co() const {
    ClientOptions co;
    co.robot = "rt1";
    co.timeout_s = 10;
    co.retry_s = 0.05;  // resend quickly: the server must answer duplicates from its cache
    return co;
  }
  std::unique_ptr<Participant> server_p_, client_p_;
  std::unique_ptr<ServiceHost> host_;
};

TEST_F(InProcess, RetriedRequestsRunTheHandlerOnce) {
  std::atomic<int> calls{0};
  host_->OnCoverage([&](const CoverageArgs& a, CallContext&) {
    ++calls;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // several client retries meanwhile
    return Document{"surf-" + a.surface, R"({"ok":true})"};
  });
  host_->Start();
  ServiceClient c(*client_p_, Co());
  const auto r = c.Coverage({"x", 0.05, 0, 0});
  ASSERT_TRUE(r.ok()) << r.failure().message;
  EXPECT_EQ(r->id, "surf-x");
  EXPECT_EQ(r->json, R"({"ok":true})");
  EXPECT_EQ(calls.load(), 1);
}

TEST_F(InProcess, HandlerErrorsBecomeReplies) {
  host_->OnSelect([](const SelectArgs& a, CallContext&) -> Document {
    SWEEP_THROW_UNLESS(!a.segments.empty() || !a.boxes.empty(), "empty selection for scene '{}'", a.scene);
    return {};
  });
  host_->OnGetDocument([](const GetDocumentArgs& a, CallContext&) -> Document {
    SWEEP_THROW(Status::kNotFound, "no {} '{}'", a.kind, a.id);
  });
  host_->Start();
  ServiceClient c(*client_p_, Co());
  const auto r = c.Select({"sc1", {}, {}, false});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.failure().status, Status::kInvalidArgument);
  EXPECT_NE(r.failure().message.find("sc1"), std::string::npos);
  const auto g = c.GetDocument({"plan", "p0"});
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.failure().status, Status::kNotFound);
  // ... and the host keeps serving.
  EXPECT_FALSE(c.Select({"sc2", {}, {}, false}).ok());
  EXPECT_TRUE(host_->healthy());
}

TEST_F(InProcess, ActionFeedbackAndCancel) {
  host_->OnMission([](const MissionArgs&, CallContext& ctx) -> Document {
    for (int i = 0; i < 1000; ++i) {
      if (ctx.stop.cancel.cancelled()) SWEEP_THROW(Status::kCancelled, "cancelled by the client");
      ProgressUpdate u;
      u.progress = i / 1000.0;
      u.incumbent = 100 - i;
      ctx.Progress(u);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return {"never", "{}"};
  });
  host_->Start();
  ServiceClient c(*client_p_, Co());
  JobOptions o;
  std::atomic<int> seen{0};
  o.feedback = [&](const ProgressUpdate& u) {
    EXPECT_GE(u.progress, 0);
    if (++seen == 3) o.cancel.Cancel();
  };
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = c.Mission(MissionArgs{}, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.failure().status, Status::kCancelled) << r.failure().message;
  EXPECT_GE(seen.load(), 3);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(8));
}

TEST_F(InProcess, NoServerMeansUnavailable) {
  host_.reset();
  ClientOptions co = Co();
  co.timeout_s = 0.3;
  ServiceClient c(*client_p_, co);
  const auto r = c.GetStatus();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.failure().status, Status::kUnavailable);
}

TEST_F(InProcess, AnIdleClientDoesNotStallTheOthers) {
  // Every client's reply reader receives the replies to all clients. An idle client's reader
  // used to fill its KEEP_ALL limit (256) after as many calls of another client; Cyclone's
  // receive thread then waited for room and every reply of the process waited for a resend
  // (issue 17: dds_bench hung in 1 of 4 runs). Here a second client in the same participant sits
  // matched and idle while the first makes 600 calls: none may wait for a resend (1 s here).
  host_->OnStatus([](const CallContext&) { return StatusInfo{}; });
  host_->Start();
  ClientOptions co = Co();
  co.retry_s = 1.0;
  ServiceClient idle(*client_p_, co);
  ASSERT_TRUE(idle.GetStatus(5).ok());
  ServiceClient busy(*client_p_, co);
  double worst = 0;
  for (int k = 0; k < 600; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = busy.GetStatus(10);
    ASSERT_TRUE(r.ok()) << "call " << k << ": " << r.failure().message;
    worst = std::max(worst, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  EXPECT_LT(worst, 0.9) << "a call waited for a resend";
  EXPECT_TRUE(idle.GetStatus(5).ok());  // and the idle one still gets its own reply
}

TEST_F(InProcess, ControlPlaneAnswersWhileEveryWorkerIsBusy) {
  // Two workers, both held by long jobs, a third queued behind them: Status and Cancel are
  // still answered at once (docs/interfaces.md#safety), and a cancel reaches the queued goal.
  std::atomic<int> running{0};
  host_->OnMission([&](const MissionArgs&, CallContext& ctx) -> Document {
    ++running;
    while (!ctx.stop.cancel.cancelled()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    --running;
    SWEEP_THROW(Status::kCancelled, "cancelled");
  });
  host_->OnStatus([](const CallContext&) { return StatusInfo{}; });
  host_->Start();
  ServiceClient c(*client_p_, Co());
  JobOptions o1, o2, o3;
  std::thread j1([&] { (void)c.Mission(MissionArgs{}, o1); });
  std::thread j2([&] { (void)c.Mission(MissionArgs{}, o2); });
  ASSERT_TRUE([&] {
    for (int i = 0; i < 500 && running.load() < 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return running.load() == 2;
  }());
  std::thread j3([&] { (void)c.Mission(MissionArgs{}, o3); });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto t0 = std::chrono::steady_clock::now();
  const auto st = c.GetStatus(5);
  EXPECT_TRUE(st.ok()) << st.failure().message;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  EXPECT_TRUE(host_->healthy());
  const auto t1 = std::chrono::steady_clock::now();
  o3.cancel.Cancel();  // the queued one: known from acceptance, ends as soon as it starts
  o1.cancel.Cancel();
  o2.cancel.Cancel();
  j1.join();
  j2.join();
  j3.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t1, std::chrono::seconds(3));
}

TEST_F(InProcess, ANamespacedHostKeepsItsCancelApart) {
  // sweep-bridge serves under "<robot>/bridge": its Cancel is not sweepd's.
  HostOptions bo;
  bo.robot = "rt1";
  bo.ns = "rt1/bridge";
  ServiceHost bridge(*server_p_, bo);
  std::atomic<bool> bridge_cancelled{false};
  bridge.OnBridgeExecute([&](const BridgeExecuteArgs&, CallContext& ctx) -> Document {
    while (!ctx.stop.cancel.cancelled()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    bridge_cancelled = true;
    SWEEP_THROW(Status::kCancelled, "cancelled");
  });
  bridge.Start();
  host_->Start();  // sweepd's (rt1): serves Cancel too, on rq/rt1/CancelRequest
  ClientOptions co = Co();
  co.ns = "rt1/bridge";
  co.peer = "sweep-bridge";
  ServiceClient c(*client_p_, co);
  JobOptions o;
  std::thread cancel_later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    o.cancel.Cancel();
  });
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = c.BridgeExecute({"exec-1", "{}"}, o);
  cancel_later.join();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.failure().status, Status::kCancelled) << r.failure().message;
  EXPECT_TRUE(bridge_cancelled.load());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
  bridge.Stop();
}

TEST_F(InProcess, HeartbeatBeatsUntilEndAndStopsByItselfAfterACancel) {
  HeartbeatMonitor monitor(*server_p_, "rt1");
  HeartbeatPublisher beats(*client_p_, "rt1");
  // The monitor is polled, as the bridge polls it every tick: the oldest age seen over `s`.
  auto max_age = [&](const std::string& exec, double s) {
    double worst = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(s * 1000));
    while (std::chrono::steady_clock::now() < until) {
      worst = std::max(worst, monitor.Age(exec));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return worst;
  };
  CancelToken cancel;
  beats.Begin("exec-1", cancel, 0.2);
  ASSERT_TRUE([&] {
    for (int i = 0; i < 300; ++i) {
      if (monitor.Age("exec-1") < 0.05) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }());
  EXPECT_EQ(monitor.Age("exec-2"), std::numeric_limits<double>::infinity());  // another execution
  EXPECT_LT(max_age("exec-1", 0.3), 0.1);  // beating at 50 Hz
  // A cancel whose request never arrived: the beats end after the grace, by themselves.
  cancel.Cancel();
  EXPECT_LT(max_age("exec-1", 0.1), 0.1);  // within the grace
  EXPECT_GT(max_age("exec-1", 0.5), 0.2);
  // End() stops them at once; a new Begin beats again.
  beats.Begin("exec-3");
  EXPECT_LT(max_age("exec-3", 0.2), 0.1);
  beats.End();
  EXPECT_GT(max_age("exec-3", 0.3), 0.2);
}

// DDS Security in one process: a keystore from scripts/sweep-keys (openssl), a secured server
// and clients in their enclaves, and the refusals' messages.
class Secured : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(TempDir("security"));
    const std::string cmd = std::string(SWEEP_SOURCE_DIR) + "/scripts/sweep-keys --out " + *dir_ +
                            "/keys --robot rt1 --days 2 >/dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static ParticipantOptions Po(const std::string& enclave, const std::string& keystore = "") {
    ParticipantOptions po;
    po.domain = 140 + static_cast<int>(::getpid() % 10);  // 140..149
    po.config = "file://" SWEEP_SOURCE_DIR "/config/cyclonedds-loopback.xml";
    po.keystore = keystore.empty() ? *dir_ + "/keys" : keystore;
    po.enclave = enclave;
    return po;
  }
  static Failure Refusal(const ParticipantOptions& po) {
    try {
      Participant p(po);
    } catch (const Error& e) {
      return Failure{e.status(), e.what()};
    }
    return Failure{Status::kOk, ""};
  }
  static std::string* dir_;
};
std::string* Secured::dir_ = nullptr;

// One enclave per process: Cyclone 0.10 does not keep several identities apart within one
// process (a second secured participant's topics are checked against the first's grant), so
// the reads, the operator and the daemon are tested across processes (tests/security_test.cc).
TEST_F(Secured, AViewerIsRefusedAtOnce) {
  if (!CurrentEnclave().empty()) GTEST_SKIP() << "needs a process of its own (ctest runs each test alone)";
  Participant viewer(Po("/sweep/viewer"));
  EXPECT_EQ(viewer.enclave(), "/sweep/viewer");
  ClientOptions co;
  co.robot = "rt1";
  co.timeout_s = 10;
  ServiceClient c(viewer, co);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    (void)c.Coverage({"x", 0.05, 0, 0});
    ADD_FAILURE() << "the viewer's Coverage call was not refused";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), Status::kPermissionDenied) << e.what();
    EXPECT_EQ(ExitCode(e.status()), 6);
    EXPECT_NE(std::string(e.what()).find("rq/rt1/CoverageRequest"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/sweep/viewer"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0 * SWEEP_TIME_SCALE);
}

TEST_F(Secured, RefusalsNameTheFileAndTheReason) {
  if (!CurrentEnclave().empty()) GTEST_SKIP() << "needs a process of its own (ctest runs each test alone)";
  const std::string ks = *dir_ + "/keys";
  Failure f = Refusal(Po("/sweep/nobody"));
  EXPECT_EQ(f.status, Status::kInvalidArgument);
  EXPECT_NE(f.message.find("/sweep/nobody"), std::string::npos) << f.message;
  f = Refusal(Po("sweep/operator"));
  EXPECT_NE(f.message.find("absolute name"), std::string::npos) << f.message;
  f = Refusal(Po("/sweep/operator", *dir_ + "/nowhere"));
  EXPECT_NE(f.message.find("is not a directory"), std::string::npos) << f.message;
  f = Refusal(Po("", ks));
  EXPECT_NE(f.message.find("--enclave"), std::string::npos) << f.message;
  // A keystore copy with one file missing, then with a changed grant.
  const std::string bad = *dir_ + "/bad";
  fs::copy(ks, bad, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
  const std::string grant = bad + "/enclaves/sweep/operator/permissions.p7s";
  const std::string text = [&] {
    std::ifstream i(grant);
    return std::string(std::istreambuf_iterator<char>(i), {});
  }();
  fs::remove(grant);
  f = Refusal(Po("/sweep/operator", bad));
  EXPECT_EQ(f.status, Status::kInvalidArgument);
  EXPECT_NE(f.message.find(grant), std::string::npos) << f.message;
  std::string changed = text;
  changed.replace(changed.find("rq/*"), 4, "rq/?");
  std::ofstream(grant) << changed;
  f = Refusal(Po("/sweep/operator", bad));
  EXPECT_EQ(f.status, Status::kInvalidArgument);
  EXPECT_NE(f.message.find("changed after it was signed"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find(grant), std::string::npos) << f.message;
  // The good keystore works, and a second, different enclave in this process is refused.
  Participant op(Po("/sweep/operator"));
  EXPECT_EQ(op.enclave(), "/sweep/operator");
  f = Refusal(Po("/sweep/viewer"));
  EXPECT_EQ(f.status, Status::kInvalidArgument);
  EXPECT_NE(f.message.find("one enclave per process"), std::string::npos) << f.message;
}

// The one-way grants: each enclave reads what it must and may not write it (Cyclone checks a
// reader or writer with its partition; sweep-keys grants the other direction only in a
// partition nobody uses). One enclave per test: ctest runs each test in its own process.
template <typename F>
Status StatusOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.status();
  }
  return Status::kOk;
}

TEST_F(Secured, TheViewerMayNotWriteTheFleetOrServeReplies) {
  if (!CurrentEnclave().empty()) GTEST_SKIP() << "needs a process of its own (ctest runs each test alone)";
  Participant viewer(Po("/sweep/viewer"));
  EXPECT_EQ(StatusOf([&] { FleetMonitor m(viewer); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { StatusPublisher p(viewer, "rt1", "sweepd", 3.0); }), Status::kPermissionDenied);
  // Serving Status means reading requests and writing replies: refused.
  EXPECT_EQ(StatusOf([&] {
              HostOptions ho;
              ho.robot = "rt1";
              ho.workers = 1;
              ServiceHost host(viewer, ho);
              host.OnStatus([](const CallContext&) { return StatusInfo{}; });
              host.Start();
            }),
            Status::kPermissionDenied);
}

TEST_F(Secured, TheBridgeReadsTheEstopAndMayNotWriteIt) {
  if (!CurrentEnclave().empty()) GTEST_SKIP() << "needs a process of its own (ctest runs each test alone)";
  Participant bridge(Po("/sweep/rt1/bridge"));
  EXPECT_EQ(StatusOf([&] { EstopMonitor m(bridge, "rt1"); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { EstopAckPublisher p(bridge, "rt1"); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { HeartbeatMonitor m(bridge, "rt1"); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { JointStatePublisher p(bridge, "rt1"); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { EstopPublisher p(bridge, "rt1"); }), Status::kPermissionDenied);
  EXPECT_EQ(StatusOf([&] { HeartbeatPublisher p(bridge, "rt1"); }), Status::kPermissionDenied);
  EXPECT_EQ(StatusOf([&] { JointStateMonitor m(bridge, "rt2"); }), Status::kPermissionDenied);
}

TEST_F(Secured, TheDaemonReadsJointStatesAndNeverTouchesTheEstop) {
  if (!CurrentEnclave().empty()) GTEST_SKIP() << "needs a process of its own (ctest runs each test alone)";
  Participant d(Po("/sweep/rt1/sweepd"));
  EXPECT_EQ(StatusOf([&] { JointStateMonitor m(d, "rt1"); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { HeartbeatPublisher p(d, "rt1"); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { StatusPublisher p(d, "rt1", "sweepd", 3.0); }), Status::kOk);
  EXPECT_EQ(StatusOf([&] { JointStatePublisher p(d, "rt1"); }), Status::kPermissionDenied);
  EXPECT_EQ(StatusOf([&] { EstopPublisher p(d, "rt1"); }), Status::kPermissionDenied);
  EXPECT_EQ(StatusOf([&] { EstopMonitor m(d, "rt1"); }), Status::kPermissionDenied);
  EXPECT_EQ(StatusOf([&] { StatusPublisher p(d, "rt2", "sweepd", 3.0); }), Status::kPermissionDenied);
}
