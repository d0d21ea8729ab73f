// DDS transport figures against the real sweepd on loopback, beside ddsperf measured in the
// same run and the goals of docs/design.md#figures:
//   small request round trip (Status), 1 client and 16 concurrent clients: median, p99, lost;
//   30 MB chunked scan upload: our large-message profile vs. a profile with Cyclone's default
//   message sizes (the anchor of docs/design.md#figures: Cyclone's default configuration, 2.5 s).
// Usage: dds_bench [OUT.json]   (sweepd is taken from this binary's directory)
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <thread>

#include "../tests/daemon_harness.h"
#include "sweep/client/client.h"

using namespace sweep;
using Clock = std::chrono::steady_clock;

namespace {

std::string g_bin_dir;

struct Lat {
  double median_us = 0, p99_us = 0;
  int lost = 0, total = 0;
};

Lat Summarise(std::vector<double> v, int lost) {
  Lat l;
  l.lost = lost;
  l.total = static_cast<int>(v.size()) + lost;
  if (v.empty()) return l;
  std::sort(v.begin(), v.end());
  l.median_us = v[v.size() / 2];
  l.p99_us = v[std::min(v.size() - 1, v.size() * 99 / 100)];
  return l;
}

std::string g_keystore;  // set for the secured stage: every client runs as /sweep/operator

client::Options Opts(int domain, const std::string& uri) {
  client::Options o;
  o.domain = domain;
  o.robot = "bench";
  o.timeout_s = 10;
  o.dds_config = uri;
  if (!g_keystore.empty()) {
    o.keystore = g_keystore;
    o.enclave = "/sweep/operator";
  }
  return o;
}

Lat RoundTrips(int domain, const std::string& uri, int clients, int per_client) {
  std::vector<std::unique_ptr<client::Client>> cs;
  for (int i = 0; i < clients; ++i) {
    cs.push_back(std::make_unique<client::Client>(Opts(domain, uri)));
    for (int w = 0; w < 3; ++w) (void)cs.back()->Status();  // match + warm up
  }
  std::vector<std::vector<double>> lat(clients);
  std::atomic<int> lost{0};
  std::vector<std::thread> ts;
  for (int i = 0; i < clients; ++i) {
    ts.emplace_back([&, i] {
      for (int k = 0; k < per_client; ++k) {
        const auto t0 = Clock::now();
        const auto r = cs[i]->Status();
        const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
        if (r.ok()) lat[i].push_back(us); else ++lost;
      }
    });
  }
  for (auto& t : ts) t.join();
  std::vector<double> all;
  for (auto& v : lat) all.insert(all.end(), v.begin(), v.end());
  return Summarise(all, lost.load());
}

double UploadSeconds(int domain, const std::string& uri, const std::string& file) {
  client::Client c(Opts(domain, uri));
  (void)c.Status();
  double best = 1e9;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = Clock::now();
    const auto r = c.UploadScan("cloud", file);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    if (!r.ok()) {
      std::cerr << "upload failed: " << r.failure().message << "\n";
      return -1;
    }
    best = std::min(best, s);
  }
  return best;
}

/// ddsperf ping/pong for `seconds` on `domain`: the last reported median and p99 round trip.
std::pair<double, double> DdsPerf(int domain, const std::string& uri, int seconds) {
  const std::string env = "CYCLONEDDS_URI=" + uri;
  const std::string pong = fmt::format("{} timeout {} ddsperf -i {} pong >/dev/null 2>&1 &", env,
                                       seconds + 3, domain);
  if (std::system(pong.c_str()) != 0) return {-1, -1};
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::string out;
  const std::string ping = fmt::format("{} timeout {} ddsperf -i {} -D {} ping 2>&1", env, seconds + 2, domain, seconds);
  if (testing::RunCommand(ping, &out) < 0) return {-1, -1};
  std::regex re(R"(50% ([0-9.]+)us 90% [0-9.]+us 99% ([0-9.]+)us)");
  std::pair<double, double> last{-1, -1};
  for (std::sregex_iterator it(out.begin(), out.end(), re), end; it != end; ++it)
    last = {std::stod((*it)[1]), std::stod((*it)[2])};
  return last;
}

}  // namespace

