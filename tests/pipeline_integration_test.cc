// The mission pipeline through the real sweepd over DDS, driven by the real sweepctl:
// synth scene -> scan upload -> select -> coverage -> mission -> trajectory, with the stored
// items surviving a restart, sweepctl printing what sweep-plan prints, and bad requests
// answered with errors while the daemon keeps serving.
#include <gtest/gtest.h>

#include <fstream>
#include <thread>
#include <nlohmann/json.hpp>

#include "daemon_harness.h"

namespace sweep::testing {
namespace {

using nlohmann::json;

class PipelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    UseLoopback();
    dir_ = TempDir("pipeline");
    domain_ = lock_.domain();  // 150..209, locked: plain and secured runs never share a domain
    ASSERT_GE(domain_, 0) << "no free test domain";
    // SWEEP_IT_SECURE=1: the same pipeline under DDS Security (a keystore of its own, each
    // process in its enclave: sweepd, the bridge, sweepctl as the operator).
    const char* sec = std::getenv("SWEEP_IT_SECURE");
    if (sec && std::string(sec) == "1") {
      keys_ = dir_ + "/keys";
      const int rc = RunCommand(std::string(SWEEP_SOURCE_DIR) + "/scripts/sweep-keys --out " + keys_ +
                                " --robot robot1 >/dev/null 2>&1");
      ASSERT_EQ(rc, 0) << "sweep-keys failed";
    }
    Start();
  }
  /// The flags that put a process into `enclave` when the test runs secured.
  std::vector<std::string> Enclave(const std::string& enclave) const {
    if (keys_.empty()) return {};
    return {"--keystore", keys_, "--enclave", enclave};
  }
  std::string CtlFlags() const {
    return keys_.empty() ? std::string() : " --keystore " + keys_ + " --enclave /sweep/operator";
  }
  static std::vector<std::string> Cat(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  }
  void TearDown() override { daemon_.Signal(SIGTERM); }
  void Start() {
    daemon_.Start(Bin("sweepd"),
                  Cat({"--domain", std::to_string(domain_), "--store", dir_ + "/store"}, Enclave("/sweep/robot1/sweepd")),
                  {}, dir_ + "/sweepd.log");
  }
  /// Runs sweepctl --json ARGS; returns the exit code, `out` the parsed JSON when rc == 0.
  int Ctl(const std::string& args, json* out, std::string* err = nullptr, int timeout_s = 60) {
    std::string text;
    const int rc = RunCommand(fmt("{}{} --domain {} --timeout {} --json {} 2>{}/ctl.err", Bin("sweepctl"),
                                  CtlFlags(), domain_, timeout_s, args, dir_), &text);
    if (err) *err = ReadAll(dir_ + "/ctl.err");
    if (rc == 0 && out) *out = json::parse(text);
    return rc;
  }
  static std::string ReadAll(const std::string& p) {
    std::ifstream i(p);
    return std::string(std::istreambuf_iterator<char>(i), {});
  }
  template <typename... A>
  static std::string fmt(const char* f, A&&... a) {
    std::string s = f;
    (Replace(s, a), ...);
    return s;
  }
  template <typename T>
  static void Replace(std::string& s, const T& v) {
    const auto at = s.find("{}");
    std::ostringstream o;
    o << v;
    s.replace(at, 2, o.str());
  }
  std::string dir_, keys_;
  DomainLock lock_{150, 209};
  int domain_ = 0;
  Process daemon_;
};

