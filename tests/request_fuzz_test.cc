// Random field values in every request, through the real sweepd over DDS (the hardening issue's
// IDL-to-domain item): the typed samples are well-formed CDR (Cyclone's side), but every field
// holds what a broken or hostile client could send: ids that exist and ids that do not, '..',
// control bytes and invalid UTF-8, NaN, infinities, negative and absurd numbers, long and empty
// sequences, mutated option JSON. Every request must get a reply that is a result or an error
// that names the bad value (never an internal error), sweepd keeps serving, and what was stored
// before is still there, byte for byte. The seed and every request are written to
// request_fuzz.log in the test's directory for replay (SWEEP_REQUEST_FUZZ_SEED).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <random>

#include <nlohmann/json.hpp>

#include "daemon_harness.h"
#include "sweep/client/client.h"
#include "sweep/transport/client.h"

namespace sweep::testing {
namespace {

using nlohmann::json;

class Gen {
 public:
  explicit Gen(std::uint64_t seed) : rng_(seed) {}
  int Int(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool Coin(double p = 0.5) { return std::bernoulli_distribution(p)(rng_); }
  template <typename T>
  const T& Pick(const std::vector<T>& v) { return v[static_cast<std::size_t>(Int(0, static_cast<int>(v.size()) - 1))]; }

  /// Each request is either wild (every field random) or tame (real ids and sane numbers, with
  /// one field in four wild), so that requests also get past the first check into the work.
  void NewRequest() { wild_ = Coin(0.4); }
  bool Wild() { return wild_ || Coin(0.25); }

  double Number(double typical) {
    if (!Wild()) return typical * std::uniform_real_distribution<double>(0.5, 2.0)(rng_);
    const double inf = std::numeric_limits<double>::infinity();
    switch (Int(0, 11)) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return inf;
      case 2: return -inf;
      case 3: return 0.0;
      case 4: return -typical;
      case 5: return 1e300;
      case 6: return 1e-300;
      case 7: return std::numeric_limits<double>::denorm_min();
      case 8: return typical * std::pow(10.0, Int(-6, 6));
      default: return typical * std::uniform_real_distribution<double>(0.2, 3.0)(rng_);
    }
  }

  /// Bytes of every kind, at most `max` of them.
  std::string Junk(int max) {
    std::string s;
    const int n = Int(0, max);
    for (int i = 0; i < n; ++i) {
      switch (Int(0, 5)) {
        case 0: s += static_cast<char>(Int(1, 31)); break;      // control bytes
        case 1: s += static_cast<char>(Int(128, 255)); break;   // invalid UTF-8 on its own
        case 2: s += "../"; break;
        case 3: s += Pick<std::string>({"\"", "\\", "{", "%s", "%n", "{}", "'", "\xc3\xa9"}); break;
        default: s += static_cast<char>(Int('a', 'z'));
      }
    }
    if (s.size() > static_cast<std::size_t>(max)) s.resize(static_cast<std::size_t>(max));
    return s;
  }

  /// An id: a real one, a near miss, or junk (ids travel in 64-character bounded fields).
  std::string Id(const std::string& right, const std::vector<std::string>& real) {
    if (!Wild()) return right;
    switch (Int(0, 5)) {
      case 0: return right;
      case 1: return Pick(real);
      case 2: return Pick(real).substr(0, static_cast<std::size_t>(Int(0, 8)));
      case 3: return "/etc/passwd";
      default: return Junk(64);
    }
  }

