// Iterated 2-opt + Or-opt with neighbour lists and don't-look bits for large symmetric
// one-variant models (the transit objective): the open path from the start is the closed
// tour D, s_1, ..., s_N, Z, D on N + 2 nodes, with the edge (D, Z) fixed by a large negative
// cost and Z joined to every site at cost 0. Kicks are segment-local double bridges (Martin,
// Otto, Felten, Complex Systems 1991; neighbour lists and don't-look bits: Bentley, "Fast
// algorithms for geometric traveling salesman problems", ORSA J. Computing 1992).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <deque>
#include <random>

#include "sweep/mission/solve.h"

namespace sweep::mission {
namespace {

class Ils {
 public:
  Ils(const MissionModel& m, int k) : N_(m.num_sites()), n_(N_ + 2), D_(N_), Z_(N_ + 1) {
    c_.assign(static_cast<std::size_t>(n_) * n_, 0.0);
    for (int s = 0; s < N_; ++s) {
      for (int t = 0; t < N_; ++t) c_[Idx(s, t)] = m.site_transit_lb(s, t);
      c_[Idx(s, D_)] = c_[Idx(D_, s)] = m.site_start_lb(s);
      c_[Idx(s, Z_)] = c_[Idx(Z_, s)] = 0;
    }
    double maxc = 0;
    for (double x : c_) maxc = std::max(maxc, x);
    big_ = 10 * (maxc * n_ + 1);
    c_[Idx(D_, Z_)] = c_[Idx(Z_, D_)] = -big_;
    eps_ = 1e-10 * (1 + maxc);
    nbr_.assign(n_, {});
    std::vector<int> order(n_);
    for (int a = 0; a < n_; ++a) {
      order.resize(n_);
      std::iota(order.begin(), order.end(), 0);
      order.erase(order.begin() + a);
      const int kk = std::min<int>(k, static_cast<int>(order.size()));
      std::partial_sort(order.begin(), order.begin() + kk, order.end(),
                        [&](int x, int y) { return C(a, x) < C(a, y); });
      nbr_[a].assign(order.begin(), order.begin() + kk);
    }
  }

  double C(int a, int b) const { return c_[Idx(a, b)]; }

  void SetPlan(const MissionModel& m, const Plan& p) {
    t_.clear();
    t_.push_back(D_);
    for (int v : p) t_.push_back(m.variant(v).site);
    t_.push_back(Z_);
    pos_.assign(n_, 0);
    for (int i = 0; i < n_; ++i) pos_[t_[i]] = i;
    cost_ = TourCost();
  }
  Plan GetPlan(const MissionModel& m) const {
    const int d = pos_[D_];
    const bool fwd_z = t_[(d + 1) % n_] == Z_;  // then the path runs backwards from D
    Plan p;
    for (int k = 1; k <= N_; ++k) {
      const int node = fwd_z ? t_[(d - k + n_) % n_] : t_[(d + k) % n_];
      p.push_back(m.site_variants(node)[0]);
    }
    return p;
  }
  double TourCost() const {
    double s = 0;
    for (int i = 0; i < n_; ++i) s += C(t_[i], t_[(i + 1) % n_]);
    return s;
  }
  double cost() const { return cost_; }

  int Succ(int a) const { return t_[(pos_[a] + 1) % n_]; }
  int Pred(int a) const { return t_[(pos_[a] - 1 + n_) % n_]; }

  // Reverses the tour between positions i and j (inclusive, circular), or its complement.
  void Reverse(int i, int j) {
    int len = ((j - i + n_) % n_) + 1;
    if (2 * len > n_) {
      const int ni = (j + 1) % n_, nj = (i - 1 + n_) % n_;
      i = ni, j = nj, len = n_ - len;
    }
    for (int k = 0; k < len / 2; ++k) {
      std::swap(t_[i], t_[j]);
      pos_[t_[i]] = i, pos_[t_[j]] = j;
      i = (i + 1) % n_, j = (j - 1 + n_) % n_;
    }
  }

  void Push(int a) {
    if (!queued_[a]) queued_[a] = 1, queue_.push_back(a);
  }

  bool TwoOpt(int a) {
    for (int dir = 0; dir < 2; ++dir) {
      const int b = dir == 0 ? Succ(a) : Pred(a);
      const double dab = C(a, b);
      for (int c : nbr_[a]) {
        if (dab - C(a, c) <= eps_) break;
        const int d = dir == 0 ? Succ(c) : Pred(c);
        if (c == b || d == a) continue;
        const double delta = C(a, c) + C(b, d) - dab - C(c, d);
        if (delta < -eps_) {
          if (dir == 0) Reverse(pos_[b], pos_[c]);
          else Reverse(pos_[c], pos_[b]);
          cost_ += delta;
          Push(a), Push(b), Push(c), Push(d);
          return true;
        }
      }
    }
    return false;
  }

  bool OrOpt(int a) {
    for (int L = 1; L <= 3; ++L) {
      const int s1 = a, s2 = t_[(pos_[a] + L - 1) % n_];
      const int p = Pred(s1), nx = Succ(s2);
      if (p == s2 || nx == s1 || nx == p) return false;
      const double g = C(p, s1) + C(s2, nx) - C(p, nx);
      if (g <= eps_) continue;
      auto in_seg = [&](int x) { return ((pos_[x] - pos_[s1] + n_) % n_) < L; };
      for (int end = 0; end < 2; ++end) {
        const int e = end == 0 ? s1 : s2;
        for (int c : nbr_[e]) {
          if (C(e, c) >= g) break;
          if (in_seg(c)) continue;
          for (int side = 0; side < 2; ++side) {
            const int x = side == 0 ? c : Pred(c), y = side == 0 ? Succ(c) : c;
            if (in_seg(x) || in_seg(y)) continue;
            if (x == p && y == s1) continue;
            const double base = C(x, y);
            const double add_f = C(x, s1) + C(s2, y) - base, add_r = C(x, s2) + C(s1, y) - base;
            const bool rev = add_r < add_f;
            const double add = rev ? add_r : add_f;
            if (add < g - eps_) {
              Move(s1, L, x, rev);
              cost_ += add - g;
              Push(p), Push(nx), Push(x), Push(y), Push(s1), Push(s2);
              return true;
            }
          }
        }
      }
    }
    return false;
  }