TEST_F(PipelineTest, ScanToTrajectoryThroughTheDaemon) {
  ASSERT_EQ(RunCommand(Bin("sweep-plan") + " synth-scene --out " + dir_ + "/scan > /dev/null"), 0);
  json scene, sel, path, plan, traj;
  std::string err;
  ASSERT_EQ(Ctl("scan upload --rgbd " + dir_ + "/scan", &scene, &err), 0) << err;
  EXPECT_EQ(scene["format"], "sweep.scene.v1");
  const std::string scene_id = scene["scene"];
  if (!keys_.empty()) {  // secured: a participant without the keystore does not see the daemon
    EXPECT_EQ(RunCommand(Bin("sweepctl") + " --domain " + std::to_string(domain_) + " --timeout 1 status 2>/dev/null"), 5);
  }
  // A wall panel (the second largest plane piece; the largest is the floor), a pipe (the
  // second largest object) and the domed tank (the largest object).
  std::vector<int> objects, planes;
  for (const auto& s : scene["segments"])
    (s["kind"] == "object" ? objects : planes).push_back(s["id"]);
  ASSERT_GE(objects.size(), 2u) << scene.dump();
  ASSERT_GE(planes.size(), 2u) << scene.dump();

  ASSERT_EQ(Ctl(fmt("select --scene {} --segment {} --segment {} --segment {}", scene_id, planes[1], objects[1],
                    objects[0]),
                &sel, &err),
            0)
      << err;
  ASSERT_EQ(sel["surfaces"].size(), 3u);
  const std::string s0 = sel["surfaces"][0]["surface"], s1 = sel["surfaces"][1]["surface"],
                    tank = sel["surfaces"][2]["surface"];

  ASSERT_EQ(Ctl("coverage --surface " + s0 + " --width 0.05", &path, &err), 0) << err;
  EXPECT_EQ(path["format"], "sweep.path.v1");
  EXPECT_EQ(path["surface"], s0);
  EXPECT_GT(path["coverage"].get<double>(), 0.9);
  EXPECT_FALSE(path["waypoints"].empty());
  // A stored selection is judged on its points (docs/formats.md#path).
  ASSERT_TRUE(path.contains("model_fraction")) << path.dump().substr(0, 300);
  EXPECT_GT(path["model_fraction"].get<double>(), 0.9);
  EXPECT_EQ(path["input_points"], sel["surfaces"][0]["points"]);

  // The tank: planned and judged on its points; offline (sweep-plan select + coverage on the
  // saved scene) gives the same document's figures.
  json tank_path;
  ASSERT_EQ(Ctl("coverage --surface " + tank + " --width 0.05", &tank_path, &err), 0) << err;
  EXPECT_GT(tank_path["coverage"].get<double>(), 0.9) << tank_path.dump().substr(0, 400);
  EXPECT_GT(tank_path["model_fraction"].get<double>(), 0.9);
  ASSERT_EQ(RunCommand(Bin("sweep-plan") + " reconstruct --rgbd " + dir_ + "/scan --save-scene " + dir_ +
                       "/scene.bin > /dev/null 2>&1"),
            0);
  ASSERT_EQ(RunCommand(fmt("{} select --scene {}/scene.bin --segment {} --out-prefix {}/off- > /dev/null",
                           Bin("sweep-plan"), dir_, objects[0], dir_)),
            0);
  std::string offline_text;
  ASSERT_EQ(RunCommand(fmt("{} coverage {}/off-segment-{}.ply --width 0.05 2>/dev/null", Bin("sweep-plan"), dir_,
                           objects[0]),
                       &offline_text),
            0);
  const json offline = json::parse(offline_text);
  EXPECT_EQ(offline["input_points"], tank_path["input_points"]);
  EXPECT_NEAR(offline["coverage"].get<double>(), tank_path["coverage"].get<double>(), 1e-9);
  EXPECT_NEAR(offline["model_fraction"].get<double>(), tank_path["model_fraction"].get<double>(), 1e-9);
  EXPECT_NEAR(offline["length"].get<double>(), tank_path["length"].get<double>(), 1e-6);
  EXPECT_EQ(offline["waypoints"].size(), tank_path["waypoints"].size());

  ASSERT_EQ(Ctl("mission --surfaces " + s0 + " " + s1 + " " + tank + " --start 0 0 1", &plan, &err), 0) << err;
  EXPECT_EQ(plan["format"], "sweep.mission_result.v1");
  EXPECT_EQ(plan["status"], "optimal");
  EXPECT_EQ(plan["sequence"].size(), 3u);
  const std::string plan_id = plan["plan"];

  json plans;
  ASSERT_EQ(Ctl("plans", &plans), 0);
  ASSERT_EQ(plans.size(), 1u);
  EXPECT_EQ(plans[0]["plan"], plan_id);

  ASSERT_EQ(Ctl("trajectory --plan " + plan_id, &traj, &err), 0) << err;
  EXPECT_EQ(traj["format"], "sweep.trajectory.v1");
  EXPECT_FALSE(traj["points"].empty());
  double t_prev = -1;
  for (const auto& p : traj["points"]) {
    EXPECT_GT(p["t"].get<double>(), t_prev);
    t_prev = p["t"];
    // Planned against the stored scan's cloud (docs/formats.md#obstacle-scene): never inside it.
    ASSERT_TRUE(p.contains("clearance")) << p.dump();
    EXPECT_GE(p["clearance"].get<double>(), 0.0) << p.dump();
  }
  // Every transfer is collision-free, or there is none: the robot holds where it is.
  ASSERT_TRUE(traj.contains("transits"));
  int solved = 0;
  for (const auto& t : traj["transits"]) {
    if (t["solved"].get<bool>()) {
      ++solved;
      continue;
    }
    const std::size_t k = t["point"].get<std::size_t>();
    ASSERT_GT(k, 0u);
    EXPECT_EQ(traj["points"][k]["q"], traj["points"][k - 1]["q"]) << t.dump();
    EXPECT_FALSE(traj["points"][k]["reached"].get<bool>());
  }
  EXPECT_GT(solved, 0);

  // Everything acknowledged is still there after a hard kill.
  daemon_.Kill();
  Start();
  json shown;
  ASSERT_EQ(Ctl("plans show " + plan_id, &shown, &err), 0) << err;
  EXPECT_EQ(shown["cost"], plan["cost"]);
  ASSERT_EQ(Ctl("coverage --surface " + s1, &path, &err), 0) << err;
}

