// The graph toolkit against brute force: disjoint sets against a flood fill, Dijkstra against
// Bellman-Ford, Held-Karp's cluster path against every order, on random graphs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "sweep/core/graph.h"

namespace sweep::graph {
namespace {

struct Edge {
  int a, b;
  double len;
};

std::vector<Edge> RandomGraph(int n, int m, std::mt19937& rng) {
  std::uniform_int_distribution<int> v(0, n - 1);
  std::uniform_real_distribution<double> len(0.0, 2.0);
  std::vector<Edge> e;
  for (int i = 0; i < m; ++i) e.push_back({v(rng), v(rng), i % 7 == 0 ? 0.0 : len(rng)});  // zero lengths too
  return e;
}

TEST(Graph, UnionFindGivesTheConnectedComponents) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + trial * 3;
    const auto edges = RandomGraph(n, trial * 2, rng);
    UnionFind uf(n);
    int merges = 0;
    for (const auto& e : edges) merges += uf.Unite(e.a, e.b);
    // Flood fill over the same edges.
    std::vector<std::vector<int>> adj(n);
    for (const auto& e : edges) {
      adj[e.a].push_back(e.b);
      adj[e.b].push_back(e.a);
    }
    std::vector<int> comp(n, -1);
    int ncomp = 0;
    for (int s = 0; s < n; ++s) {
      if (comp[s] >= 0) continue;
      std::vector<int> stack{s};
      comp[s] = ncomp;
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        for (int w : adj[v])
          if (comp[w] < 0) comp[w] = ncomp, stack.push_back(w);
      }
      ++ncomp;
    }
    EXPECT_EQ(n - merges, ncomp) << "trial " << trial;
    for (int a = 0; a < n; ++a) {
      int size = 0;
      for (int b = 0; b < n; ++b) {
        EXPECT_EQ(uf.Find(a) == uf.Find(b), comp[a] == comp[b]) << a << " " << b;
        size += comp[b] == comp[a];
      }
      EXPECT_EQ(uf.Size(a), size);
    }
  }
}

TEST(Graph, DijkstraMatchesBellmanFordAndStopsWhereAsked) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial;
    const auto edges = RandomGraph(n, 3 * n, rng);
    std::vector<std::vector<std::pair<int, double>>> adj(n);
    for (const auto& e : edges) {
      adj[e.a].push_back({e.b, e.len});
      adj[e.b].push_back({e.a, e.len});
    }
    const std::vector<int> sources = trial % 3 == 0 ? std::vector<int>{0, n - 1} : std::vector<int>{0};
    auto neighbours = [&](int v, auto&& relax) {
      for (const auto& [w, l] : adj[v]) relax(w, l);
    };
    const ShortestPaths sp = Dijkstra(n, sources, neighbours);
    std::vector<double> bf(n, std::numeric_limits<double>::infinity());
    for (int s : sources) bf[s] = 0;
    for (int it = 0; it < n; ++it)
      for (const auto& e : edges) {
        bf[e.b] = std::min(bf[e.b], bf[e.a] + e.len);
        bf[e.a] = std::min(bf[e.a], bf[e.b] + e.len);
      }
    for (int v = 0; v < n; ++v) {
      if (std::isinf(bf[v])) {
        EXPECT_TRUE(std::isinf(sp.dist[v]));
        EXPECT_TRUE(sp.PathTo(v).empty());
        continue;
      }
      EXPECT_NEAR(sp.dist[v], bf[v], 1e-12) << "trial " << trial << " vertex " << v;
      // The path is made of edges and its length is the distance.
      const std::vector<int> path = sp.PathTo(v);
      ASSERT_FALSE(path.empty());
      EXPECT_EQ(path.back(), v);
      EXPECT_NE(std::find(sources.begin(), sources.end(), path.front()), sources.end());
      double len = 0;
      for (std::size_t i = 1; i < path.size(); ++i) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& [w, l] : adj[path[i - 1]])
          if (w == path[i]) best = std::min(best, l);
        ASSERT_TRUE(std::isfinite(best)) << "no edge " << path[i - 1] << "-" << path[i];
        len += best;
      }
      EXPECT_NEAR(len, bf[v], 1e-12);
    }
    // Stopping at the first settled vertex of a target set: the nearest of them.
    const int t1 = n / 2, t2 = n - 1;
    const ShortestPaths st = Dijkstra(n, {0}, neighbours, [&](int v, double) { return v != 0 && (v == t1 || v == t2); });
    std::vector<double> from0(n, std::numeric_limits<double>::infinity());
    from0[0] = 0;
    for (int it = 0; it < n; ++it)
      for (const auto& e : edges) {
        from0[e.b] = std::min(from0[e.b], from0[e.a] + e.len);
        from0[e.a] = std::min(from0[e.a], from0[e.b] + e.len);
      }
    const double nearest = std::min(from0[t1], from0[t2]);
    if (std::isinf(nearest)) {
      EXPECT_EQ(st.reached, -1);
    } else {
      ASSERT_TRUE(st.reached == t1 || st.reached == t2) << st.reached;
      EXPECT_NEAR(st.dist[st.reached], nearest, 1e-12);
      const std::vector<int> path = st.PathTo(st.reached);
      ASSERT_FALSE(path.empty());
      EXPECT_EQ(path.front(), 0);
      EXPECT_EQ(path.back(), st.reached);
    }
    // A source that is itself a target is not where a search for d > 0 stops.
    const ShortestPaths from_target =
        Dijkstra(n, {t1}, neighbours, [&](int v, double d) { return (v == t1 || v == t2) && d > 0; });
    // (t2 at distance 0 from t1, over zero-length edges, is passed over too.)
    const double t1_t2 = Dijkstra(n, {t1}, neighbours).dist[t2];
    EXPECT_EQ(from_target.reached, t1 != t2 && t1_t2 > 0 && std::isfinite(t1_t2) ? t2 : -1)
        << "t1 " << t1 << " t2 " << t2 << " at " << t1_t2;
  }
}