  // Moves the segment of L nodes starting at s1 to between x and Succ(x) (after removal).
  void Move(int s1, int L, int x, bool rev) {
    std::vector<int> seg, rest;
    const int p0 = pos_[s1];
    for (int k = 0; k < L; ++k) seg.push_back(t_[(p0 + k) % n_]);
    if (rev) std::reverse(seg.begin(), seg.end());
    for (int k = L; k < n_; ++k) rest.push_back(t_[(p0 + k) % n_]);
    t_.clear();
    for (int v : rest) {
      t_.push_back(v);
      if (v == x) t_.insert(t_.end(), seg.begin(), seg.end());
    }
    for (int i = 0; i < n_; ++i) pos_[t_[i]] = i;
  }

  void Descend(const StopCondition& stop) {
    int steps = 0;
    while (!queue_.empty()) {
      if ((++steps & 255) == 0 && stop.should_stop()) break;
      const int a = queue_.front();
      queue_.pop_front();
      queued_[a] = 0;
      if (TwoOpt(a) || OrOpt(a)) Push(a);
    }
    queue_.clear();
    std::fill(queued_.begin(), queued_.end(), 0);
  }

  void DescendAll(const StopCondition& stop) {
    queued_.assign(n_, 0);
    for (int a = 0; a < n_; ++a) Push(a);
    Descend(stop);
  }

  // Segment-local double bridge: positions i < j < k < l within a window; A B C D -> A C B D.
  void Kick(std::mt19937_64& rng) {
    const int W = std::min(n_ - 1, 50);
    std::uniform_int_distribution<int> S(0, n_ - 1), U(1, W - 1);
    const int s = S(rng);
    int q[3] = {U(rng), U(rng), U(rng)};
    std::sort(q, q + 3);
    if (q[0] == q[1] || q[1] == q[2]) return;
    // Rotate positions s+1 .. s+q[2] so that [s+q0+1 .. s+q1] and [s+q1+1 .. s+q2] swap.
    std::vector<int> w;
    for (int k = 1; k <= q[2]; ++k) w.push_back(t_[(s + k) % n_]);
    const int a = t_[s], e = t_[(s + q[2] + 1) % n_];
    std::rotate(w.begin() + q[0], w.begin() + q[1], w.end());
    const double before = SegCost(s, q[2] + 1);
    for (int k = 1; k <= q[2]; ++k) {
      t_[(s + k) % n_] = w[k - 1];
      pos_[w[k - 1]] = (s + k) % n_;
    }
    const double after = SegCost(s, q[2] + 1);
    cost_ += after - before;
    Push(a), Push(e);
    for (int k : {q[0], q[0] + 1, q[1], q[1] + 1, q[2]}) Push(t_[(s + k) % n_]);
  }
  // Cost of the edges from position s over `len` steps, computed on the current tour.
  double SegCost(int s, int len) const {
    double c = 0;
    for (int k = 0; k < len; ++k) c += C(t_[(s + k) % n_], t_[(s + k + 1) % n_]);
    return c;
  }

  std::vector<int> t_, pos_;
  std::vector<char> queued_;
  std::deque<int> queue_;
  double cost_ = 0;

 private:
  std::size_t Idx(int a, int b) const { return static_cast<std::size_t>(a) * n_ + b; }
  int N_, n_, D_, Z_;
  double big_ = 0, eps_ = 0;
  std::vector<double> c_;
  std::vector<std::vector<int>> nbr_;
};

}  // namespace

bool FastIlsApplies(const MissionModel& m) {
  if (m.max_variants() != 1 || !m.site_lb_symmetric() || m.num_sites() < 8) return false;
  for (int s = 0; s < m.num_sites(); ++s)
    if (m.site_in_lb(s) != 0) return false;
  return true;
}

Plan FastIls(const MissionModel& m, const Plan& initial, std::uint64_t seed, double max_seconds,
             const StopCondition& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  Ils ils(m, 10);
  ils.SetPlan(m, initial);
  ils.DescendAll(stop);
  std::vector<int> best_t = ils.t_, best_pos = ils.pos_;
  double best = ils.cost();
  std::mt19937_64 rng(seed);
  long long it = 0;
  while ((it & 63) != 0 || (!stop.should_stop() && elapsed() < max_seconds)) {
    ++it;
    ils.Kick(rng);
    ils.Descend(stop);
    if (ils.cost() < best - 1e-12 * (1 + std::abs(best))) {
      best = ils.cost(), best_t = ils.t_, best_pos = ils.pos_;
    } else if (ils.cost() > best + 1e-12 * (1 + std::abs(best))) {
      ils.t_ = best_t, ils.pos_ = best_pos, ils.cost_ = best;
    }
  }
  ils.t_ = best_t, ils.pos_ = best_pos;
  const Plan p = ils.GetPlan(m);
  return m.CheckPlan(p).empty() && m.PlanCost(p) <= m.PlanCost(initial) ? p : initial;
}

}  // namespace sweep::mission