TEST_F(PipelineTest, EveryTumSegmentIsPlannedThroughTheDaemon) {
  // Real sensor data (TUM RGB-D fr1_rpy, tests/data): every segment of at least 0.05 m^2
  // is selected, covered (exit 0, judged on its points) and planned into one mission with the
  // paths' lengths in the objective.
  const std::string tum = std::string(SWEEP_TEST_DATA) + "/tum_fr1_rpy";
  ASSERT_TRUE(std::ifstream(tum + "/associations_subset.txt")) << "test data missing: " << tum;
  json scene, sel, plan;
  std::string err;
  ASSERT_EQ(Ctl("scan upload --tum " + tum, &scene, &err, 300), 0) << err;
  std::string segs;
  int n = 0;
  for (const auto& s : scene["segments"]) {
    if (s["area"].get<double>() < 0.05) continue;
    segs += " --segment " + std::to_string(s["id"].get<int>());
    ++n;
  }
  ASSERT_GE(n, 10) << scene.dump().substr(0, 500);
  ASSERT_EQ(Ctl("select --scene " + scene["scene"].get<std::string>() + segs, &sel, &err, 300), 0) << err;
  ASSERT_EQ(static_cast<int>(sel["surfaces"].size()), n);
  std::string ids;
  for (const auto& s : sel["surfaces"]) {
    const std::string id = s["surface"];
    ids += " " + id;
    json path;
    ASSERT_EQ(Ctl("coverage --surface " + id + " --width 0.05", &path, &err, 300), 0) << s.dump() << "\n" << err;
    const double c = path["coverage"], mf = path["model_fraction"];
    std::printf("[ %s %s ] %zu points, model %s: coverage %.3f model_fraction %.3f length/(A/w) %.2f charts %d\n",
                id.c_str(), s["name"].get<std::string>().c_str(), s["points"].get<std::size_t>(),
                s["model"].get<std::string>().c_str(), c, mf, path["length_ratio"].get<double>(),
                path["charts"].get<int>());
    EXPECT_GE(c, 0.0);
    EXPECT_LE(c, 1.0);
    EXPECT_GT(mf, 0.0);
    EXPECT_FALSE(path["waypoints"].empty());
  }
  // 21 scan surfaces take minutes to plan their path variants: a time limit to match.
  ASSERT_EQ(Ctl("mission --surfaces" + ids + " --objective total --width 0.05 --time-limit 540", &plan, &err, 600), 0)
      << err;
  EXPECT_EQ(static_cast<int>(plan["sequence"].size()), n);
}

