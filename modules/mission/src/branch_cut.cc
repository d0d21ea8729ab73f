// Branch-and-cut for the open-path GTSP of model.h over CBC's C++ API, with generalised
// subtour elimination constraints separated lazily (Dantzig, Fulkerson, Johnson, "Solution of
// a large-scale traveling-salesman problem", Oper. Res. 1954; for the GTSP: Fischetti,
// Salazar-Gonzalez, Toth, "A branch-and-cut algorithm for the symmetric generalized TSP",
// Oper. Res. 1997, in the directed form).
//
// Formulation (V variants, depot d = the start, open path = a tour through d whose return
// arcs cost 0):
//   min sum c_a x_a
//   in-degree of every site = 1          sum_{a: head(a) in site t} x_a = 1
//   flow conservation per variant        x(delta^-(v)) - x(delta^+(v)) = 0
//   depot leaves once                    sum_{v} x_{d v} = 1
//   GSEC for every site set S            x(delta^-(S)) >= 1      (lazy)
//   x binary.
// CBC setup for lazy constraints (docs/design.md#facts): OsiBabSolver solver type 4,
// the cut generator runs normally and at every new solution and must be called again, a
// feasibility object that returns `mode`, special option 4, no strong branching. Every
// solution CBC returns is re-checked here (CheckArcSolution).
#include <CbcModel.hpp>
#include <CbcCutGenerator.hpp>
#include <CbcEventHandler.hpp>
#include <CbcFeasibilityBase.hpp>
#include <CbcModel.hpp>
#include <CglCutGenerator.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiAuxInfo.hpp>
#include <OsiClpSolverInterface.hpp>
#include <OsiCuts.hpp>
#include <OsiRowCut.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <set>

#include "sweep/core/log.h"
#include "sweep/mission/solve.h"

namespace sweep::mission {
namespace {

using Arc = std::pair<int, int>;  // (tail, head); -1 = depot

struct Shared {
  const MissionModel* model = nullptr;
  const std::vector<Arc>* arcs = nullptr;
  int cuts = 0;
  std::set<std::vector<char>> seen;  // site sets already cut (dedupe)
  StopCondition stop;
  ProgressFn progress;
  std::chrono::steady_clock::time_point t0;
  double last_report = -1;
  CbcModel* cbc = nullptr;  // to end the root cut loop on cancel (no events fire there)
};

int SiteOf(const MissionModel& m, int v) { return v < 0 ? m.num_sites() : m.variant(v).site; }

// Dense max-flow (Edmonds-Karp) on the site graph, stopped once `enough` flow is pushed.
// Returns the flow value; `reach` = nodes reachable from s in the residual graph at the end.
double MaxFlow(std::vector<double> cap, int n, int s, int t, double enough, std::vector<char>* reach) {
  double flow = 0;
  std::vector<int> prev(n);
  for (;;) {
    std::fill(prev.begin(), prev.end(), -1);
    prev[s] = s;
    std::vector<int> q{s};
    for (std::size_t h = 0; h < q.size() && prev[t] < 0; ++h) {
      const int u = q[h];
      for (int v = 0; v < n; ++v)
        if (prev[v] < 0 && cap[u * n + v] > 1e-9) prev[v] = u, q.push_back(v);
    }
    if (prev[t] < 0 || flow >= enough) break;
    double aug = std::numeric_limits<double>::infinity();
    for (int v = t; v != s; v = prev[v]) aug = std::min(aug, cap[prev[v] * n + v]);
    for (int v = t; v != s; v = prev[v]) cap[prev[v] * n + v] -= aug, cap[v * n + prev[v]] += aug;
    flow += aug;
  }
  reach->assign(n, 0);
  for (int v = 0; v < n; ++v) (*reach)[v] = prev[v] >= 0;
  return flow;
}

class SubtourCuts : public CglCutGenerator {
 public:
  explicit SubtourCuts(Shared* sh) : sh_(sh) {}
  CglCutGenerator* clone() const override { return new SubtourCuts(*this); }
  bool needsOptimalBasis() const override { return false; }

