#include "sweep/mission/paper_milp.h"

#include <CbcModel.hpp>
#include <CbcEventHandler.hpp>
#include <CbcSolver.hpp>
#include <CoinPackedMatrix.hpp>
#include <OsiClpSolverInterface.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "sweep/core/check.h"

namespace sweep::mission {
namespace {

struct HalfSpace {
  Point3 a;
  double b;  // a . p <= b
};

Point3 Sub(const Point3& p, const Point3& q) { return {p[0] - q[0], p[1] - q[1], p[2] - q[2]}; }
double Dot(const Point3& p, const Point3& q) { return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]; }
Point3 Cross(const Point3& p, const Point3& q) {
  return {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
}
Point3 Scale(const Point3& p, double s) { return {p[0] * s, p[1] * s, p[2] * s}; }

// Half-spaces of the convex hull of a planar vertex set: the plane (both signs) and the
// edges of the 2D hull (Andrew's monotone chain).
Expected<std::vector<HalfSpace>> HullHalfSpaces(const ConvexSite& site, double tol, int index) {
  const auto& v = site.vertices;
  if (v.size() < 3) return Expected<std::vector<HalfSpace>>(Status::kInvalidArgument,
                                                            fmt::format("paper-milp: site {} has < 3 vertices", index));
  Point3 c{0, 0, 0};
  for (const auto& p : v) c = {c[0] + p[0], c[1] + p[1], c[2] + p[2]};
  c = Scale(c, 1.0 / v.size());
  // Newell's normal (vertices in polygon order); fall back to the largest cross product.
  Point3 n{0, 0, 0};
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Point3& p = v[i];
    const Point3& q = v[(i + 1) % v.size()];
    n[0] += (p[1] - q[1]) * (p[2] + q[2]);
    n[1] += (p[2] - q[2]) * (p[0] + q[0]);
    n[2] += (p[0] - q[0]) * (p[1] + q[1]);
  }
  double nn = std::sqrt(Dot(n, n));
  if (nn < 1e-15) return Expected<std::vector<HalfSpace>>(Status::kInvalidArgument,
                                                          fmt::format("paper-milp: site {} is degenerate", index));
  n = Scale(n, 1.0 / nn);
  double extent = 0;
  for (const auto& p : v) extent = std::max(extent, std::sqrt(Dot(Sub(p, c), Sub(p, c))));
  for (const auto& p : v)
    if (std::abs(Dot(n, Sub(p, c))) > tol * std::max(1.0, extent))
      return Expected<std::vector<HalfSpace>>(Status::kInvalidArgument,
                                              fmt::format("paper-milp: site {} is not planar", index));
  Point3 u = Sub(v[0], c);
  u = Sub(u, Scale(n, Dot(n, u)));
  double un = std::sqrt(Dot(u, u));
  if (un < 1e-15) u = Sub(v[1], c), u = Sub(u, Scale(n, Dot(n, u))), un = std::sqrt(Dot(u, u));
  u = Scale(u, 1.0 / un);
  const Point3 w = Cross(n, u);
  std::vector<std::pair<double, double>> q;
  for (const auto& p : v) q.push_back({Dot(Sub(p, c), u), Dot(Sub(p, c), w)});
  std::sort(q.begin(), q.end());
  q.erase(std::unique(q.begin(), q.end()), q.end());
  auto cross = [](auto o, auto a, auto b) {
    return (a.first - o.first) * (b.second - o.second) - (a.second - o.second) * (b.first - o.first);
  };
  std::vector<std::pair<double, double>> h(2 * q.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], q[i]) <= 0) --k;
    h[k++] = q[i];
  }
  for (std::size_t i = q.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], q[i]) <= 0) --k;
    h[k++] = q[i];
  }
  h.resize(k - 1);  // counter-clockwise, last == first removed
  std::vector<HalfSpace> hs;
  const double d = Dot(n, c);
  hs.push_back({n, d});
  hs.push_back({Scale(n, -1), -d});
  for (std::size_t i = 0; i < h.size(); ++i) {
    const auto& p = h[i];
    const auto& r = h[(i + 1) % h.size()];
    // Outward normal of a CCW edge p -> r in the (u, w) plane.
    const double ox = r.second - p.second, oy = -(r.first - p.first);
    const double on = std::hypot(ox, oy);
    if (on < 1e-15) continue;
    Point3 a = {(ox * u[0] + oy * w[0]) / on, (ox * u[1] + oy * w[1]) / on, (ox * u[2] + oy * w[2]) / on};
    const Point3 P = {c[0] + p.first * u[0] + p.second * w[0], c[1] + p.first * u[1] + p.second * w[1],
                      c[2] + p.first * u[2] + p.second * w[2]};
    hs.push_back({a, Dot(a, P)});
  }
  return hs;
}