TEST_F(PipelineTest, OrganisedCloudWithNaNPixelsUploadsAndCountsThem) {
  // A 120 x 100 organised cloud as PCL writes one (a plane patch 1.2 m x 1 m, every 7th pixel
  // invalid = NaN): normal input (docs/formats.md#cloud), the NaNs dropped and counted.
  const std::string pcd = dir_ + "/organised.pcd";
  {
    std::ofstream o(pcd);
    o << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 120\nHEIGHT 100\n"
         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 12000\nDATA ascii\n";
    for (int r = 0; r < 100; ++r)
      for (int c = 0; c < 120; ++c) {
        if ((r * 120 + c) % 7 == 0) o << "nan nan nan\n";
        else o << 0.01 * c << " " << 0.01 * r << " 0.7\n";
      }
  }
  const int invalid = (12000 + 6) / 7;
  json scene, offline;
  std::string err;
  ASSERT_EQ(Ctl("scan upload --cloud " + pcd, &scene, &err), 0) << err;
  EXPECT_EQ(scene["invalid_points"], invalid) << scene.dump().substr(0, 400);
  EXPECT_GT(scene["points"].get<int>(), 0);
  ASSERT_EQ(RunCommand(Bin("sweep-plan") + " reconstruct --cloud " + pcd + " > " + dir_ + "/offline.json"), 0);
  offline = json::parse(ReadAll(dir_ + "/offline.json"));
  EXPECT_EQ(offline["invalid_points"], invalid);
  EXPECT_EQ(offline["points"], scene["points"]);
}

TEST_F(PipelineTest, SweepctlPrintsWhatSweepPlanPrints) {
  const std::string inst = dir_ + "/instance.json";
  std::ofstream(inst) << R"({"format": "sweep.mission.v1", "start": [0, 0, 0], "weights": [1, 1, 1],
    "objective": "transit", "surfaces": [
      {"id": "a", "polygon": [[1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0]]},
      {"id": "b", "polygon": [[0, 3, 0], [1, 3, 0], [1, 4, 0], [0, 4, 0]]},
      {"id": "c", "polygon": [[3, 3, 1], [4, 3, 1], [4, 4, 1]]}]})";
  json ctl, offline;
  std::string err, text;
  ASSERT_EQ(Ctl("mission " + inst, &ctl, &err), 0) << err;
  ASSERT_EQ(RunCommand(Bin("sweep-plan") + " --json mission " + inst, &text), 0);
  offline = json::parse(text);
  for (auto* j : {&ctl, &offline}) {
    j->erase("seconds");
    j->erase("plan");
  }
  EXPECT_EQ(ctl, offline);
}

TEST_F(PipelineTest, BadRequestsGetClearErrorsAndTheDaemonKeepsServing) {
  std::string err;
  json out;
  EXPECT_EQ(Ctl("select --scene nosuchscene --segment 1", &out, &err), 2);
  EXPECT_NE(err.find("nosuchscene"), std::string::npos) << err;
  EXPECT_EQ(Ctl("coverage --surface nosuch", &out, &err), 2);
  EXPECT_EQ(Ctl("trajectory --plan nosuch", &out, &err), 2);
  EXPECT_EQ(Ctl("coverage --surface s --width -1", &out, &err), 2);
  const std::string bad = dir_ + "/bad.json";
  std::ofstream(bad) << R"({"format": "sweep.mission.v1", "start": [0, 0, 0], "surfaces": []})";
  EXPECT_EQ(Ctl("mission " + bad, &out, &err), 2) << err;
  ASSERT_EQ(Ctl("status", &out, &err), 0) << err;
  EXPECT_EQ(out["robot"], "robot1");
}

