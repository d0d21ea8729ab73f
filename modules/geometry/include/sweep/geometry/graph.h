#pragma once
// The graph algorithms every stage needs, once: disjoint sets (connected pieces of meshes and
// point clouds) and Dijkstra's shortest paths over any graph given by a neighbour function
// (mesh edges, chart routing). Header-only so the inner loops inline.

#include <algorithm>
#include <cstddef>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>
#include <vector>

namespace sweep::geometry {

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

}  // namespace sweep::geometry
