// Held-Karp 1-tree bound with subgradient optimisation of node penalties (M. Held, R. Karp,
// "The traveling-salesman problem and minimum spanning trees", Oper. Res. 18, 1970; part II,
// Math. Prog. 1, 1971), adapted to the open path:
//   nodes: sites 0..N-1, the start D, and a terminal Z joined to every site at cost 0.
// Every open path start -> s_1 -> ... -> s_N is the tour D, s_1, ..., s_N, Z, D, i.e. a
// Hamiltonian cycle through the edge (D, Z); so every such path is a 1-tree (spanning tree on
// sites + Z, plus two edges at D) that contains (D, Z). With (D, Z) forced, the minimal 1-tree
// under penalties pi is a valid lower bound for every pi (Lagrangian relaxation of deg = 2).
// Site transit uses the model's site-level relaxation min(lb(s,t), lb(t,s)), and the in-site
// costs enter through their per-site minimum: the bound is valid for the GTSP as well.
#include <chrono>
#include <cmath>
#include <limits>

#include "sweep/mission/solve.h"

namespace sweep::mission {

double OneTreeBound(const MissionModel& m, double upper, const StopCondition& stop, double max_seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const int N = m.num_sites();
  double in_sum = 0;
  for (int s = 0; s < N; ++s) in_sum += m.site_in_lb(s);
  if (N == 1) return m.site_start_lb(0) + in_sum;
  const int n = N + 1;  // sites + Z (index N); D is handled apart
  const int Z = N;
  std::vector<float> c(static_cast<std::size_t>(n) * n, 0.0f);
  std::vector<double> cd(N);
  for (int s = 0; s < N; ++s) {
    cd[s] = m.site_start_lb(s);
    for (int t = 0; t < N; ++t)
      c[static_cast<std::size_t>(s) * n + t] =
          static_cast<float>(std::min(m.site_transit_lb(s, t), m.site_transit_lb(t, s)));
  }
  // Rounding to float could overestimate an edge: shave a relative 1e-6 and subtract a margin
  // from the final bound below, so the bound stays valid.
  for (float& x : c) x = x * (1.0f - 1e-6f);
  std::vector<double> pi(n, 0.0), key(n);
  std::vector<int> parent(n), deg(n);
  std::vector<char> in_tree(n);
  double best = 0;
  double lambda = 2.0;
  int no_improve = 0;
  const double path_upper = std::max(0.0, upper - in_sum);
  for (int it = 0; it < 100000; ++it) {
    if ((it & 7) == 0 && (stop.should_stop() || elapsed() > max_seconds)) break;
    // Prim on sites + Z with edge cost c + pi_i + pi_j.
    std::fill(in_tree.begin(), in_tree.end(), 0);
    std::fill(deg.begin(), deg.end(), 0);
    std::fill(key.begin(), key.end(), std::numeric_limits<double>::infinity());
    key[Z] = 0;
    parent[Z] = -1;
    double tree = 0;
    for (int k = 0; k < n; ++k) {
      int u = -1;
      for (int v = 0; v < n; ++v)
        if (!in_tree[v] && (u < 0 || key[v] < key[u])) u = v;
      in_tree[u] = 1;
      tree += key[u];
      if (parent[u] >= 0) ++deg[u], ++deg[parent[u]];
      const float* row = &c[static_cast<std::size_t>(u) * n];
      for (int v = 0; v < n; ++v) {
        if (in_tree[v]) continue;
        const double w = (u == Z || v == Z ? 0.0 : row[v]) + pi[u] + pi[v];
        if (w < key[v]) key[v] = w, parent[v] = u;
      }
    }
    // D's two edges: (D, Z) forced, plus the cheapest (D, s).
    int bs = 0;
    for (int s = 1; s < N; ++s)
      if (cd[s] + pi[s] < cd[bs] + pi[bs]) bs = s;
    tree += pi[Z] + cd[bs] + pi[bs];
    ++deg[Z], ++deg[bs];
    double pisum = 0;
    for (double p : pi) pisum += p;
    const double L = tree - 2 * pisum;
    if (L > best + 1e-9 * (1 + best)) best = L, no_improve = 0;
    else if (++no_improve >= 20) lambda *= 0.5, no_improve = 0;
    double g2 = 0;
    for (int v = 0; v < n; ++v) g2 += double(deg[v] - 2) * (deg[v] - 2);
    if (g2 == 0) { best = std::max(best, L); break; }  // the 1-tree is a tour: L is optimal
    if (lambda < 1e-6) break;
    const double gapv = std::max(path_upper - L, 1e-9 * (1 + std::abs(path_upper)));
    const double t = lambda * gapv / g2;
    for (int v = 0; v < n; ++v) pi[v] += t * (deg[v] - 2);
  }
  // Float arithmetic margin.
  best -= 1e-6 * std::abs(best);
  return std::max(0.0, best) + in_sum;
}

}  // namespace sweep::mission
