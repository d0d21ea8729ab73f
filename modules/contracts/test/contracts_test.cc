// The documents of contracts: every field round-trips, and bad documents are refused naming the
// field (the bridge reads what sweepd stored; an operator may hand-edit one).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "sweep/contracts/execution.h"
#include "sweep/contracts/json.h"
#include "sweep/contracts/trajectory.h"
#include "sweep/core/check.h"

namespace sweep::contracts {
namespace {

motion::Trajectory Sample() {
  motion::Trajectory tr;
  tr.robot = "quadruped";
  tr.mode = "trajopt";
  tr.ee = "probe_tip";
  tr.joints = {"base_x", "base_y", "base_yaw", "arm_1"};
  tr.seconds = 1.25;
  for (int k = 0; k < 4; ++k) {
    motion::TrajectoryPoint p;
    p.t = 0.5 * k;
    p.q = {0.1 * k, -0.2 * k, 1e-17 * k, 3.141592653589793 - k};
    p.waypoint = k == 1 ? -1 : k;
    p.surface = k == 1 ? "" : "surf-a";
    p.pos_err = 1e-5 * k;
    p.ang_err = 2e-4 * k;
    p.limit_violation = k == 3 ? 0.01 : 0.0;
    p.reached = k != 2;
    if (k == 2) p.why = "position error 0.5 m > tolerance 0.0001 m";
    if (k == 1) p.why = "reconfigure";
    p.clearance = k == 0 ? std::numeric_limits<double>::quiet_NaN() : 0.02 * k;
    tr.points.push_back(p);
  }
  motion::TransitRecord r;
  r.point = 1;
  r.planner = "se2-rrtconnect";
  r.solved = true;
  r.seconds = 0.007;
  r.length = 1.5;
  r.base_length_m = 1.2;
  r.vertices = 5;
  tr.transits.push_back(r);
  r.solved = false;
  r.failure = "no path within 500 checks";
  tr.transits.push_back(r);
  return tr;
}

// The message of the sweep::Error that f() throws, expected kInvalidArgument (a bad document
// is the caller's fault); "accepted" when it throws none.
template <typename F>
std::string Thrown(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument) << e.what();
    return e.what();
  }
  return "accepted";
}

std::string Refusal(const std::string& text) {
  return Thrown([&] { (void)TrajectoryFromJson(ParseJson(text, "test")); });
}

TEST(TrajectoryDocument, EveryFieldRoundTripsThroughText) {
  const motion::Trajectory tr = Sample();
  const Json j = ToJson(tr);
  EXPECT_EQ(j["format"], "sweep.trajectory.v1");
  EXPECT_FALSE(j["points"][0].contains("clearance")) << "a clearance that was not measured is absent";
  EXPECT_FALSE(j["points"][0].contains("why"));
  EXPECT_EQ(j["transits"][1]["failure"], "no path within 500 checks");
  const motion::Trajectory back = TrajectoryFromJson(ParseJson(Dump(j), "round trip"));
  EXPECT_EQ(back.robot, tr.robot);
  EXPECT_EQ(back.mode, tr.mode);
  EXPECT_EQ(back.ee, tr.ee);
  EXPECT_EQ(back.joints, tr.joints);
  EXPECT_EQ(back.seconds, tr.seconds);
  ASSERT_EQ(back.points.size(), tr.points.size());
  for (std::size_t k = 0; k < tr.points.size(); ++k) {
    const auto &a = tr.points[k], &b = back.points[k];
    EXPECT_EQ(b.t, a.t);
    EXPECT_EQ(b.q, a.q) << "bit for bit, point " << k;
    EXPECT_EQ(b.waypoint, a.waypoint);
    EXPECT_EQ(b.surface, a.surface);
    EXPECT_EQ(b.pos_err, a.pos_err);
    EXPECT_EQ(b.ang_err, a.ang_err);
    EXPECT_EQ(b.limit_violation, a.limit_violation);
    EXPECT_EQ(b.reached, a.reached);
    EXPECT_EQ(b.why, a.why);
    if (std::isnan(a.clearance)) {
      EXPECT_TRUE(std::isnan(b.clearance));
    } else {
      EXPECT_EQ(b.clearance, a.clearance);
    }
  }
  ASSERT_EQ(back.transits.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto &a = tr.transits[k], &b = back.transits[k];
    EXPECT_EQ(b.point, a.point);
    EXPECT_EQ(b.planner, a.planner);
    EXPECT_EQ(b.solved, a.solved);
    EXPECT_EQ(b.seconds, a.seconds);
    EXPECT_EQ(b.length, a.length);
    EXPECT_EQ(b.base_length_m, a.base_length_m);
    EXPECT_EQ(b.vertices, a.vertices);
    EXPECT_EQ(b.failure, a.failure);
  }
  // Written again, the same text.
  EXPECT_EQ(Dump(ToJson(back)), Dump(j));
}

