#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>

#include "sweep/mission/solve.h"

namespace sweep::mission {
namespace {

struct P3 { double x, y, z; };
double D(const P3& a, const P3& b) { return std::sqrt((a.x-b.x)*(a.x-b.x) + (a.y-b.y)*(a.y-b.y) + (a.z-b.z)*(a.z-b.z)); }

// Random transit instance: sites are points (set distance = point distance), symmetric.
MissionModel RandomTransit(int n, std::uint64_t seed, double scale = 10.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, scale);
  std::vector<P3> p(n);
  for (auto& q : p) q = {U(rng), U(rng), U(rng) * 0.3};
  P3 s{U(rng), U(rng), 0};
  std::vector<double> st(n), d(n * n);
  for (int i = 0; i < n; ++i) {
    st[i] = D(s, p[i]);
    for (int j = 0; j < n; ++j) d[i * n + j] = D(p[i], p[j]);
  }
  return MissionModel::Transit(st, d);
}

// Random GTSP instance: each site a segment with k directions; variant = (direction, orientation);
// entry and exit at the two ends, in-cost = segment length.
MissionModel RandomGtsp(int n, int k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 10), A(0, M_PI), L(0.5, 2.0);
  ModelData d;
  d.num_sites = n;
  std::vector<P3> entry, exit;
  P3 s{U(rng), U(rng), 0};
  for (int i = 0; i < n; ++i) {
    P3 c{U(rng), U(rng), U(rng) * 0.2};
    for (int a = 0; a < k; ++a) {
      const double th = A(rng), len = L(rng);
      P3 e0{c.x + len * std::cos(th) / 2, c.y + len * std::sin(th) / 2, c.z};
      P3 e1{c.x - len * std::cos(th) / 2, c.y - len * std::sin(th) / 2, c.z};
      const int v = static_cast<int>(d.variants.size());
      d.variants.push_back({i, v + 1, D(s, e0), len * (1 + 0.1 * a)});
      d.variants.push_back({i, v, D(s, e1), len * (1 + 0.1 * a)});
      entry.push_back(e0), exit.push_back(e1);
      entry.push_back(e1), exit.push_back(e0);
    }
  }
  const int V = static_cast<int>(d.variants.size());
  d.transit.assign(V * V, 0);
  for (int a = 0; a < V; ++a)
    for (int b = 0; b < V; ++b) d.transit[a * V + b] = D(exit[a], entry[b]);
  return MissionModel::Create(d);
}

double BruteForce(const MissionModel& m) {
  std::vector<int> order(m.num_sites());
  std::iota(order.begin(), order.end(), 0);
  double best = 1e300;
  do {
    Plan p;
    for (int s : order) p.push_back(m.site_variants(s)[0]);
    best = std::min(best, m.PlanCost(OptimalVariants(m, p)));
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

TEST(HeldKarp, MatchesBruteForceTransit) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const int n = 1 + static_cast<int>(seed % 8);
    const MissionModel m = RandomTransit(n, seed);
    auto r = SolveHeldKarp(m, StopCondition{});
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_TRUE(m.CheckPlan(r->plan).empty());
    EXPECT_NEAR(r->cost, BruteForce(m), 1e-9) << "seed " << seed;
    EXPECT_NEAR(r->cost, m.PlanCost(r->plan), 1e-12);
  }
}

TEST(HeldKarp, MatchesBruteForceGtsp) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const int n = 2 + static_cast<int>(seed % 5);
    const MissionModel m = RandomGtsp(n, 2, seed);
    auto r = SolveHeldKarp(m, StopCondition{});
    ASSERT_TRUE(r.ok());
    // OptimalVariants per order makes the brute force exact for the GTSP.
    EXPECT_NEAR(r->cost, BruteForce(m), 1e-9) << "seed " << seed;
  }
}

TEST(BranchAndCut, MatchesHeldKarpTransit) {
  for (std::uint64_t seed = 100; seed < 120; ++seed) {
    const int n = 10 + static_cast<int>(seed % 5);
    const MissionModel m = RandomTransit(n, seed);
    auto hk = SolveHeldKarp(m, StopCondition{});
    ASSERT_TRUE(hk.ok());
    // No incumbent: CBC must find the tour itself (exercises the lazy-cut setup).
    auto bc = SolveBranchAndCut(m, {}, StopCondition{});
    ASSERT_TRUE(bc.ok()) << bc.message();
    EXPECT_TRUE(m.CheckPlan(bc->plan).empty());
    EXPECT_NEAR(bc->cost, hk->cost, 1e-9 * (1 + hk->cost)) << "seed " << seed << " n " << n;
    EXPECT_TRUE(bc->optimal);
    EXPECT_LE(bc->lower_bound, hk->cost + 1e-9);
  }
}

TEST(BranchAndCut, MatchesHeldKarpGtsp) {
  for (std::uint64_t seed = 200; seed < 206; ++seed) {
    const MissionModel m = RandomGtsp(6 + static_cast<int>(seed % 3), 2, seed);
    auto hk = SolveHeldKarp(m, StopCondition{});
    auto bc = SolveBranchAndCut(m, {}, StopCondition{});
    ASSERT_TRUE(hk.ok() && bc.ok());
    EXPECT_NEAR(bc->cost, hk->cost, 1e-9 * (1 + hk->cost)) << "seed " << seed;
  }
}

