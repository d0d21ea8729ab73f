// planner mission: instance/result JSON, bad input, the transit objective against an
// independent brute force over polygon set distances, paper-milp against exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>

#include "sweep/core/check.h"
#include "sweep/geometry/distance.h"
#include "sweep/geometry/polygon.h"
#include "sweep/planner/coverage.h"
#include "sweep/planner/mission.h"
#include "sweep/planner/mission_paths.h"

namespace sweep::planner {
namespace {

using geometry::Vec3;

double WDist(const Vec3& p, const Vec3& q, const Vec3& w) {
  const Vec3 d = p - q;
  return std::sqrt(d.cwiseProduct(d).dot(w));
}

// A rectangle of size a x b centred at c, spanned by unit vectors u, v.
std::vector<Vec3> Rect(const Vec3& c, const Vec3& u, const Vec3& v, double a, double b) {
  return {c - 0.5 * a * u - 0.5 * b * v, c + 0.5 * a * u - 0.5 * b * v, c + 0.5 * a * u + 0.5 * b * v,
          c - 0.5 * a * u + 0.5 * b * v};
}

MissionSurface PolySurface(const std::string& id, std::vector<Vec3> ring) {
  MissionSurface s;
  s.id = id;
  s.polygon.outer = std::move(ring);
  return s;
}

// Random planar polygons (rectangles or convex/non-convex pentagons) in a 6 x 5 x 3 m room.
MissionInstance RandomInstance(int n, std::uint64_t seed, bool convex_only = false) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  MissionInstance in;
  in.start = Vec3(6 * U(rng), 5 * U(rng), 3 * U(rng));
  for (int i = 0; i < n; ++i) {
    const Vec3 c(6 * U(rng), 5 * U(rng), 3 * U(rng));
    Vec3 u = Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    Vec3 v = u.unitOrthogonal();
    const double a = 0.2 + 0.8 * U(rng), b = 0.2 + 0.8 * U(rng);
    std::vector<Vec3> ring = Rect(c, u, v, a, b);
    if (!convex_only && (i % 3 == 2)) ring.insert(ring.begin() + 1, c - 0.1 * b * v);  // a notch: non-convex
    in.surfaces.push_back(PolySurface("s" + std::to_string(i), ring));
  }
  return in;
}

// Independent optimum: all permutations over set distances from geometry::PolygonPolygonDistance
// (a different code path from the planner's per-surface trees).
double BruteForceTransit(const MissionInstance& in) {
  const int n = static_cast<int>(in.surfaces.size());
  std::vector<double> st(n), d(n * n, 0.0);
  for (int i = 0; i < n; ++i) {
    st[i] = geometry::PointMeshDistance(in.start, geometry::TriangulatePolygon3(in.surfaces[i].polygon, "a"),
                                        in.weights)
                .distance;
    for (int j = 0; j < n; ++j)
      if (i != j) d[i * n + j] = geometry::PolygonPolygonDistance(in.surfaces[i].polygon, in.surfaces[j].polygon,
                                                                  in.weights).distance;
  }
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  double best = 1e300;
  do {
    double c = st[p[0]];
    for (int k = 1; k < n; ++k) c += d[p[k - 1] * n + p[k]];
    best = std::min(best, c);
  } while (std::next_permutation(p.begin(), p.end()));
  return best;
}

// Checks a result against docs/formats.md#mission-result on its own: each surface once, entry/exit on
// their surface, cost recomputed from the sequence, 0 <= bound <= cost, gap and status.
::testing::AssertionResult ValidResult(const MissionInstance& in, const MissionResult& r) {
  if (r.sequence.size() != in.surfaces.size())
    return ::testing::AssertionFailure() << r.sequence.size() << " steps for " << in.surfaces.size() << " surfaces";
  std::vector<int> seen(in.surfaces.size(), 0);
  double cost = 0;
  Vec3 prev = in.start;
  for (const MissionStep& s : r.sequence) {
    auto it = std::find_if(in.surfaces.begin(), in.surfaces.end(), [&](const auto& x) { return x.id == s.surface; });
    if (it == in.surfaces.end()) return ::testing::AssertionFailure() << "unknown surface " << s.surface;
    const std::size_t i = it - in.surfaces.begin();
    if (seen[i]++) return ::testing::AssertionFailure() << "surface " << s.surface << " twice";
    const geometry::TriangleMesh mesh =
        it->is_mesh ? it->mesh : geometry::TriangulatePolygon3(it->polygon, "surface");
    for (const Vec3& p : {s.entry, s.exit}) {
      const double off = geometry::PointMeshDistance(p, mesh).distance;
      if (off > 1e-6) return ::testing::AssertionFailure() << "point " << off << " m off " << s.surface;
    }
    cost += WDist(prev, s.entry, in.weights) + s.path_length;
    prev = s.exit;
  }
  if (std::abs(cost - r.cost) > 1e-9 * std::max(1.0, cost))
    return ::testing::AssertionFailure() << "cost " << r.cost << " != recomputed " << cost;
  if (!(r.lower_bound >= 0 && r.lower_bound <= r.cost + 1e-12))
    return ::testing::AssertionFailure() << "bound " << r.lower_bound << " vs cost " << r.cost;
  const double gap = r.cost > 0 ? std::abs(r.cost - r.lower_bound) / r.cost : 0.0;
  if (std::abs(gap - r.gap) > 1e-12) return ::testing::AssertionFailure() << "gap " << r.gap << " != " << gap;
  if ((r.status == "optimal") != (gap <= 1e-6)) return ::testing::AssertionFailure() << "status " << r.status;
  return ::testing::AssertionSuccess();
}

MissionResult Plan(const MissionInstance& in, const std::string& solver = "exact", double limit = 10.0) {
  MissionOptions o;
  o.solver = solver;
  o.time_limit_s = limit;
  auto r = PlanMission(in, o, StopCondition{});
  SWEEP_CHECK_MSG(r.ok(), r.message());
  return *r;
}

TEST(MissionTransit, ExactMatchesBruteForceOnRandomPolygons) {
  for (std::uint64_t seed = 1; seed <= 120; ++seed) {
    MissionInstance in = RandomInstance(1 + static_cast<int>(seed % 7), seed);
    if (seed % 4 == 0) in.weights = Vec3(1, 2, 5);
    const MissionResult r = Plan(in);
    ASSERT_TRUE(ValidResult(in, r)) << "seed " << seed;
    EXPECT_EQ(r.status, "optimal") << "seed " << seed;
    EXPECT_NEAR(r.cost, BruteForceTransit(in), 1e-7 * (1 + r.cost)) << "seed " << seed;
  }
}

TEST(MissionTransit, BranchAndCutSizesAreOptimalAndConsistent) {
  // N = 18..24 is above Held-Karp's limit: the CBC branch-and-cut proves these.
  for (std::uint64_t seed = 50; seed < 54; ++seed) {
    const MissionInstance in = RandomInstance(18 + 2 * static_cast<int>(seed % 4), seed);
    const MissionResult r = Plan(in);
    ASSERT_TRUE(ValidResult(in, r)) << "seed " << seed;
    EXPECT_EQ(r.status, "optimal") << "seed " << seed << " method " << r.method << "/" << r.bound_method;
  }
}

TEST(MissionTransit, OneSurfaceIsValid) {
  MissionInstance in;
  in.start = Vec3(0, 0, 2);
  in.surfaces.push_back(PolySurface("only", Rect(Vec3(0, 0, 0), Vec3::UnitX(), Vec3::UnitY(), 1, 1)));
  const MissionResult r = Plan(in);
  ASSERT_TRUE(ValidResult(in, r));
  EXPECT_NEAR(r.cost, 2.0, 1e-12);
  EXPECT_TRUE(r.sequence[0].entry.isApprox(Vec3(0, 0, 0)));
  EXPECT_EQ(r.status, "optimal");
}

TEST(MissionTransit, TouchingAndOverlappingSurfacesCostNothing) {
  MissionInstance in;
  in.start = Vec3(-3, 0, 0);
  // a and b share an edge at x = 0; c (vertical, x in [0, 1]) crosses b and touches a;
  // d is 1 m further along x than b and c.
  in.surfaces.push_back(PolySurface("a", Rect(Vec3(-0.5, 0, 0), Vec3::UnitX(), Vec3::UnitY(), 1, 1)));
  in.surfaces.push_back(PolySurface("b", Rect(Vec3(0.5, 0, 0), Vec3::UnitX(), Vec3::UnitY(), 1, 1)));
  in.surfaces.push_back(PolySurface("c", Rect(Vec3(0.5, 0, 0), Vec3::UnitX(), Vec3::UnitZ(), 1, 1)));
  in.surfaces.push_back(PolySurface("d", Rect(Vec3(2.5, 0, 0), Vec3::UnitX(), Vec3::UnitY(), 1, 1)));
  const MissionResult r = Plan(in);
  ASSERT_TRUE(ValidResult(in, r));
  EXPECT_NEAR(r.cost, 2.0 + 1.0, 1e-9);  // start -> a (2 m), a -> b -> c free, -> d (1 m)
  EXPECT_EQ(r.sequence.front().surface, "a");
  EXPECT_EQ(r.sequence.back().surface, "d");
}

TEST(MissionTransit, WeightsPenalisingVerticalMotionChangeTheOrder) {
  MissionInstance in;
  in.start = Vec3(0, 0, 0);
  const auto sq = [](const Vec3& c) { return Rect(c, Vec3::UnitX(), Vec3::UnitY(), 0.1, 0.1); };
  in.surfaces.push_back(PolySurface("up", sq(Vec3(0, 0, 1))));      // 1 m above the start
  in.surfaces.push_back(PolySurface("side", sq(Vec3(1.5, 0, 0))));  // 1.5 m to the side
  const MissionResult plain = Plan(in);
  ASSERT_TRUE(ValidResult(in, plain));
  EXPECT_EQ(plain.sequence.front().surface, "up");
  in.weights = Vec3(1, 1, 9);  // vertical metres cost 3x
  const MissionResult heavy = Plan(in);
  ASSERT_TRUE(ValidResult(in, heavy));
  EXPECT_EQ(heavy.sequence.front().surface, "side");
}

TEST(MissionTransit, MeshSurfacesInlineAndFromFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("sweep_mission_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "tri.obj");
    f << "v 2 0 0\nv 3 0 0\nv 2 1 0\nf 1 2 3\n";
  }
  const Json j = ParseJson(R"({"format": "sweep.mission.v1", "start": [0, 0, 0],
      "surfaces": [{"id": "file", "mesh": "tri.obj"},
                   {"id": "inline", "mesh": {"vertices": [[0,0,1],[1,0,1],[0,1,1]], "faces": [[0,1,2]]}},
                   {"id": "poly", "polygon": [[5,0,0],[6,0,0],[6,1,0],[5,1,0]]}]})",
                           "test");
  const MissionInstance in = MissionInstanceFromJson(j, dir.string());
  ASSERT_EQ(in.surfaces.size(), 3u);
  EXPECT_TRUE(in.surfaces[0].is_mesh && in.surfaces[1].is_mesh && !in.surfaces[2].is_mesh);
  const MissionResult r = Plan(in);
  ASSERT_TRUE(ValidResult(in, r));
  // inline (1 m up), file (from (1,0,1) to (2,0,0): sqrt 2), poly (2 m further).
  EXPECT_NEAR(r.cost, 1.0 + std::sqrt(2.0) + 2.0, 1e-9);
  EXPECT_EQ(r.sequence[0].surface, "inline");
  std::filesystem::remove_all(dir);
}