TEST_F(PipelineTest, ExecuteThroughTheBridgeMeasuresPerformedCoverageAndObeysTheEstop) {
  Process bridge;
  bridge.Start(Bin("sweep-bridge"),
               Cat({"--domain", std::to_string(domain_), "--time-scale", "20", "--state-dir", dir_ + "/bridge-state"},
                   Enclave("/sweep/robot1/bridge")),
               {}, dir_ + "/bridge.log");
  const std::string inst = dir_ + "/wall.json";
  // A 0.3 m x 0.3 m wall panel in front of the robot, facing it.
  std::ofstream(inst) << R"({"format": "sweep.mission.v1", "start": [0.5, 0, 0.8], "sensor_width": 0.05,
    "surfaces": [{"id": "panel", "polygon": [[0.9, -0.15, 0.55], [0.9, 0.15, 0.55], [0.9, 0.15, 0.85], [0.9, -0.15, 0.85]]}]})";
  json plan, traj, exec;
  std::string err;
  ASSERT_EQ(Ctl("mission " + inst, &plan, &err), 0) << err;
  ASSERT_EQ(Ctl("trajectory --plan " + plan["plan"].get<std::string>(), &traj, &err), 0) << err;
  const std::string traj_id = traj["trajectory"];
  ASSERT_EQ(Ctl("execute --trajectory " + traj_id, &exec, &err), 0) << err << ReadAll(dir_ + "/bridge.log");
  EXPECT_EQ(exec["status"], "completed");
  ASSERT_EQ(exec["coverage"].size(), 1u);
  EXPECT_GT(exec["coverage"][0]["planned"].get<double>(), 0.95) << exec.dump();
  EXPECT_GT(exec["coverage"][0]["performed"].get<double>(), 0.9) << exec.dump();
  json status;
  ASSERT_EQ(Ctl("status", &status), 0);
  EXPECT_EQ(status["executions"], 1);
  json report;
  ASSERT_EQ(Ctl("report --plan " + plan["plan"].get<std::string>() + " --out " + dir_ + "/report", &report, &err), 0) << err;
  for (const char* f : {"plan.json", "trajectory.json", "execution.json", "task_cost.svg", "joints.svg", "paths_top.svg",
                        "summary.md"})
    EXPECT_TRUE(std::filesystem::exists(dir_ + "/report/" + f)) << f;

  // The e-stop wins: an execution under way ends "estopped" and the next one is refused. The
  // robot now stands at the end of the first run: a new trajectory starts from there (the
  // daemon plans from the bridge's joint_states), the old one would be refused.
  EXPECT_NE(Ctl("execute --trajectory " + traj_id, &exec, &err), 0);
  EXPECT_NE(err.find("start state"), std::string::npos) << err;
  ASSERT_EQ(Ctl("trajectory --plan " + plan["plan"].get<std::string>(), &traj, &err), 0) << err;
  const std::string traj2 = traj["trajectory"];
  FILE* p = ::popen((Bin("sweepctl") + CtlFlags() + " --domain " + std::to_string(domain_) + " --json execute --trajectory " +
                     traj2 + " 2>/dev/null").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  json es;
  ASSERT_EQ(Ctl("estop", &es, &err), 0) << err;
  EXPECT_TRUE(es["acknowledged"].get<bool>());
  std::string text;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) text.append(buf, n);
  const int st = ::pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 1) << text;
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(json::parse(text)["status"], "estopped") << text;
  EXPECT_NE(Ctl("execute --trajectory " + traj2, &exec, &err), 0);
  EXPECT_NE(err.find("emergency stop"), std::string::npos) << err;
  ASSERT_EQ(Ctl("estop --release", &es, &err), 0) << err;
  EXPECT_EQ(bridge.Signal(SIGTERM), 0);
}

}  // namespace
}  // namespace sweep::testing