TEST(TrajectoryDocument, BadDocumentsAreRefusedNamingTheField) {
  const std::string head = R"({"format": "sweep.trajectory.v1", "robot": "r", "mode": "onestep", "ee": "tip", )";
  EXPECT_NE(Refusal("[1, 2]").find("expected a JSON object"), std::string::npos);
  EXPECT_NE(Refusal(R"({"format": "sweep.trajectory.v0"})").find("sweep.trajectory.v1, got 'sweep.trajectory.v0'"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("points": []})").find("trajectory.joints must be an array"), std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a", 3], "points": []})").find("trajectory.joints[1] must be a string"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a"], "points": [{"t": 0, "q": [0]}, {"t": 1, "q": ["x"]}]})")
                .find("trajectory.points[1].q[0] must be a number"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a"], "points": [{"q": [0]}]})").find("trajectory.points[0].t"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a"], "points": [{"t": 0, "q": [0], "waypoint": 1.5}]})")
                .find("trajectory.points[0].waypoint"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a"], "points": [{"t": 0, "q": [0], "reached": "yes"}]})")
                .find("trajectory.points[0].reached must be true or false"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a"], "points": [], "transits": {}})").find("trajectory.transits must be an array"),
            std::string::npos);
  EXPECT_NE(Refusal(head + R"("joints": ["a"], "points": [], "transits": [{"planner": "x"}]})")
                .find("trajectory.transits[0].point"),
            std::string::npos);
  EXPECT_NE(Refusal("{\"format\": ").find("test: not valid JSON"), std::string::npos);
}

TEST(JsonFields, NumbersAndIntegersAreCheckedAndNamed) {
  const Json j = ParseJson(R"({"a": 1.5, "b": 3400000000, "c": 2, "s": "x", "n": null, "p": [1, 2, 3]})", "t");
  EXPECT_EQ(NumberField(j, "a", "doc"), 1.5);
  EXPECT_EQ(NumberField(j, "missing", "doc", 7.0), 7.0);
  EXPECT_EQ(IntField(j, "c", "doc", 0, 10), 2);
  auto message = [](auto&& f) { return Thrown(f); };
  EXPECT_NE(message([&] { IntField(j, "a", "doc", 0, 10); }).find("doc.a"), std::string::npos);
  const Json big = ParseJson(R"({"u": 18446744073709551615, "i": -5, "e": 9000000000000000001, "f": 2.0})", "t");
  EXPECT_NE(message([&] { IntField(big, "u", "doc", 0, 9'000'000'000'000'000'000LL); }).find("doc.u"), std::string::npos);
  EXPECT_NE(message([&] { IntField(big, "e", "doc", 0, 9'000'000'000'000'000'000LL); }).find("doc.e"), std::string::npos)
      << "one above the bound, which a double would round onto it";
  EXPECT_NE(message([&] { IntField(big, "i", "doc", 0, 10); }).find("got -5"), std::string::npos);
  EXPECT_EQ(IntField(big, "i", "doc", -10, 10), -5);
  EXPECT_EQ(IntField(big, "f", "doc", 0, 10), 2) << "a float-typed whole number is an integer too";
  EXPECT_NE(message([&] { IntField(j, "b", "doc", 0, 2147483647); }).find("doc.b"), std::string::npos)
      << "no silent wrap of 3.4e9 into an int";
  EXPECT_NE(message([&] { NumberField(j, "s", "doc"); }).find("doc.s"), std::string::npos);
  EXPECT_NE(message([&] { StringField(j, "a", "doc"); }).find("doc.a"), std::string::npos);
  EXPECT_EQ(Vec3FromJson(j["p"], "doc.p"), geometry::Vec3(1, 2, 3));
  EXPECT_NE(message([&] { Vec3FromJson(j["a"], "doc.a"); }).find("doc.a must be an array of 3 numbers"),
            std::string::npos);
  EXPECT_TRUE(Member(j, "nothing").is_null());
  EXPECT_TRUE(Member(Json(3), "a").is_null());
  EXPECT_FALSE(HasFormat(j, "sweep.path.v1"));
  EXPECT_NE(message([] { ParseJson("[1e999]", "big"); }).find("big: not valid JSON"), std::string::npos);
}

}  // namespace
}  // namespace sweep::contracts