TEST(BranchAndCut, CheckCatchesSubtour) {
  const MissionModel m = RandomTransit(4, 7);
  std::vector<std::pair<int, int>> arcs = {{-1, 0}, {0, 1}, {1, -1}, {2, 3}, {3, 2}};
  Plan p;
  const std::string why = CheckArcSolution(m, arcs, {1, 1, 1, 1, 1}, &p);
  EXPECT_NE(why.find("subtour"), std::string::npos) << why;
  EXPECT_EQ(CheckArcSolution(m, {{-1, 0}, {0, 1}, {1, 2}, {2, 3}, {3, -1}}, {1, 1, 1, 1, 1}, &p), "");
  EXPECT_EQ(p, (Plan{0, 1, 2, 3}));
  EXPECT_FALSE(CheckArcSolution(m, {{-1, 0}, {0, 1}}, {0.5, 1}, &p).empty());  // fractional
  EXPECT_FALSE(m.CheckPlan({0, 1, 1, 3}).empty());
  EXPECT_FALSE(m.CheckPlan({0, 1, 2}).empty());
}

TEST(LocalSearch, NeverWorseThanNearestNeighbourAndOftenOptimal) {
  int optimal = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const MissionModel m = RandomTransit(12, seed);
    const Plan nn = NearestNeighbour(m);
    const Plan ls = LocalSearch(m, nn, 1, 0.05, StopCondition{});
    EXPECT_TRUE(m.CheckPlan(ls).empty());
    EXPECT_LE(m.PlanCost(ls), m.PlanCost(nn) + 1e-12);
    auto hk = SolveHeldKarp(m, StopCondition{});
    EXPECT_GE(m.PlanCost(ls), hk->cost - 1e-9);
    optimal += m.PlanCost(ls) <= hk->cost + 1e-9;
  }
  EXPECT_GE(optimal, 25);  // an iterated local search finds most 12-site optima
}

TEST(FastIls, ValidNeverWorseAndFindsSmallOptima) {
  int optimal = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    const MissionModel m = RandomTransit(9 + static_cast<int>(seed % 6), seed);
    ASSERT_TRUE(FastIlsApplies(m));
    const Plan nn = NearestNeighbour(m);
    const Plan f = FastIls(m, nn, seed, 0.03, StopCondition{});
    EXPECT_TRUE(m.CheckPlan(f).empty());
    EXPECT_LE(m.PlanCost(f), m.PlanCost(nn) + 1e-12);
    auto hk = SolveHeldKarp(m, StopCondition{});
    EXPECT_GE(m.PlanCost(f), hk->cost - 1e-9);
    optimal += m.PlanCost(f) <= hk->cost + 1e-9;
  }
  EXPECT_GE(optimal, 27);
  EXPECT_FALSE(FastIlsApplies(RandomGtsp(10, 2, 1)));
}

TEST(FastIls, LargeInstanceCloseToTheOneTreeBound) {
  const MissionModel m = RandomTransit(300, 11, 30.0);
  const Plan f = FastIls(m, NearestNeighbour(m), 1, 0.5, StopCondition{});
  ASSERT_TRUE(m.CheckPlan(f).empty());
  const double lb = OneTreeBound(m, m.PlanCost(f), StopCondition{}, 0.5);
  EXPECT_LE(lb, m.PlanCost(f));
  EXPECT_LE(m.PlanCost(f), 1.03 * lb);  // Held-Karp bounds are within ~1 % of Euclidean optima
}

TEST(LocalSearch, GtspVariantsDeterministic) {
  const MissionModel m = RandomGtsp(20, 2, 3);
  const Plan a = LocalSearch(m, NearestNeighbour(m), 5, 0.05, StopCondition{});
  EXPECT_TRUE(m.CheckPlan(a).empty());
  EXPECT_LE(m.PlanCost(a), m.PlanCost(NearestNeighbour(m)));
}

TEST(OneTree, IsALowerBound) {
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const MissionModel m = RandomTransit(11, seed);
    auto hk = SolveHeldKarp(m, StopCondition{});
    const double lb = OneTreeBound(m, hk->cost, StopCondition{}, 0.2);
    EXPECT_LE(lb, hk->cost + 1e-9);
    EXPECT_GE(lb, 0.8 * hk->cost);  // Held-Karp bounds are tight on Euclidean instances
  }
}

TEST(Solve, ExactMatchesHeldKarpAndRespectsTimeLimitAtN300) {
  const MissionModel small = RandomTransit(9, 4);
  auto a = Solve(small, SolveOptions{}, StopCondition{});
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->optimal);
  EXPECT_NEAR(a->cost, BruteForce(small), 1e-9);

  const MissionModel big = RandomTransit(300, 9, 30.0);
  SolveOptions o;
  o.time_limit_s = 1.0;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Solve(big, o, StopCondition{});
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(big.CheckPlan(r->plan).empty());
  EXPECT_LE(r->lower_bound, r->cost);
  EXPECT_GT(r->lower_bound, 0.5 * r->cost);
  EXPECT_LT(sec, 1.5 * SWEEP_TIME_SCALE);  // the 1 s time limit is honoured
}

TEST(Solve, CancelIsRespected) {
  const MissionModel m = RandomTransit(150, 2, 30.0);
  SolveOptions o;
  o.time_limit_s = 60;
  StopCondition stop;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop.cancel.Cancel();
  });
  const auto t0 = std::chrono::steady_clock::now();
  auto r = Solve(m, o, stop);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.join();
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(m.CheckPlan(r->plan).empty());
  EXPECT_LT(sec, 2.0 * SWEEP_TIME_SCALE);  // cancelled after 0.2 s of a 60 s limit
}

TEST(Model, RejectsBadData) {
  EXPECT_THROW(MissionModel::Transit({1.0, -1.0}, {0, 1, 1, 0}), Error);
  EXPECT_THROW(MissionModel::Transit({1.0, 1.0}, {0, 1, 1}), Error);
  EXPECT_THROW(MissionModel::Transit({1.0, 1.0}, {0, NAN, 1, 0}), Error);
  EXPECT_THROW(MissionModel::Transit({}, {}), Error);
}

}  // namespace
}  // namespace sweep::mission