TEST(Graph, EdgesThatExistOnlyIfValidAreAskedOnlyWhenTheyWouldShortenAPath) {
  // A complete graph on random points whose edges exist by a random symmetric rule (a
  // visibility graph's shape): the distances match Bellman-Ford over the valid edges, and
  // valid() is asked less often than there are edges.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 5 + 3 * trial;
    std::vector<std::pair<double, double>> p(n);
    for (auto& q : p) q = {U(rng), U(rng)};
    std::vector<char> ok(static_cast<std::size_t>(n) * n);
    for (int a = 0; a < n; ++a)
      for (int b = a; b < n; ++b) ok[a * n + b] = ok[b * n + a] = U(rng) < 0.3;
    auto len = [&](int a, int b) { return std::hypot(p[a].first - p[b].first, p[a].second - p[b].second); };
    long asked = 0;
    const ShortestPaths sp = Dijkstra(n, {0}, [&](int v, auto&& relax) {
      for (int w = 0; w < n; ++w) relax(w, len(v, w), [&] { return ++asked, ok[v * n + w] != 0; });
    });
    std::vector<double> bf(n, std::numeric_limits<double>::infinity());
    bf[0] = 0;
    for (int it = 0; it < n; ++it)
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b)
          if (ok[a * n + b]) bf[b] = std::min(bf[b], bf[a] + len(a, b));
    for (int v = 0; v < n; ++v) {
      if (std::isinf(bf[v])) {
        EXPECT_TRUE(std::isinf(sp.dist[v]));
      } else {
        EXPECT_NEAR(sp.dist[v], bf[v], 1e-12) << "trial " << trial << " vertex " << v;
        const std::vector<int> path = sp.PathTo(v);
        for (std::size_t i = 1; i < path.size(); ++i) EXPECT_TRUE(ok[path[i - 1] * n + path[i]]);
      }
    }
    EXPECT_LT(asked, static_cast<long>(n) * n);
  }
}

TEST(Graph, HeldKarpClusterPathMatchesBruteForce) {
  // Random clusters of 1-3 nodes, asymmetric costs, some starts forbidden: the DP's path and
  // cost against every order of the clusters and every choice of node in each.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> cost(0.0, 3.0);
  for (int trial = 0; trial < 60; ++trial) {
    const int N = 1 + trial % 6;
    std::vector<int> cluster_of;
    for (int c = 0; c < N; ++c) {
      const int k = 1 + static_cast<int>(rng() % 3);
      for (int i = 0; i < k; ++i) cluster_of.push_back(c);
    }
    const int n = static_cast<int>(cluster_of.size());
    std::vector<double> first(n), arc(n * n);
    for (int v = 0; v < n; ++v) first[v] = rng() % 3 == 0 ? std::numeric_limits<double>::infinity() : cost(rng);
    for (auto& a : arc) a = cost(rng);
    const ClusterPath got = HeldKarpClusterPath(
        N, cluster_of, [&](int v) { return first[v]; }, [&](int u, int w) { return arc[u * n + w]; },
        [] { return false; });
    // brute force
    double best = std::numeric_limits<double>::infinity();
    std::vector<int> order(N);
    std::iota(order.begin(), order.end(), 0);
    std::vector<std::vector<int>> members(N);
    for (int v = 0; v < n; ++v) members[cluster_of[v]].push_back(v);
    do {
      std::vector<int> pick(N, 0);
      while (true) {
        double c = first[members[order[0]][pick[0]]];
        for (int i = 1; i < N; ++i) c += arc[members[order[i - 1]][pick[i - 1]] * n + members[order[i]][pick[i]]];
        best = std::min(best, c);
        int i = 0;
        while (i < N && ++pick[i] == static_cast<int>(members[order[i]].size())) pick[i++] = 0;
        if (i == N) break;
      }
    } while (std::next_permutation(order.begin(), order.end()));
    ASSERT_FALSE(got.stopped);
    if (std::isinf(best)) {
      EXPECT_TRUE(got.nodes.empty()) << "trial " << trial;
      continue;
    }
    ASSERT_EQ(static_cast<int>(got.nodes.size()), N) << "trial " << trial;
    EXPECT_NEAR(got.cost, best, 1e-9) << "trial " << trial;
    // the returned path is one node per cluster and costs what it says
    std::vector<int> seen(N, 0);
    double c = first[got.nodes[0]];
    for (int i = 0; i < N; ++i) {
      ++seen[cluster_of[got.nodes[i]]];
      if (i > 0) c += arc[got.nodes[i - 1] * n + got.nodes[i]];
    }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), N);
    EXPECT_NEAR(c, got.cost, 1e-9);
  }
  // A stop condition that answers true ends the search without a path (asked every 1024 subsets).
  std::vector<int> many(11);
  std::iota(many.begin(), many.end(), 0);
  const ClusterPath stopped = HeldKarpClusterPath(
      11, many, [](int) { return 0.0; }, [](int, int) { return 1.0; }, [] { return true; });
  EXPECT_TRUE(stopped.stopped);
  EXPECT_TRUE(stopped.nodes.empty());
}

}  // namespace
}  // namespace sweep::graph