namespace sweep::contracts {
namespace {

TEST(BridgeResultDocument, RoundTripsAndRefusesSamplesOfOtherJoints) {
  BridgeResult r;
  r.execution = "exec-1";
  r.status = "cancelled";
  r.message = "cancel: decelerated to rest";
  r.backend = "ros2";
  r.joints = {"a", "b"};
  r.duration_s = 12.5;
  r.t_reached = 3.25;
  r.max_tracking_error = 0.002;
  r.final_error = 0.001;
  r.max_command_velocity_ratio = 0.9;
  r.max_command_acceleration_ratio = 1.0;
  r.clamps = {1, 2, 3};
  r.stop = {1625, 9007199254740993, 123000000000, 1700};  // a stamp above 2^53 ns: 104 days of uptime
  r.loop.ticks = 1700;
  r.loop.nominal_period_us = 2000;
  r.loop.period_median_us = 2000.5;
  r.loop.period_p99_us = 2201;
  r.loop.period_max_us = 2900;
  r.loop.jitter_p99_us = 201;
  r.loop.jitter_max_us = 900;
  r.loop.overruns = 4;
  r.samples = {{0.0, {0.0, 1.0}, 0.0}, {0.01, {0.001, 0.999}, 1e-4}};
  const Json j = ToJson(r);
  EXPECT_EQ(j["format"], "sweep.bridge_result.v1");
  const BridgeResult b = BridgeResultFromJson(ParseJson(Dump(j), "round trip"));
  EXPECT_EQ(Dump(ToJson(b)), Dump(j)) << "every field read back";
  EXPECT_EQ(b.stop.stamp_ns, 9007199254740993) << "read as an integer, not through a double";
  ASSERT_EQ(b.samples.size(), 2u);
  EXPECT_EQ(b.samples[1].q, r.samples[1].q);
  // Without "format" (a bridge of an earlier stop): read the same.
  Json old = j;
  old.erase("format");
  EXPECT_EQ(Dump(ToJson(BridgeResultFromJson(old))), Dump(j));
  auto refusal = [](const Json& doc) { return Thrown([&] { (void)BridgeResultFromJson(doc); }); };
  Json bad = j;
  bad["samples"][1]["q"] = {0.1, 0.2, 0.3};
  EXPECT_NE(refusal(bad).find("bridge result.samples[1].q must be an array of 2 numbers"), std::string::npos);
  bad = j;
  bad["format"] = "sweep.bridge_result.v2";
  EXPECT_NE(refusal(bad).find("sweep.bridge_result.v1, got 'sweep.bridge_result.v2'"), std::string::npos);
  bad = j;
  bad.erase("loop");
  EXPECT_NE(refusal(bad).find("bridge result.loop must be an object"), std::string::npos);
  bad = j;
  bad["clamps"]["velocity"] = -1;
  EXPECT_NE(refusal(bad).find("clamps.velocity"), std::string::npos);
  bad = j;
  bad.erase("status");
  EXPECT_NE(refusal(bad).find("status"), std::string::npos);
}

}  // namespace
}  // namespace sweep::contracts
