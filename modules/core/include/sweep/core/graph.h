#pragma once
// The graph algorithms every stage needs, once: disjoint sets (connected pieces of meshes and
// point clouds), Dijkstra's shortest paths over any graph given by a neighbour function
// (mesh edges, chart routing) and Held-Karp's dynamic programme for the shortest open path
// through clusters of nodes (the mission's surfaces and their path variants, a chart's sweep
// cells and their corners). Header-only so the inner loops inline.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>
#include <vector>

namespace sweep::graph {

/// Disjoint sets over 0..n-1: path halving, union by size.
class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n), size_(n, 1) { std::iota(parent_.begin(), parent_.end(), 0); }
  /// The representative of x's set.
  int Find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  /// Joins the sets of a and b; true when they were apart.
  bool Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return false;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
    return true;
  }
  /// The number of elements in x's set.
  int Size(int x) { return size_[Find(x)]; }

 private:
  std::vector<int> parent_, size_;
};

/// Distances and predecessors from Dijkstra's search; `reached` is the vertex the search
/// stopped at (-1 when it ran out of vertices).
struct ShortestPaths {
  std::vector<double> dist;
  std::vector<int> prev;
  int reached = -1;
  /// The vertex path from a source to `v` (empty when v was not reached).
  std::vector<int> PathTo(int v) const {
    if (v < 0 || !(dist[v] < std::numeric_limits<double>::infinity())) return {};
    std::vector<int> path{v};
    while (prev[path.back()] >= 0) path.push_back(prev[path.back()]);
    std::reverse(path.begin(), path.end());
    return path;
  }
};

/// Dijkstra from `sources` (distance 0) over n vertices. `neighbours(v, relax)` calls
/// relax(w, length) for each edge v -> w (length >= 0), or relax(w, length, valid) for an edge
/// that exists only if valid() (asked only when the edge would shorten w's distance: a
/// visibility graph tests visibility on demand); the search stops at the first vertex settled
/// for which `stop(v, dist)` is true (then `reached` = v). Lazy deletion: a vertex is settled
/// when popped with its current distance.
template <typename Neighbours, typename Stop>
ShortestPaths Dijkstra(std::size_t n, const std::vector<int>& sources, Neighbours&& neighbours, Stop&& stop) {
  ShortestPaths sp;
  sp.dist.assign(n, std::numeric_limits<double>::infinity());
  sp.prev.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> pq;
  for (const int s : sources) {
    sp.dist[s] = 0;
    pq.push({0.0, s});
  }
  while (!pq.empty()) {
    const double d = pq.top().first;  // (no structured binding: clang 14 cannot capture one)
    const int v = pq.top().second;
    pq.pop();
    if (d > sp.dist[v]) continue;
    if (stop(v, d)) {
      sp.reached = v;
      break;
    }
    neighbours(v, [&](int w, double length, auto&&... valid) {
      const double nd = d + length;
      if (!(nd < sp.dist[w])) return;
      if constexpr (sizeof...(valid) > 0) {
        if (!(valid() && ...)) return;
      }
      sp.dist[w] = nd;
      sp.prev[w] = v;
      pq.push({nd, w});
    });
  }
  return sp;
}

/// Dijkstra over the whole graph (no early stop).
template <typename Neighbours>
ShortestPaths Dijkstra(std::size_t n, const std::vector<int>& sources, Neighbours&& neighbours) {
  return Dijkstra(n, sources, std::forward<Neighbours>(neighbours), [](int, double) { return false; });
}

/// The shortest open path that visits exactly one node of each of `num_clusters` clusters
/// (generalised TSP), by Held-Karp's dynamic programme over (clusters visited, last node)
/// (R. Bellman, J. ACM 1962; M. Held, R. Karp, J. SIAM 1962), exact. Nodes are 0..n-1 with
/// `cluster_of[v]` in [0, num_clusters); the path costs first(v0) + arc(v0, v1) + ... where
/// first(v) is the cost of starting at v (infinity: not allowed) and arc(u, w) that of going
/// on from u to w (a node's own cost belongs in the arcs into it and in first). Time
/// O(2^N n^2), memory 2^N n doubles: the caller bounds N. `stop()` is asked every 1024 subsets;
/// when it says true the search ends without a path. Returns the nodes in order and the cost
/// (empty with infinite cost when no path is allowed).
struct ClusterPath {
  std::vector<int> nodes;
  double cost = std::numeric_limits<double>::infinity();
  bool stopped = false;
};

template <typename First, typename Arc, typename Stop>
ClusterPath HeldKarpClusterPath(int num_clusters, const std::vector<int>& cluster_of, First&& first, Arc&& arc,
                                Stop&& stop) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  ClusterPath out;
  const int n = static_cast<int>(cluster_of.size());
  if (num_clusters <= 0 || n == 0) return out;
  std::vector<std::vector<int>> members(num_clusters);
  for (int v = 0; v < n; ++v) members[cluster_of[v]].push_back(v);
  const std::size_t num_masks = std::size_t{1} << num_clusters;
  std::vector<double> dp(num_masks * n, kInf);
  auto at = [&](std::size_t mask, int v) -> double& { return dp[mask * n + v]; };
  for (int v = 0; v < n; ++v) at(std::size_t{1} << cluster_of[v], v) = first(v);
  for (std::size_t mask = 1; mask < num_masks; ++mask) {
    if ((mask & 1023) == 0 && stop()) {
      out.stopped = true;
      return out;
    }
    for (int u = 0; u < n; ++u) {
      const double cu = at(mask, u);
      if (cu == kInf) continue;
      for (int t = 0; t < num_clusters; ++t) {
        if (mask & (std::size_t{1} << t)) continue;
        const std::size_t next = mask | (std::size_t{1} << t);
        for (const int w : members[t]) {
          const double c = cu + arc(u, w);
          double& e = at(next, w);
          if (c < e) e = c;
        }
      }
    }
  }
  const std::size_t full = num_masks - 1;
  int best = -1;
  for (int v = 0; v < n; ++v) {
    if (at(full, v) < kInf && (best < 0 || at(full, v) < at(full, best))) best = v;
  }
  if (best < 0) return out;
  // Back along the table by recomputation (no parent table: half the memory).
  std::vector<int> rev{best};
  std::size_t mask = full;
  int v = best;
  while (mask != (std::size_t{1} << cluster_of[v])) {
    const std::size_t prev = mask ^ (std::size_t{1} << cluster_of[v]);
    int arg = -1;
    double err = kInf;
    for (int u = 0; u < n; ++u) {
      const double cu = at(prev, u);
      if (cu == kInf) continue;
      const double e = std::abs(cu + arc(u, v) - at(mask, v));
      if (e < err) err = e, arg = u;
    }
    if (arg < 0) return out;  // cannot happen: every finite entry has a predecessor
    rev.push_back(arg);
    mask = prev;
    v = arg;
  }
  out.nodes.assign(rev.rbegin(), rev.rend());
  out.cost = at(full, best);
  return out;
}

}  // namespace sweep::graph