class StopEvents : public CbcEventHandler {
 public:
  explicit StopEvents(const StopCondition* stop) : stop_(stop) {}
  CbcEventHandler* clone() const override { return new StopEvents(*this); }
  CbcAction event(CbcEvent) override { return stop_->should_stop() ? stop : noAction; }

 private:
  const StopCondition* stop_;
};

int NoCallBack(CbcModel*, int) { return 0; }

}  // namespace

double PaperMilpOptions::RelativeErrorBound() const {
  return 1.0 / (std::cos(M_PI / azimuth_facets) * std::cos(M_PI / (2.0 * elevation_facets))) - 1.0;
}

Expected<PaperMilpResult> SolvePaperMilp(const Point3& start, const std::vector<ConvexSite>& sites,
                                         const PaperMilpOptions& o, const StopCondition& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(o.time_limit_s > 0) || o.azimuth_facets < 4 || o.elevation_facets < 2)
    return Expected<PaperMilpResult>(Status::kInvalidArgument, "paper-milp: bad options");
  const int N = static_cast<int>(sites.size());
  if (N == 0) return Expected<PaperMilpResult>(Status::kInvalidArgument, "paper-milp: no sites");
  std::vector<std::vector<HalfSpace>> hs(N);
  Point3 lo = start, hi = start;
  for (int j = 0; j < N; ++j) {
    auto h = HullHalfSpaces(sites[j], o.plane_tolerance, j);
    if (!h.ok()) return Expected<PaperMilpResult>(h.failure());
    hs[j] = std::move(*h);
    for (const auto& p : sites[j].vertices)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  for (int k = 0; k < 3; ++k) lo[k] -= 1e-6, hi[k] += 1e-6;
  // Columns.
  const int cx = 0, cS = N * N, cG = cS + 3 * N, cd = cG + 3 * N, cr = cd + N, ncol = cr + N;
  std::vector<double> clo(ncol, 0.0), chi(ncol, 1.0), obj(ncol, 0.0);
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < 3; ++k) {
      clo[cS + 3 * i + k] = clo[cG + 3 * i + k] = lo[k];
      chi[cS + 3 * i + k] = chi[cG + 3 * i + k] = hi[k];
    }
    chi[cd + i] = chi[cr + i] = COIN_DBL_MAX;
    obj[cd + i] = 1.0;  // eq. (1)
  }
  std::vector<int> ri, ci;
  std::vector<double> el, rlo, rhi;
  auto add = [&](int r, int c, double v) { ri.push_back(r), ci.push_back(c), el.push_back(v); };
  auto row = [&](double l, double u) { rlo.push_back(l), rhi.push_back(u); return static_cast<int>(rlo.size()) - 1; };
  // (4) one surface per step, (5) every surface once.
  for (int i = 0; i < N; ++i) {
    const int r = row(1, 1);
    for (int j = 0; j < N; ++j) add(r, cx + i * N + j, 1);
  }
  for (int j = 0; j < N; ++j) {
    const int r = row(1, 1);
    for (int i = 0; i < N; ++i) add(r, cx + i * N + j, 1);
  }
  // (6) big-M: a . P + M x_ij <= b + M for P in {S_i, G_i}.
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      for (const HalfSpace& h : hs[j]) {
        double M = 0;
        for (int k = 0; k < 3; ++k) M += std::max(h.a[k] * lo[k], h.a[k] * hi[k]);
        M = std::max(0.0, M - h.b) + 1e-6;
        for (int base : {cS, cG}) {
          const int r = row(-COIN_DBL_MAX, h.b + M);
          for (int k = 0; k < 3; ++k)
            if (h.a[k] != 0) add(r, base + 3 * i + k, h.a[k]);
          add(r, cx + i * N + j, M);
        }
      }
    }
  }
  // Polyhedral distance d_i >= || S_i - G_{i-1} ||, G_{-1} = start.
  const int A = o.azimuth_facets, E = o.elevation_facets;
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < A; ++k) {
      const double ca = std::cos(2 * M_PI * k / A), sa = std::sin(2 * M_PI * k / A);
      // ca (Sx - Gx) + sa (Sy - Gy) - r <= 0
      const double rhs = i == 0 ? ca * start[0] + sa * start[1] : 0.0;
      const int r = row(-COIN_DBL_MAX, rhs);
      add(r, cS + 3 * i + 0, ca), add(r, cS + 3 * i + 1, sa);
      if (i > 0) add(r, cG + 3 * (i - 1) + 0, -ca), add(r, cG + 3 * (i - 1) + 1, -sa);
      add(r, cr + i, -1);
    }
    for (int l = 0; l <= E; ++l) {
      const double e = -M_PI / 2 + M_PI * l / E;
      const double ce = std::max(0.0, std::cos(e)), se = std::sin(e);
      const double rhs = i == 0 ? se * start[2] : 0.0;
      const int r = row(-COIN_DBL_MAX, rhs);
      if (ce != 0) add(r, cr + i, ce);
      add(r, cS + 3 * i + 2, se);
      if (i > 0) add(r, cG + 3 * (i - 1) + 2, -se);
      add(r, cd + i, -1);
    }
  }
  const int nrow = static_cast<int>(rlo.size());
  CoinPackedMatrix mat(false, ri.data(), ci.data(), el.data(), static_cast<CoinBigIndex>(el.size()));
  mat.setDimensions(nrow, ncol);
  OsiClpSolverInterface solver;
  solver.messageHandler()->setLogLevel(0);
  solver.loadProblem(mat, clo.data(), chi.data(), obj.data(), rlo.data(), rhi.data());
  for (int c = 0; c < N * N; ++c) solver.setInteger(c);
  CbcModel model(solver);
  model.setLogLevel(0);
  StopEvents ev(&stop);
  model.passInEventHandler(&ev);
  CbcSolverUsefulData data;
  CbcMain0(model, data);
  const double limit = std::max(0.01, std::min(o.time_limit_s, stop.deadline.remaining_s()));
  const std::string sec = fmt::format("{:.3f}", limit);
  const char* argv[] = {"paper-milp", "-log", "0", "-sec", sec.c_str(), "-solve", "-quit"};
  CbcMain1(7, argv, model, NoCallBack, data);

  PaperMilpResult r;
  r.rows = nrow;
  r.cols = ncol;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double* x = model.bestSolution();
  if (!x) {
    return Expected<PaperMilpResult>(stop.reason(),
                                     fmt::format("paper-milp: no integer solution within {:.3g} s", limit));
  }
  r.order.assign(N, -1);
  std::vector<char> used(N, 0);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      if (x[cx + i * N + j] > 0.5) r.order[i] = j;
  for (int i = 0; i < N; ++i) {
    if (r.order[i] < 0 || used[r.order[i]])
      return Expected<PaperMilpResult>(Status::kInternal, "paper-milp: CBC returned a non-assignment");
    used[r.order[i]] = 1;
    r.entry.push_back({x[cS + 3 * i], x[cS + 3 * i + 1], x[cS + 3 * i + 2]});
    r.exit.push_back({x[cG + 3 * i], x[cG + 3 * i + 1], x[cG + 3 * i + 2]});
  }
  r.milp_objective = model.getObjValue();
  r.proven = model.isProvenOptimal() && !stop.should_stop() && r.seconds < limit;
  r.milp_bound = r.proven ? r.milp_objective : std::min(model.getBestPossibleObjValue(), r.milp_objective);
  if (!std::isfinite(r.milp_bound)) r.milp_bound = 0;
  r.milp_bound = std::max(0.0, r.milp_bound);
  return r;
}

}  // namespace sweep::mission
