// Incumbent heuristics: nearest-neighbour construction, then a local search with 2-opt
// (segment reversal through each variant's reverse), Or-opt (move 1-3 consecutive sites,
// optionally reversed) and optimal variant re-choice by a layered DP over the fixed order,
// iterated with seeded double-bridge kicks (Martin, Otto, Felten, "Large-step Markov chains
// for the TSP", Complex Systems 1991). Works for the asymmetric GTSP costs of model.h.
#include <algorithm>
#include <chrono>
#include <limits>
#include <random>

#include "sweep/mission/solve.h"

namespace sweep::mission {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

class Searcher {
 public:
  Searcher(const MissionModel& m) : m_(m) {}

  // c(a, b): a = -1 is the start; b = -1 is the end of the path (free).
  double C(int a, int b) const {
    if (b < 0) return 0;
    return a < 0 ? m_.first(b) : m_.arc(a, b);
  }
  int Rev(int v) const { return m_.variant(v).reverse; }

  void Prefix(const Plan& p) {
    const std::size_t n = p.size();
    F_.assign(n, 0);
    R_.assign(n, 0);
    bad_.assign(n, 0);
    for (std::size_t k = 1; k < n; ++k) {
      F_[k] = F_[k - 1] + m_.arc(p[k - 1], p[k]);
      const int a = Rev(p[k]), b = Rev(p[k - 1]);
      const bool ok = a >= 0 && b >= 0;
      R_[k] = R_[k - 1] + (ok ? m_.arc(a, b) : 0.0);
      bad_[k] = bad_[k - 1] + (ok ? 0 : 1);
    }
    // Single-site reversals also need a reverse variant.
    single_bad_.assign(n + 1, 0);
    for (std::size_t k = 0; k < n; ++k) single_bad_[k + 1] = single_bad_[k] + (Rev(p[k]) < 0 ? 1 : 0);
  }
  // Cost of internal arcs of p[i..j] forwards / reversed (reverse variants, reverse order).
  double Fwd(int i, int j) const { return F_[j] - F_[i]; }
  double Bwd(int i, int j) const {
    if (bad_[j] - bad_[i] > 0 || single_bad_[j + 1] - single_bad_[i] > 0) return kInf;
    return R_[j] - R_[i];
  }

  // One pass of best-improvement 2-opt per i; returns true if improved.
  bool TwoOpt(Plan& p) {
    const int n = static_cast<int>(p.size());
    bool improved = false;
    Prefix(p);
    for (int i = 0; i < n; ++i) {
      const int a = i > 0 ? p[i - 1] : -1;
      double best = -1e-10 * (1 + std::abs(F_.back()));
      int bj = -1;
      for (int j = i; j < n; ++j) {
        if (j == i && Rev(p[i]) == p[i]) continue;
        const int b = j + 1 < n ? p[j + 1] : -1;
        const double internal = Bwd(i, j);
        if (internal == kInf) continue;
        const double old_c = C(a, p[i]) + Fwd(i, j) + C(p[j], b);
        const double new_c = C(a, Rev(p[j])) + internal + C(Rev(p[i]), b);
        const double d = new_c - old_c;
        if (d < best) best = d, bj = j;
      }
      if (bj >= 0) {
        std::reverse(p.begin() + i, p.begin() + bj + 1);
        for (int k = i; k <= bj; ++k) p[k] = Rev(p[k]);
        Prefix(p);
        improved = true;
      }
    }
    return improved;
  }

  // Or-opt: move segments of length 1..3 elsewhere, optionally reversed. Best move per segment.
  bool OrOpt(Plan& p) {
    const int n = static_cast<int>(p.size());
    bool improved = false;
    Prefix(p);
    for (int L = 1; L <= 3; ++L) {
      for (int i = 0; i + L <= n; ++i) {
        const int e = i + L - 1;
        const int a = i > 0 ? p[i - 1] : -1;
        const int b = e + 1 < n ? p[e + 1] : -1;
        const double gain = C(a, p[i]) + C(p[e], b) - (b >= 0 ? C(a, b) : 0.0);
        const double fwd = Fwd(i, e), bwd = Bwd(i, e);
        double best = -1e-10 * (1 + std::abs(F_.back()));
        int bk = -2;
        bool brev = false;
        for (int k = -1; k < n; ++k) {
          if (k >= i - 1 && k <= e) continue;
          const int x = k >= 0 ? p[k] : -1;
          const int y = k + 1 < n ? p[k + 1] : -1;
          const double base = y >= 0 ? C(x, y) : 0.0;
          const double df = C(x, p[i]) + C(p[e], y) - base - gain;
          if (df < best) best = df, bk = k, brev = false;
          if (bwd != kInf) {
            const double db = C(x, Rev(p[e])) + bwd - fwd + C(Rev(p[i]), y) - base - gain;
            if (db < best) best = db, bk = k, brev = true;
          }
        }
        if (bk >= -1) {
          Plan seg(p.begin() + i, p.begin() + e + 1);
          if (brev) {
            std::reverse(seg.begin(), seg.end());
            for (int& v : seg) v = Rev(v);
          }
          Plan q;
          q.reserve(n);
          if (bk == -1) q.insert(q.end(), seg.begin(), seg.end());
          for (int k = 0; k < n; ++k) {
            if (k >= i && k <= e) continue;
            q.push_back(p[k]);
            if (k == bk) q.insert(q.end(), seg.begin(), seg.end());
          }
          p.swap(q);
          Prefix(p);
          improved = true;
        }
      }
    }
    return improved;
  }