  void generateCuts(const OsiSolverInterface& si, OsiCuts& cs, const CglTreeInfo /*info*/) override {
    // On cancel or deadline: keep cutting off subtours of integer points (they must never be
    // accepted) but stop the fractional separation, so the root cut loop ends (no events fire
    // there) and the event handler stops CBC at its first node.
    const bool stopping = sh_->stop.should_stop();
    if (sh_->cbc && stopping) {
      sh_->cbc->setMaximumSeconds(1e-3);
      sh_->cbc->sayEventHappened();
    }
    const MissionModel& m = *sh_->model;
    const auto& arcs = *sh_->arcs;
    const double* x = si.getColSolution();
    const int N = m.num_sites();
    const int n = N + 1;  // sites + depot (index N)
    std::vector<double> cap(static_cast<std::size_t>(n) * n, 0.0);
    for (std::size_t a = 0; a < arcs.size(); ++a)
      if (x[a] > 1e-9) cap[SiteOf(m, arcs[a].first) * n + SiteOf(m, arcs[a].second)] += x[a];
    int added = 0;
    // 1) Weak components of the support graph: each one without the depot is a violated set.
    std::vector<int> comp(n, -1);
    int nc = 0;
    for (int r = 0; r < n; ++r) {
      if (comp[r] >= 0) continue;
      std::vector<int> st{r};
      comp[r] = nc;
      while (!st.empty()) {
        const int u = st.back();
        st.pop_back();
        for (int v = 0; v < n; ++v)
          if (comp[v] < 0 && (cap[u * n + v] > 1e-6 || cap[v * n + u] > 1e-6)) comp[v] = nc, st.push_back(v);
      }
      ++nc;
    }
    if (nc > 1) {
      for (int c = 0; c < nc; ++c) {
        if (c == comp[N]) continue;
        std::vector<char> S(N, 0);
        for (int s = 0; s < N; ++s) S[s] = comp[s] == c;
        added += AddCut(S, cs);
      }
    }
    // 2) Fractional: max-flow from the depot to every site; a min cut below 1 is violated.
    if (added == 0 && !stopping) {
      std::vector<char> covered(N, 0), reach;
      for (int t = 0; t < N; ++t) {
        if (covered[t]) continue;
        const double f = MaxFlow(cap, n, N, t, 1.0 - 1e-6, &reach);
        if (f < 1.0 - 1e-6) {
          std::vector<char> S(N, 0);
          for (int s = 0; s < N; ++s) S[s] = !reach[s], covered[s] |= S[s];
          added += AddCut(S, cs);
        }
      }
    }
  }

 private:
  int AddCut(const std::vector<char>& S, OsiCuts& cs) {
    const MissionModel& m = *sh_->model;
    const auto& arcs = *sh_->arcs;
    std::vector<int> idx;
    for (std::size_t a = 0; a < arcs.size(); ++a) {
      const int h = arcs[a].second;
      if (h < 0 || !S[m.variant(h).site]) continue;
      const int t = arcs[a].first;
      if (t >= 0 && S[m.variant(t).site]) continue;
      idx.push_back(static_cast<int>(a));
    }
    if (idx.empty()) return 0;
    sh_->seen.insert(S);
    std::vector<double> one(idx.size(), 1.0);
    OsiRowCut rc;
    rc.setRow(static_cast<int>(idx.size()), idx.data(), one.data());
    rc.setLb(1.0);
    rc.setUb(COIN_DBL_MAX);
    rc.setGloballyValid(true);
    cs.insert(rc);
    ++sh_->cuts;
    return 1;
  }
  Shared* sh_;
};

class ReturnMode : public CbcFeasibilityBase {
 public:
  int feasible(CbcModel*, int mode) override { return mode; }
  CbcFeasibilityBase* clone() const override { return new ReturnMode(*this); }
};

class Events : public CbcEventHandler {
 public:
  explicit Events(Shared* sh) : sh_(sh) {}
  CbcEventHandler* clone() const override { return new Events(*this); }
  CbcAction event(CbcEvent which) override {
    if (sh_->stop.should_stop()) return stop;
    if (sh_->progress && (which == node || which == solution) && model_) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - sh_->t0).count();
      if (which == solution || el - sh_->last_report > 0.2) {
        sh_->last_report = el;
        SolveProgress p;
        p.incumbent = model_->getObjValue();
        p.lower_bound = std::min(p.incumbent, model_->getBestPossibleObjValue());
        p.gap = p.incumbent != 0 ? std::abs(p.incumbent - p.lower_bound) / std::abs(p.incumbent) : 0;
        p.elapsed_s = el;
        if (p.incumbent < 1e49) sh_->progress(p);
      }
    }
    return noAction;
  }