int main(int argc, char** argv) {
  g_bin_dir = std::filesystem::absolute(argv[0]).parent_path().string();
  const std::string ours = testing::LoopbackUri();
  // The anchor profile: loopback only as well, but Cyclone's default message and buffer sizes.
  const std::string dflt =
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>100</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
      "</Discovery></Domain></CycloneDDS>";
  const int dom = 200 + static_cast<int>(::getpid() % 20);
  const auto dir = testing::TempDir("dds_bench");

  auto start = [&](testing::Process& p, int domain, const std::string& uri, const std::string& store) {
    std::vector<std::string> args = {"--domain", std::to_string(domain), "--robot", "bench", "--store", store,
                                     "--log-level", "warn"};
    if (!g_keystore.empty()) {
      args.insert(args.end(), {"--keystore", g_keystore, "--enclave", "/sweep/bench/sweepd"});
    }
    p.Start(g_bin_dir + "/sweepd", args, {"CYCLONEDDS_URI=" + uri});
    client::Client c(Opts(domain, uri));
    for (int i = 0; i < 50 && !c.Status().ok(); ++i) {}
  };

  std::cerr << "dds_bench: round trips (1 client x 3000, 16 clients x 200) ...\n";
  testing::Process d1;
  start(d1, dom, ours, dir + "/s1");
  const Lat one = RoundTrips(dom, ours, 1, 3000);
  const Lat sixteen = RoundTrips(dom, ours, 16, 200);

  std::cerr << "dds_bench: 30 MB upload (best of 3) ...\n";
  const std::string file = dir + "/scan.pcd";
  {
    std::mt19937 rng(7);
    std::vector<char> b(30u << 20);
    for (auto& c : b) c = static_cast<char>(rng());
    std::ofstream(file, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
  }
  const double up_ours = UploadSeconds(dom, ours, file);
  d1.Signal(SIGTERM);
  testing::Process d2;
  start(d2, dom + 1, dflt, dir + "/s2");
  const double up_default = UploadSeconds(dom + 1, dflt, file);
  d2.Signal(SIGTERM);

  // The same round trips and upload under DDS Security (authenticated, access-controlled,
  // RTPS signed, data and metadata encrypted: the governance of scripts/sweep-keys).
  std::cerr << "dds_bench: secured (1 client x 3000, 30 MB upload best of 3) ...\n";
  Lat sec_one{};
  double up_sec = -1;
  if (testing::RunCommand(std::string(SWEEP_SOURCE_DIR) + "/scripts/sweep-keys --out " + dir +
                          "/keys --robot bench >/dev/null 2>&1") == 0) {
    g_keystore = dir + "/keys";
    testing::Process d3;
    start(d3, dom + 3, ours, dir + "/s3");
    sec_one = RoundTrips(dom + 3, ours, 1, 3000);
    up_sec = UploadSeconds(dom + 3, ours, file);
    d3.Signal(SIGTERM);
    g_keystore.clear();
  } else {
    std::cerr << "dds_bench: scripts/sweep-keys failed: no secured figures\n";
  }

  std::cerr << "dds_bench: ddsperf ping/pong (3 s) ...\n";
  const auto [perf_med, perf_p99] = DdsPerf(dom + 2, ours, 3);

  std::cout << "\nDDS transport on loopback (sweepd as a separate process)\n";
  std::cout << fmt::format("{:<34} {:>12} {:>12} {:>8}   {}\n", "what", "median", "p99", "lost", "anchor / goal");
  std::cout << fmt::format("{:<34} {:>9.1f} us {:>9.1f} us {:>8}   ddsperf ping {:.1f} / {:.1f} us; goal <= 100 us / 1 ms\n",
                           "Status round trip, 1 client", one.median_us, one.p99_us,
                           fmt::format("{}/{}", one.lost, one.total), perf_med, perf_p99);
  std::cout << fmt::format("{:<34} {:>9.1f} us {:>9.1f} us {:>8}   rclcpp services 0.2-1 ms; none lost\n",
                           "Status round trip, 16 clients", sixteen.median_us, sixteen.p99_us,
                           fmt::format("{}/{}", sixteen.lost, sixteen.total));
  std::cout << fmt::format("{:<34} {:>10.3f} s {:>12} {:>8}   default-size profile here {:.3f} s (docs/design.md 2.5 s); goal <= 0.2 s\n",
                           "30 MB upload, our profile", up_ours, "", "", up_default);
  std::cout << fmt::format("{:<34} {:>9.1f} us {:>9.1f} us {:>8}   plain, same run: {:.1f} / {:.1f} us\n",
                           "Status round trip, 1 client, secured", sec_one.median_us, sec_one.p99_us,
                           fmt::format("{}/{}", sec_one.lost, sec_one.total), one.median_us, one.p99_us);
  std::cout << fmt::format("{:<34} {:>10.3f} s {:>12} {:>8}   plain, same run: {:.3f} s\n",
                           "30 MB upload, secured", up_sec, "", "", up_ours);
  nlohmann::json j = {{"secured", {{"rtt_1_client_us", {{"median", sec_one.median_us}, {"p99", sec_one.p99_us},
                                                         {"lost", sec_one.lost}}},
                                   {"upload_30mb_s", up_sec}}},{"rtt_1_client_us", {{"median", one.median_us}, {"p99", one.p99_us}, {"lost", one.lost}}},
                      {"rtt_16_clients_us", {{"median", sixteen.median_us}, {"p99", sixteen.p99_us}, {"lost", sixteen.lost}}},
                      {"ddsperf_ping_us", {{"median", perf_med}, {"p99", perf_p99}}},
                      {"upload_30mb_s", {{"ours", up_ours}, {"default_profile", up_default}}}};
  if (argc > 1) std::ofstream(argv[1]) << j.dump(2) << "\n";
  std::filesystem::remove_all(dir);
  return 0;
}