TEST(MissionTransit, TimeLimitHonouredAtN300) {
  const MissionInstance in = RandomInstance(300, 7, true);
  MissionOptions o;
  o.time_limit_s = 1.0 * SWEEP_TIME_SCALE;  // the set distances alone take ~1 s under sanitizers
  const auto t0 = std::chrono::steady_clock::now();
  auto r = PlanMission(in, o, StopCondition{});
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(ValidResult(in, *r));
  EXPECT_GT(r->lower_bound, 0.5 * r->cost);
  EXPECT_LE(sec, 1.1 * o.time_limit_s + 0.1);  // the issue's "within 10 %", plus scheduling slack
}

TEST(MissionTransit, CancelReturnsTheIncumbent) {
  const MissionInstance in = RandomInstance(150, 9, true);
  MissionOptions o;
  o.time_limit_s = 60;
  StopCondition stop;
  int calls = 0;
  auto r = PlanMission(in, o, stop, [&](const MissionProgress& p) {
    if (++calls == 2) stop.cancel.Cancel();  // after the first incumbent
  });
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(ValidResult(in, *r));
  EXPECT_LT(r->seconds, 30.0);
}

TEST(MissionPaperMilp, AgreesWithExactOnSmallConvexInstances) {
  MissionOptions po;
  po.solver = "paper-milp";
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const MissionInstance in = RandomInstance(2 + static_cast<int>(seed % 4), 100 + seed, true);
    const MissionResult ex = Plan(in);
    const MissionResult milp = Plan(in, "paper-milp", 30.0);
    ASSERT_TRUE(ValidResult(in, milp)) << "seed " << seed;
    EXPECT_EQ(milp.solver, "paper-milp");
    EXPECT_TRUE(milp.milp_proven) << "seed " << seed;
    // The MILP's optimum under the polyhedral norm is within its error bound of the optimum,
    // and its bound is a valid lower bound.
    EXPECT_GE(milp.cost, ex.cost - 1e-6);
    EXPECT_LE(milp.cost, ex.cost * 1.0098 + 1e-6) << "seed " << seed;
    EXPECT_LE(milp.lower_bound, ex.cost + 1e-6);
  }
}