 private:
  Shared* sh_;
};

std::vector<Arc> BuildArcs(const MissionModel& m) {
  std::vector<Arc> arcs;
  const int V = m.num_variants();
  for (int v = 0; v < V; ++v) arcs.push_back({-1, v});
  for (int v = 0; v < V; ++v) arcs.push_back({v, -1});
  for (int u = 0; u < V; ++u)
    for (int v = 0; v < V; ++v)
      if (m.variant(u).site != m.variant(v).site) arcs.push_back({u, v});
  return arcs;
}

}  // namespace

std::string CheckArcSolution(const MissionModel& m, const std::vector<Arc>& arcs, const std::vector<double>& x,
                             Plan* plan) {
  if (x.size() != arcs.size()) return "solution size does not match the arcs";
  const int V = m.num_variants();
  std::vector<int> succ(V + 1, -2), indeg(V + 1, 0);  // index V = depot
  auto id = [&](int v) { return v < 0 ? V : v; };
  for (std::size_t a = 0; a < arcs.size(); ++a) {
    if (std::abs(x[a] - std::round(x[a])) > 1e-6) return fmt::format("arc {} is fractional ({})", a, x[a]);
    if (x[a] < 0.5) continue;
    const int t = id(arcs[a].first), h = id(arcs[a].second);
    if (succ[t] != -2) return fmt::format("node {} has two successors", t);
    succ[t] = h;
    ++indeg[h];
  }
  Plan p;
  std::vector<char> site_seen(m.num_sites(), 0);
  int cur = succ[V];
  while (cur >= 0 && cur != V) {
    if (static_cast<int>(p.size()) > V) return "cycle without the depot";
    if (site_seen[m.variant(cur).site]) return fmt::format("site {} visited twice", m.variant(cur).site);
    site_seen[m.variant(cur).site] = 1;
    p.push_back(cur);
    cur = succ[cur];
  }
  if (cur != V) return "the path from the depot does not return";
  if (static_cast<int>(p.size()) != m.num_sites()) {
    return fmt::format("subtour: the path from the start visits {} of {} sites", p.size(), m.num_sites());
  }
  for (int v = 0; v < V; ++v)
    if (succ[v] != -2 && !site_seen[m.variant(v).site]) return "subtour: arcs outside the path";
  if (plan) *plan = p;
  return "";
}