  /// A JSON document mutated: bytes replaced, cut, or values swapped for extremes.
  std::string Mutate(const std::string& doc) {
    std::string s = doc;
    if (!Wild()) return s;
    switch (Int(0, 4)) {
      case 0:
        if (!s.empty()) s.resize(static_cast<std::size_t>(Int(0, static_cast<int>(s.size()))));
        return s;
      case 1:
        for (int i = 0; i < 4 && !s.empty(); ++i)
          s[static_cast<std::size_t>(Int(0, static_cast<int>(s.size()) - 1))] = static_cast<char>(Int(0, 255));
        return s;
      case 2: {
        const auto at = s.find_first_of("0123456789");
        if (at != std::string::npos) s.replace(at, 1, Pick<std::string>({"1e999", "-1e999", "NaN", "-0", "1e308"}));
        return s;
      }
      case 3: return Junk(200);
      default: return s;
    }
  }

  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64 rng_;
  bool wild_ = true;
};

std::string Printable(const std::string& s) {
  std::string o;
  for (unsigned char c : s) {
    if (c >= 32 && c < 127 && c != '\\') {
      o += static_cast<char>(c);
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      o += b;
    }
  }
  return o.size() > 160 ? o.substr(0, 160) + "..." : o;
}

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

class RequestFuzzTest : public ::testing::Test {
 protected:
  void SetUp() override {
    UseLoopback();
    dir_ = TempDir("request_fuzz");
    domain_ = lock_.domain();  // 210..229, locked: apart from every other test running now
    ASSERT_GE(domain_, 0) << "no free test domain";
    daemon_.Start(Bin("sweepd"), {"--domain", std::to_string(domain_), "--store", dir_ + "/store"}, {},
                  dir_ + "/sweepd.log");
  }
  void TearDown() override { daemon_.Signal(SIGTERM); }
  int Ctl(const std::string& args, json* out) {
    std::string text;
    const int rc = RunCommand(Bin("sweepctl") + " --domain " + std::to_string(domain_) + " --timeout 120 --json " +
                                  args + " 2>>" + dir_ + "/ctl.err",
                              &text);
    if (rc == 0 && out) *out = json::parse(text);
    return rc;
  }
  std::string dir_;
  DomainLock lock_;
  int domain_ = 0;
  Process daemon_;
};

TEST_F(RequestFuzzTest, RandomFieldValuesInEveryRequestGetAResultOrAClearErrorAndNothingIsLost) {
  // What the requests may refer to: a scan, its scene, a surface, a coverage path, a plan.
  ASSERT_EQ(RunCommand(Bin("sweep-plan") + " synth-scene --out " + dir_ + "/scan > /dev/null"), 0);
  json scene, sel, path, plan;
  ASSERT_EQ(Ctl("scan upload --rgbd " + dir_ + "/scan", &scene), 0);
  const std::string scene_id = scene["scene"];
  int small = -1;  // the smallest plane segment: quick to plan
  double small_area = 1e9;
  for (const auto& s : scene["segments"])
    if (s["kind"] == "plane" && s["area"].get<double>() < small_area && s["area"].get<double>() > 0.05) {
      small = s["id"];
      small_area = s["area"];
    }
  ASSERT_GE(small, 0) << scene.dump().substr(0, 400);
  ASSERT_EQ(Ctl("select --scene " + scene_id + " --segment " + std::to_string(small), &sel), 0);
  const std::string surface = sel["surfaces"][0]["surface"];
  ASSERT_EQ(Ctl("coverage --surface " + surface + " --width 0.1", &path), 0);
  ASSERT_EQ(Ctl("mission --surfaces " + surface + " --start 0 0 1", &plan), 0);
  const std::string plan_id = plan["plan"];
  json traj;  // also builds the daemon's reachability map, once
  ASSERT_EQ(Ctl("trajectory --plan " + plan_id, &traj), 0);

  client::Options co;
  co.domain = domain_;
  co.timeout_s = 30;
  client::Client c(co);
  auto status = c.Status();
  ASSERT_TRUE(status.ok()) << status.message();
  const std::string scan_id = scene.value("scan", "");
  ASSERT_FALSE(scan_id.empty()) << scene.dump().substr(0, 300);
  const std::vector<std::string> real = {scan_id, scene_id, surface, plan_id};
  const std::vector<std::string> kinds = {"scan", "scene", "surface", "plan", "surface_points", "trajectory",
                                          "execution", "path", "nonsense", ""};
  auto doc_of = [&](const std::string& kind, const std::string& id) {
    auto r = c.raw().GetDocument({kind, id});
    return r.ok() ? r->json : std::string("missing: ") + r.message();
  };
  const std::string before_scene = doc_of("scene", scene_id), before_surface = doc_of("surface", surface),
                    before_plan = doc_of("plan", plan_id);
  ASSERT_EQ(before_scene.rfind("missing", 0), std::string::npos) << before_scene;
  ASSERT_EQ(before_plan.rfind("missing", 0), std::string::npos) << before_plan;

  // A fixed seed by default (CI must not depend on luck); SWEEP_REQUEST_FUZZ_SEED=N for another
  // run, or =random for a fresh one each time.
  std::uint64_t seed = 20261222;
  if (const char* e = std::getenv("SWEEP_REQUEST_FUZZ_SEED"); e && *e)
    seed = std::string(e) == "random" ? std::random_device{}() : std::strtoull(e, nullptr, 10);
  Gen g(seed);
  std::ofstream log(dir_ + "/request_fuzz.log");
  log << "seed " << seed << "\n";
  std::printf("random requests: seed %llu (log %s/request_fuzz.log)\n", static_cast<unsigned long long>(seed),
              dir_.c_str());
  const std::string options = R"({"voxel_size_m": 0.01, "plane_distance_m": 0.02, "max_planes": 6, "normal_radius_m": 0.05, "seed": 3})";
  const std::string instance = R"({"format": "sweep.mission.v1", "start": [0, 0, 1], "sensor_width": 0.05,
    "surfaces": [{"id": "a", "polygon": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]}]})";
  std::map<std::string, std::map<std::string, int>> outcomes;  // service -> status name -> count
  constexpr int kRequests = 240;
  for (int i = 0; i < kRequests; ++i) {
    const int which = g.Int(0, 6);
    g.NewRequest();
    transport::JobOptions jo;
    jo.timeout_s = which == 0 || which == 3 || which == 4 ? 90 : 20;  // the long jobs: a scan, a mission, a trajectory
    Expected<transport::Document> r(Status::kInternal, "not sent");
    std::string service, what;
    if (which == 0) {
      service = "ProcessScan";
      transport::ProcessScanArgs a{g.Id(scan_id, real), g.Coin() ? g.Mutate(options) : g.Junk(40)};
      what = Printable(a.scan) + " " + Printable(a.options_json);
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().ProcessScan(a, jo);
    } else if (which == 1) {
      service = "Select";
      transport::SelectArgs a;
      a.scene = g.Id(scene_id, real);
      const int n = g.Coin(0.1) ? g.Int(0, 5000) : g.Int(0, 4);
      for (int k = 0; k < n; ++k) a.segments.push_back(g.Coin(0.7) ? g.Int(-3, 40) : g.Int(INT32_MIN, INT32_MAX));
      for (int k = g.Int(0, 2); k > 0; --k) {
        transport::SelectBox b;
        b.center = {g.Number(1), g.Number(1), g.Number(1)};
        b.half_extents = {g.Number(0.5), g.Number(0.5), g.Number(0.5)};
        b.rpy = {g.Number(1), g.Number(1), g.Number(1)};
        a.boxes.push_back(b);
      }
      a.merge = g.Coin();
      what = Printable(a.scene) + " segments " + std::to_string(a.segments.size()) + " boxes " +
             std::to_string(a.boxes.size());
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().Select(a, jo);
    } else if (which == 2) {
      service = "Coverage";
      transport::CoverageArgs a{g.Id(surface, real), g.Number(0.1), g.Coin() ? g.Number(0.2) : 0.0,
                                g.Coin() ? g.Number(0.05) : 0.0};
      what = Printable(a.surface) + " width " + Num(a.width) + " overlap " + Num(a.overlap) + " standoff " + Num(a.standoff);
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().Coverage(a, jo);
    } else if (which == 3) {
      service = "Mission";
      transport::MissionArgs a;
      if (g.Coin(0.3)) {
        a.instance_json = g.Mutate(instance);
      } else {
        for (int k = g.Int(0, 3); k > 0; --k) a.surfaces.push_back(g.Id(surface, real));
      }
      a.has_start = g.Coin();
      a.start = {g.Number(1), g.Number(1), g.Number(1)};
      a.solver = g.Wild() ? g.Pick<std::string>({"exact", "paper-milp", "", "heuristic", g.Junk(20)}) : "exact";
      a.objective = g.Wild() ? g.Junk(20) : g.Pick<std::string>({"", "transit", "total"});
      a.sensor_width = g.Number(0.1);
      a.time_limit_s = g.Coin() ? g.Number(2) : 2.0;
      a.seed = g.rng()();
      what = "surfaces " + std::to_string(a.surfaces.size()) + " instance " + Printable(a.instance_json) +
             " solver " + Printable(a.solver) + " objective " + Printable(a.objective) + " width " +
             Num(a.sensor_width) + " limit " + Num(a.time_limit_s);
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().Mission(a, jo);
    } else if (which == 4) {
      service = "Trajectory";
      transport::TrajectoryArgs a{g.Id(plan_id, real), g.Wild() ? g.Junk(12) : g.Pick<std::string>({"onestep", "trajopt", ""}),
                                  g.Coin() ? g.Number(0.1) : 0.0};
      what = Printable(a.plan) + " mode " + Printable(a.mode) + " dt " + Num(a.dt);
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().Trajectory(a, jo);
    } else if (which == 5) {
      service = "GetDocument";
      const int k = g.Int(0, 3);
      const std::string kind = g.Wild() ? (g.Coin(0.8) ? g.Pick(kinds) : g.Junk(20)) : kinds[static_cast<std::size_t>(k)];
      transport::GetDocumentArgs a{kind, g.Id(real[static_cast<std::size_t>(k)], real)};
      what = Printable(a.kind) + " " + Printable(a.id);
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().GetDocument(a, jo);
    } else {
      service = "Store";
      // No gc: the operator's collection is tested on its own; here, reads and (un)pinning.
      transport::StoreArgs a{g.Pick<std::string>({"usage", "pin", "unpin", "gc-dry-run", g.Junk(10)}),
                             g.Coin(0.8) ? g.Pick(kinds) : g.Junk(20), g.Id(g.Pick(real), real)};
      what = Printable(a.op) + " " + Printable(a.kind) + " " + Printable(a.id);
      log << i << " " << service << " " << what << std::endl;
      r = c.raw().Store(a, jo);
    }
    const std::string outcome = r.ok() ? "ok" : std::string(ToString(r.status()));
    log << "  -> " << outcome << (r.ok() ? "" : ": " + Printable(r.message())) << std::endl;
    ++outcomes[service][outcome];
    if (!r.ok()) {
      EXPECT_NE(r.status(), Status::kInternal) << "request " << i << " " << service << " " << what << ": "
                                               << r.message();
      EXPECT_NE(r.status(), Status::kDeadlineExceeded)
          << "request " << i << " " << service << " " << what << " got no answer in " << jo.timeout_s << " s";
      EXPECT_NE(r.status(), Status::kUnavailable) << "request " << i << ": sweepd gone? " << r.message();
      EXPECT_FALSE(r.message().empty()) << "request " << i << " " << service;
    }
    if (HasFailure()) break;
  }
  for (const auto& [service, counts] : outcomes) {
    std::string line;
    for (const auto& [name, n] : counts) line += " " + name + " " + std::to_string(n);
    std::printf("  %-12s%s\n", service.c_str(), line.c_str());
  }
  // Still serving, and what was stored before is unchanged.
  status = c.Status();
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(doc_of("scene", scene_id), before_scene);
  EXPECT_EQ(doc_of("surface", surface), before_surface);
  EXPECT_EQ(doc_of("plan", plan_id), before_plan);
  json usage;
  ASSERT_EQ(Ctl("store", &usage), 0);
  EXPECT_EQ(usage.value("integrity", ""), "ok") << usage.dump();
  EXPECT_EQ(daemon_.Signal(SIGTERM), 0);
}

}  // namespace
}  // namespace sweep::testing