TEST(MissionPaperMilp, RejectsMeshes) {
  MissionInstance in;
  MissionSurface s;
  s.id = "m";
  s.is_mesh = true;
  s.mesh.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  s.mesh.faces = {{0, 1, 2}};
  in.surfaces.push_back(s);
  MissionOptions o;
  o.solver = "paper-milp";
  EXPECT_THROW((void)PlanMission(in, o, StopCondition{}), Error);
}

// ---- bad input: sweep::Error naming the field ----

::testing::AssertionResult ThrowsNaming(const std::string& text, const std::string& needle) {
  try {
    (void)MissionInstanceFromJson(ParseJson(text, "test"), "");
  } catch (const Error& e) {
    if (e.status() != Status::kInvalidArgument) return ::testing::AssertionFailure() << "status " << ToString(e.status());
    if (std::string(e.what()).find(needle) == std::string::npos)
      return ::testing::AssertionFailure() << "message '" << e.what() << "' does not name '" << needle << "'";
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no error for " << text;
}

TEST(MissionInput, BadInstancesNameTheField) {
  const std::string sq = R"([[0,0,0],[1,0,0],[1,1,0],[0,1,0]])";
  EXPECT_TRUE(ThrowsNaming(R"({"format": "sweep.mission.v2", "start": [0,0,0], "surfaces": []})", "format"));
  EXPECT_TRUE(ThrowsNaming(R"({"surfaces": [{"id": "a", "polygon": )" + sq + "}]}", "start"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "objective": "fast", "surfaces": [{"id": "a", "polygon": )" + sq + "}]}",
                           "objective"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,"x",0], "surfaces": [{"id": "a", "polygon": )" + sq + "}]}", "start"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "surfaces": []})", "surfaces"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "surfaces": [{"id": "a", "polygon": [[0,0,0],[1,0,0]]}]})",
                           "surfaces[0].polygon"));
  EXPECT_TRUE(ThrowsNaming(
      R"({"start": [0,0,0], "surfaces": [{"id": "a", "polygon": [[0,0,0],[1,0,0],[1,1,0.5],[0,1,0]]}]})",
      "surfaces[0].polygon"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "surfaces": [{"id": "a", "polygon": )" + sq +
                               R"(}, {"id": "a", "polygon": )" + sq + "}]}",
                           "duplicate"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "weights": [1,0,1], "surfaces": [{"id": "a", "polygon": )" + sq + "}]}",
                           "weights[1]"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "weights": [1,-2,1], "surfaces": [{"id": "a", "polygon": )" + sq + "}]}",
                           "weights[1]"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "surfaces": [{"id": "a", "mesh": "no_such_file.obj"}]})",
                           "no_such_file.obj"));
  // A request (no base directory) names no host file, even one that exists (issue 13).
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "surfaces": [{"id": "a", "mesh": "/etc/hostname"}]})",
                           "is not accepted here"));
  EXPECT_TRUE(ThrowsNaming(R"({"start": [0,0,0], "surfaces": [{"id": "a"}]})", "surfaces[0]"));
  EXPECT_TRUE(ThrowsNaming(R"([1, 2])", "object"));
  EXPECT_THROW((void)ParseJson("{not json", "test"), Error);
}