Expected<SolveResult> SolveBranchAndCut(const MissionModel& m, const Plan& incumbent, const StopCondition& stop,
                                        const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int N = m.num_sites();
  const int V = m.num_variants();
  if (N < 2) return SolveHeldKarp(m, stop);
  const std::vector<Arc> arcs = BuildArcs(m);
  const int ncol = static_cast<int>(arcs.size());
  std::vector<double> obj(ncol), lo(ncol, 0.0), hi(ncol, 1.0);
  const int nrow = N + V + 1;
  std::vector<double> rlo(nrow), rhi(nrow);
  for (int r = 0; r < N; ++r) rlo[r] = rhi[r] = 1.0;
  for (int r = N; r < N + V; ++r) rlo[r] = rhi[r] = 0.0;
  rlo[N + V] = rhi[N + V] = 1.0;
  // Triplets, built once (appending columns one by one re-allocates quadratically).
  std::vector<int> ri, ci;
  std::vector<double> el;
  ri.reserve(3 * static_cast<std::size_t>(ncol)), ci.reserve(3 * static_cast<std::size_t>(ncol)),
      el.reserve(3 * static_cast<std::size_t>(ncol));
  const auto put = [&](int r, int c, double v) { ri.push_back(r), ci.push_back(c), el.push_back(v); };
  for (int a = 0; a < ncol; ++a) {
    const auto [t, h] = arcs[a];
    obj[a] = t < 0 ? m.first(h) : (h < 0 ? 0.0 : m.arc(t, h));
    if (h >= 0) put(m.variant(h).site, a, 1.0), put(N + h, a, 1.0);
    if (t >= 0) put(N + t, a, -1.0);
    else put(N + V, a, 1.0);
  }
  CoinPackedMatrix A(true, ri.data(), ci.data(), el.data(), static_cast<CoinBigIndex>(el.size()));
  A.setDimensions(nrow, ncol);
  if (stop.should_stop()) return Expected<SolveResult>(Status::kCancelled, "branch-and-cut: stopped before the LP");
  OsiClpSolverInterface solver;
  solver.messageHandler()->setLogLevel(0);
  solver.loadProblem(A, lo.data(), hi.data(), obj.data(), rlo.data(), rhi.data());
  for (int a = 0; a < ncol; ++a) solver.setInteger(a);

  Shared sh;
  sh.model = &m;
  sh.arcs = &arcs;
  sh.stop = stop;
  sh.progress = progress;
  sh.t0 = t0;

  CbcModel model(solver);
  sh.cbc = &model;
  model.setLogLevel(0);
  model.messageHandler()->setLogLevel(0);
  OsiBabSolver bab(4);
  model.passInSolverCharacteristics(&bab);
  SubtourCuts gen(&sh);
  model.addCutGenerator(&gen, 1, "gsec", /*normal=*/true, /*atSolution=*/true);
  model.cutGenerator(0)->setMustCallAgain(true);
  ReturnMode feas;
  model.setProblemFeasibility(feas);
  model.setSpecialOptions(model.specialOptions() | 4);
  model.setNumberStrong(0);
  model.setNumberBeforeTrust(0);
  model.setMaximumCutPassesAtRoot(-1000);  // negative: keep going while the bound moves
  model.setMaximumCutPasses(50);
  model.setAllowableGap(1e-9);
  model.setAllowableFractionGap(1e-10);
  model.setIntegerTolerance(1e-7);
  const double remaining = stop.deadline.remaining_s();
  model.setMaximumSeconds(std::max(0.01, std::min(remaining, 1e7)));
  Events ev(&sh);
  model.passInEventHandler(&ev);

  double inc_cost = std::numeric_limits<double>::infinity();
  std::vector<double> inc_x;
  if (!incumbent.empty() && m.CheckPlan(incumbent).empty()) {
    inc_x.assign(ncol, 0.0);
    // Map the plan onto arc columns.
    std::vector<int> col_of(static_cast<std::size_t>(V + 1) * (V + 1), -1);
    for (int a = 0; a < ncol; ++a) {
      const int t = arcs[a].first < 0 ? V : arcs[a].first, h = arcs[a].second < 0 ? V : arcs[a].second;
      col_of[static_cast<std::size_t>(t) * (V + 1) + h] = a;
    }
    int prev = V;
    for (int v : incumbent) inc_x[col_of[static_cast<std::size_t>(prev) * (V + 1) + v]] = 1.0, prev = v;
    inc_x[col_of[static_cast<std::size_t>(prev) * (V + 1) + V]] = 1.0;
    inc_cost = m.PlanCost(incumbent);
    model.setBestSolution(inc_x.data(), ncol, inc_cost, false);
  }
  model.branchAndBound();

  SolveResult r;
  r.method = r.bound_method = "branch-and-cut";
  r.bc_nodes = model.getNodeCount();
  r.bc_cuts = sh.cuts;
  Plan best;
  bool cbc_valid = true;
  if (model.bestSolution()) {
    std::vector<double> x(model.bestSolution(), model.bestSolution() + ncol);
    const std::string why = CheckArcSolution(m, arcs, x, &best);
    if (!why.empty()) {
      log::Warn("branch-and-cut: CBC returned an invalid tour ({}); keeping the incumbent", why);
      best.clear();
      cbc_valid = false;
    }
  }
  if (best.empty() || (!incumbent.empty() && m.PlanCost(incumbent) < m.PlanCost(best))) {
    best = incumbent;
    if (!best.empty()) r.method = "local-search";
  }
  if (best.empty()) return Expected<SolveResult>(Status::kTimeLimit, "branch-and-cut: no plan before the limit");
  const std::string problem = m.CheckPlan(best);
  SWEEP_CHECK_MSG(problem.empty(), problem);
  r.plan = best;
  r.cost = m.PlanCost(best);
  const bool proven = cbc_valid && model.isProvenOptimal() && !model.isSecondsLimitReached() && !stop.should_stop();
  double bound = model.getBestPossibleObjValue();
  if (proven) bound = std::max(bound, model.getObjValue());
  if (!std::isfinite(bound) || bound > r.cost) bound = proven ? r.cost : std::min(bound, r.cost);
  r.lower_bound = std::max(0.0, bound);
  r.optimal = proven && r.gap() <= 1e-9;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sweep::mission