  void Descend(Plan& p, const StopCondition& stop) {
    double cost = m_.PlanCost(p);
    for (int round = 0; round < 1000 && !stop.should_stop(); ++round) {
      bool any = TwoOpt(p);
      any = OrOpt(p) || any;
      if (m_.max_variants() > 1) {
        Plan q = OptimalVariants(m_, p);
        if (m_.PlanCost(q) < m_.PlanCost(p) - 1e-12) p.swap(q), any = true;
      }
      const double c = m_.PlanCost(p);
      if (!any || c > cost - 1e-12 * (1 + cost)) break;
      cost = c;
    }
  }

 private:
  const MissionModel& m_;
  std::vector<double> F_, R_;
  std::vector<int> bad_, single_bad_;
};

}  // namespace

Plan NearestNeighbour(const MissionModel& m) {
  const int N = m.num_sites();
  std::vector<char> done(N, 0);
  Plan p;
  int cur = -1;
  for (int step = 0; step < N; ++step) {
    int best = -1;
    double bc = kInf;
    for (int v = 0; v < m.num_variants(); ++v) {
      if (done[m.variant(v).site]) continue;
      const double c = cur < 0 ? m.first(v) : m.arc(cur, v);
      if (c < bc) bc = c, best = v;
    }
    SWEEP_CHECK(best >= 0);
    p.push_back(best);
    done[m.variant(best).site] = 1;
    cur = best;
  }
  return p;
}

Plan OptimalVariants(const MissionModel& m, const Plan& plan) {
  const std::size_t n = plan.size();
  if (n == 0) return plan;
  std::vector<std::vector<double>> dp(n);
  std::vector<std::vector<int>> par(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& vs = m.site_variants(m.variant(plan[k]).site);
    dp[k].assign(vs.size(), kInf);
    par[k].assign(vs.size(), -1);
    for (std::size_t b = 0; b < vs.size(); ++b) {
      if (k == 0) {
        dp[k][b] = m.first(vs[b]);
        continue;
      }
      const auto& us = m.site_variants(m.variant(plan[k - 1]).site);
      for (std::size_t a = 0; a < us.size(); ++a) {
        const double c = dp[k - 1][a] + m.arc(us[a], vs[b]);
        if (c < dp[k][b]) dp[k][b] = c, par[k][b] = static_cast<int>(a);
      }
    }
  }
  Plan out(n);
  int b = static_cast<int>(std::min_element(dp[n - 1].begin(), dp[n - 1].end()) - dp[n - 1].begin());
  for (std::size_t k = n; k-- > 0;) {
    out[k] = m.site_variants(m.variant(plan[k]).site)[b];
    if (k > 0) b = par[k][b];
  }
  return m.PlanCost(out) <= m.PlanCost(plan) ? out : plan;
}

Plan LocalSearch(const MissionModel& m, const Plan& initial, std::uint64_t seed, double max_seconds,
                 const StopCondition& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  Searcher s(m);
  Plan best = initial;
  s.Descend(best, stop);
  double best_cost = m.PlanCost(best);
  const int n = static_cast<int>(best.size());
  if (n < 4) {
    // Tiny: the neighbourhoods above are complete enough; nothing to kick.
    return m.PlanCost(best) <= m.PlanCost(initial) ? best : initial;
  }
  std::mt19937_64 rng(seed);
  Plan cur = best;
  double cur_cost = best_cost;
  int since_improve = 0;
  while (!stop.should_stop() && elapsed() < max_seconds) {
    // Double bridge: A B C D -> A C B D.
    std::uniform_int_distribution<int> U(1, n - 1);
    int c[3] = {U(rng), U(rng), U(rng)};
    std::sort(c, c + 3);
    if (c[0] == c[1] || c[1] == c[2]) continue;
    Plan q;
    q.reserve(n);
    q.insert(q.end(), cur.begin(), cur.begin() + c[0]);
    q.insert(q.end(), cur.begin() + c[1], cur.begin() + c[2]);
    q.insert(q.end(), cur.begin() + c[0], cur.begin() + c[1]);
    q.insert(q.end(), cur.begin() + c[2], cur.end());
    s.Descend(q, stop);
    const double qc = m.PlanCost(q);
    if (qc < cur_cost - 1e-12 * (1 + cur_cost) || (qc <= cur_cost && (rng() & 1))) {
      cur.swap(q);
      cur_cost = qc;
    }
    if (cur_cost < best_cost - 1e-12 * (1 + best_cost)) {
      best = cur, best_cost = cur_cost, since_improve = 0;
    } else if (++since_improve > 50 * n) {
      break;  // converged: long stretch without improvement
    }
    if (since_improve > 0 && since_improve % (5 * n) == 0) cur = best, cur_cost = best_cost;
  }
  return best_cost <= m.PlanCost(initial) ? best : initial;
}

}  // namespace sweep::mission