TEST(MissionInput, TheSizeOfTheWorkIsEstimatedBeforeItIsDone) {
  // A 1000 m x 1000 m plate (a drawing in millimetres read as metres) at the default 5 cm width:
  // about 9e8 coverage waypoints; 1001 surfaces; both refused with the figures named.
  EXPECT_TRUE(ThrowsNaming(
      R"({"start": [0,0,0], "surfaces": [{"id": "a", "polygon": [[0,0,0],[1000,0,0],[1000,1000,0],[0,1000,0]]}]})",
      "would need about 8.89e+08 coverage waypoints"));
  std::string many = R"({"start": [0,0,0], "surfaces": [)";
  for (int i = 0; i < 1001; ++i) {
    const std::string x = std::to_string(2 * i);
    many += (i ? "," : "") + std::string(R"({"id": "s)") + std::to_string(i) + R"(", "polygon": [[)" + x +
            ",0,0],[" + x + ".5,0,0],[" + x + ".5,0.5,0],[" + x + ",0.5,0]]}";
  }
  EXPECT_TRUE(ThrowsNaming(many + "]}", "1001 surfaces; a mission takes at most 1000"));
  // A real plate at a real width passes: 1 m^2 at 0.05 m is about 900 waypoints.
  MissionInstance ok = MissionInstanceFromJson(
      ParseJson(R"({"start": [0,0,0], "surfaces": [{"id": "a", "polygon": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]}]})", "t"),
      "");
  EXPECT_NO_THROW(ValidateMissionInstance(ok));
  EXPECT_NEAR(EstimateCoverageWaypoints(1.0, CoverageOptions{}), 888.9, 1.0);
}

TEST(MissionInput, FilesNameThemselvesIncludingOverflowingNumbers) {
  const auto dir = std::filesystem::temp_directory_path() / ("sweep_mission_in_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::string inf = write("inf.json", R"({"start": [0,0,1e999], "surfaces": [{"id": "a", "polygon": [[0,0,0],[1,0,0],[1,1,0]]}]})");
  const std::string bad = write("bad.json", "{\"start\": [0,0,");
  for (const std::string& f : {inf, bad, (dir / "missing.json").string()}) {
    try {
      (void)LoadMissionInstance(f);
      ADD_FAILURE() << f << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.status(), Status::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

// Independent optimum of `total`: every order, and for each order a layered DP over the
// (variant, orientation) choices of the coverage stage's variants.
double BruteForceTotal(const MissionInstance& in) {
  const int n = static_cast<int>(in.surfaces.size());
  CoverageOptions co;
  co.width = in.sensor_width;
  struct End { Vec3 in, out; double len; };
  std::vector<std::vector<End>> ends(n);
  for (int i = 0; i < n; ++i)
    for (const PathVariant& v : CoverageVariants(in.surfaces[i].polygon, co)) {
      ends[i].push_back({v.start, v.end, v.length});
      ends[i].push_back({v.end, v.start, v.length});
    }
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  double best = 1e300;
  do {
    std::vector<double> dp;
    for (const End& e : ends[p[0]]) dp.push_back(WDist(in.start, e.in, in.weights) + e.len);
    for (int k = 1; k < n; ++k) {
      std::vector<double> nx;
      for (const End& e : ends[p[k]]) {
        double c = 1e300;
        for (std::size_t a = 0; a < dp.size(); ++a)
          c = std::min(c, dp[a] + WDist(ends[p[k - 1]][a].out, e.in, in.weights) + e.len);
        nx.push_back(c);
      }
      dp.swap(nx);
    }
    best = std::min(best, *std::min_element(dp.begin(), dp.end()));
  } while (std::next_permutation(p.begin(), p.end()));
  return best;
}

TEST(MissionTotal, ExactMatchesBruteForceOverOrdersAndVariants) {
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    MissionInstance in = RandomInstance(1 + static_cast<int>(seed % 4), 300 + seed);
    in.objective = Objective::kTotal;
    in.sensor_width = 0.1;
    if (seed % 3 == 0) in.weights = Vec3(1, 1, 4);
    const MissionResult r = Plan(in);
    ASSERT_TRUE(ValidResult(in, r)) << "seed " << seed;
    EXPECT_EQ(r.objective, "total");
    EXPECT_EQ(r.status, "optimal") << "seed " << seed;
    EXPECT_NEAR(r.cost, BruteForceTotal(in), 1e-7 * (1 + r.cost)) << "seed " << seed;
    for (const MissionStep& st : r.sequence) {
      EXPECT_GT(st.path_length, 0.0);
      EXPECT_GE(st.variant, 0);
    }
    // docs/design.md#facts: cheapest sweep per surface + the optimal transit-only path bounds it below.
    MissionInstance tr = in;
    tr.objective = Objective::kTransit;
    double min_len = 0;
    CoverageOptions co;
    co.width = in.sensor_width;
    for (const auto& s : in.surfaces) {
      double m = 1e300;
      for (const PathVariant& v : CoverageVariants(s.polygon, co)) m = std::min(m, v.length);
      min_len += m;
    }
    EXPECT_GE(r.cost, Plan(tr).cost + min_len - 1e-9) << "seed " << seed;
  }
}

TEST(MissionTotal, ThePathsFlownAreTheVariantsThePlanChose) {
  // What the trajectory stage flies for a plan (sweepd and sweep-plan trajectory --plan): each
  // surface in the chosen variant and orientation, so the plan's cost is the cost flown.
  int not_shortest = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    MissionInstance in = RandomInstance(1 + static_cast<int>(seed % 4), 300 + seed);
    in.objective = Objective::kTotal;
    in.sensor_width = 0.1;
    const MissionResult r = Plan(in);
    const auto paths = MissionPaths(in, r, 500000);
    ASSERT_TRUE(paths.ok()) << paths.message();
    ASSERT_EQ(paths->size(), r.sequence.size());
    for (std::size_t i = 0; i < r.sequence.size(); ++i) {
      const MissionStep& st = r.sequence[i];
      const PathInput& p = (*paths)[i];
      EXPECT_EQ(p.surface, st.surface);
      ASSERT_FALSE(p.p.empty());
      EXPECT_LT((p.p.front() - st.entry).norm(), 1e-6) << "seed " << seed << " step " << i;
      EXPECT_LT((p.p.back() - st.exit).norm(), 1e-6) << "seed " << seed << " step " << i;
      double len = 0;
      for (std::size_t k = 1; k < p.p.size(); ++k) len += (p.p[k] - p.p[k - 1]).norm();
      EXPECT_NEAR(len, st.path_length, 1e-6 * (1 + len)) << "seed " << seed << " step " << i;
      not_shortest += st.variant > 0;
    }
  }
  EXPECT_GT(not_shortest, 0);  // some plans chose a longer variant: the test sees if it is ignored

  MissionInstance in = RandomInstance(2, 302);
  in.objective = Objective::kTotal;
  in.sensor_width = 0.1;
  const MissionResult r = Plan(in);
  auto refused = [&](const MissionResult& bad, long max_waypoints, const std::string& what) {
    try {
      const auto p = MissionPaths(in, bad, max_waypoints);
      ADD_FAILURE() << "accepted; wanted an error with: " << what;
    } catch (const Error& e) {
      EXPECT_EQ(e.status(), Status::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  MissionResult other = r;
  other.sequence[1].surface = "nowhere";
  refused(other, 500000, "sequence[1]: surface 'nowhere' is not in the mission instance");
  other = r;
  other.sequence[0].variant_name = "dir999deg-xx";
  refused(other, 500000, "the plan chose 'dir999deg-xx'");
  other = r;
  other.sequence[0].reversed = !other.sequence[0].reversed;  // as if its ends had moved
  refused(other, 500000, "away from the plan's entry or exit");
  refused(r, 10, "more than 10 waypoints together");
  StopCondition cancelled;
  cancelled.cancel.Cancel();
  EXPECT_EQ(MissionPaths(in, r, 500000, cancelled).status(), Status::kCancelled);
}

TEST(MissionTotal, BranchAndCutSizeIsConsistent) {
  MissionInstance in = RandomInstance(14, 77);
  in.objective = Objective::kTotal;
  in.sensor_width = 0.1;
  const MissionResult r = Plan(in, "exact", 20.0);
  ASSERT_TRUE(ValidResult(in, r));
  EXPECT_LE(r.gap, 0.01) << r.method << "/" << r.bound_method;
  MissionOptions o;
  o.solver = "paper-milp";
  EXPECT_THROW((void)PlanMission(in, o, StopCondition{}), Error);  // the paper's MILP is transit only
}

TEST(MissionInput, BadOptions) {
  MissionOptions o;
  o.time_limit_s = -1;
  EXPECT_THROW(o.Validate(), Error);
  o.time_limit_s = 1;
  o.solver = "gurobi";
  EXPECT_THROW(o.Validate(), Error);
  EXPECT_THROW(MissionInstanceFromJson(ParseJson(R"({"start": [0,0,0], "sensor_width": 0,
      "surfaces": [{"id": "a", "polygon": [[0,0,0],[1,0,0],[1,1,0]]}]})", "t"), ""), Error);
}

TEST(MissionJson, ResultRoundTripAndInstanceRoundTrip) {
  const MissionInstance in = RandomInstance(5, 3);
  const MissionResult r = Plan(in);
  const Json j = ToJson(r);
  for (const char* k : {"format", "status", "solver", "objective", "start", "weights", "cost", "lower_bound", "gap",
                        "seconds", "sequence"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["format"], "sweep.mission_result.v1");
  for (const char* k : {"surface", "entry", "exit", "path_length"}) EXPECT_TRUE(j["sequence"][0].contains(k)) << k;
  const MissionResult back = MissionResultFromJson(ParseJson(Dump(j), "roundtrip"));
  EXPECT_EQ(back.status, r.status);
  EXPECT_DOUBLE_EQ(back.cost, r.cost);
  ASSERT_EQ(back.sequence.size(), r.sequence.size());
  EXPECT_TRUE(back.sequence[2].entry.isApprox(r.sequence[2].entry));
  const MissionInstance in2 = MissionInstanceFromJson(ToJson(in), "");
  EXPECT_NEAR(Plan(in2).cost, r.cost, 1e-12);
  // floor_clearance: absent when 0 (documents as before), kept when set, refused out of range.
  EXPECT_FALSE(ToJson(in).contains("floor_clearance"));
  MissionInstance in3 = in;
  in3.floor_clearance = 0.05;
  EXPECT_DOUBLE_EQ(MissionInstanceFromJson(ToJson(in3), "").floor_clearance, 0.05);
  Json bad = ToJson(in3);
  bad["floor_clearance"] = -0.01;
  EXPECT_THROW((void)MissionInstanceFromJson(bad, ""), Error);
  try {
    ValidateMissionInstance(MissionInstanceFromJson(bad, ""));
    ADD_FAILURE() << "a negative floor_clearance was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("floor_clearance"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sweep::planner

namespace sweep::planner {
namespace {

TEST(MissionInput, HostileJsonIsRefusedWithoutACrash) {
  // A million nested arrays (a stack overflow in a recursive parser or destructor), a number
  // that overflows a double, and an inline NaN: each an invalid-argument error naming it.
  const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
  try {
    MissionInstanceFromJson(ParseJson(deep, "deep"), "");
    ADD_FAILURE() << "deep nesting accepted";
  } catch (const sweep::Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("must be a JSON object"), std::string::npos) << e.what();
  }
  try {
    ParseJson(R"({"format": "sweep.mission.v1", "start": [0, 0, 1e999], "surfaces": []})", "overflow");
    ADD_FAILURE() << "1e999 accepted";
  } catch (const sweep::Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("1e999"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseJson(R"({"start": [0, 0, NaN]})", "nan"), sweep::Error);
}

}  // namespace
}  // namespace sweep::planner
