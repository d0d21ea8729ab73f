// Mission planning, transit objective: our `exact` solver beside the paper's MILP on CBC
// (`paper-milp`), run in this process on the same instances with a time limit, and the paper's
// published Gurobi figures (Table I) printed beside them as the anchor.
//
// Instances (fixed seeds, std::mt19937_64):
//  - "facade": windows on the four walls of a building (the paper's Fig. 7d window-cleaning
//    scene): walls 12 m x 12 m around the origin, windows 0.6-1.4 m wide, 0.8-1.6 m high,
//    on a regular grid of cells (columns 1.8 m apart, floors 2.5 m apart) with +-0.2 m
//    jitter, N cells drawn without replacement; start 1 m in front of the first wall.
//    N = 56 is a full 8 x 7 grid on one wall (the paper's 56-window scene).
//  - "room": the Table I replica: N random planar rectangles (0.2-1 m sides, random
//    orientation) in a 6 x 5 x 3 m room, random start.
//
// Usage: mission_bench [--limit S] [--milp-limit S] [--milp-max-n N] [--quick] [OUT.json]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "sweep/planner/formats.h"
#include "sweep/planner/mission.h"

namespace {

using sweep::geometry::Vec3;
using sweep::planner::MissionInstance;
using sweep::planner::MissionSurface;

std::vector<Vec3> Rect(const Vec3& c, const Vec3& u, const Vec3& v, double a, double b) {
  return {c - 0.5 * a * u - 0.5 * b * v, c + 0.5 * a * u - 0.5 * b * v, c + 0.5 * a * u + 0.5 * b * v,
          c - 0.5 * a * u + 0.5 * b * v};
}

MissionSurface Surf(int i, std::vector<Vec3> ring) {
  MissionSurface s;
  s.id = "w" + std::to_string(i);
  s.polygon.outer = std::move(ring);
  return s;
}

MissionInstance Facade(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  MissionInstance in;
  struct Cell { int wall, col, row; };
  std::vector<Cell> cells;
  if (n == 56) {
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 8; ++c) cells.push_back({0, c, r});
  } else {
    for (int w = 0; w < 4; ++w)
      for (int r = 0; r < 5; ++r)
        for (int c = 0; c < 7; ++c) cells.push_back({w, c, r});
    // Enough floors for large N.
    for (int r = 5; static_cast<int>(cells.size()) < n; ++r)
      for (int w = 0; w < 4; ++w)
        for (int c = 0; c < 7; ++c) cells.push_back({w, c, r});
    std::shuffle(cells.begin(), cells.end(), rng);
    cells.resize(n);
  }
  for (int i = 0; i < n; ++i) {
    const Cell& k = cells[i];
    // Wall w: outward normal rotated by 90 deg per wall; walls 12 m wide, centred at 6 m.
    const double a = M_PI / 2 * k.wall;
    const Vec3 nrm(std::cos(a), std::sin(a), 0), along(-std::sin(a), std::cos(a), 0);
    const double s = -6.3 + 1.8 * k.col + 0.4 * (U(rng) - 0.5);
    const double z = 1.2 + 2.5 * k.row + 0.4 * (U(rng) - 0.5);
    const Vec3 c = 6.0 * nrm + s * along + Vec3(0, 0, z);
    in.surfaces.push_back(Surf(i, Rect(c, along, Vec3::UnitZ(), 0.6 + 0.8 * U(rng), 0.8 + 0.8 * U(rng))));
  }
  in.start = Vec3(7.0, 0.0, 1.5);
  return in;
}

MissionInstance Room(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  MissionInstance in;
  in.start = Vec3(6 * U(rng), 5 * U(rng), 3 * U(rng));
  for (int i = 0; i < n; ++i) {
    const Vec3 c(6 * U(rng), 5 * U(rng), 3 * U(rng));
    const Vec3 u = Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    in.surfaces.push_back(Surf(i, Rect(c, u, u.unitOrthogonal(), 0.2 + 0.8 * U(rng), 0.2 + 0.8 * U(rng))));
  }
  return in;
}

struct Run {
  bool ran = false, ok = false;
  std::string status, method, message;
  double seconds = 0, cost = 0, bound = 0, gap = 0;
};

Run Solve(const MissionInstance& in, const std::string& solver, double limit) {
  Run r;
  r.ran = true;
  sweep::planner::MissionOptions o;
  o.solver = solver;
  o.time_limit_s = limit;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    auto res = sweep::planner::PlanMission(in, o, sweep::StopCondition{});
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!res.ok()) {
      r.status = std::string(sweep::ToString(res.status()));
      r.message = res.message();
      return r;
    }
    r.ok = true;
    r.status = res->status;
    r.method = res->method + "/" + res->bound_method;
    r.cost = res->cost;
    r.bound = res->lower_bound;
    r.gap = res->gap;
    if (solver == "paper-milp") r.status = res->milp_proven ? "milp-opt" : "stopped";
  } catch (const std::exception& e) {
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.status = "error";
    r.message = e.what();
  }
  return r;
}

// Paper Table I (Gurobi, time limit 1000 s): N -> (seconds, gap %).
const char* PaperAnchor(const std::string& family, int n) {
  if (family == "facade" && n == 56) return "Fig.7d: shown, no figures";
  if (family != "room") return "";
  switch (n) {
    case 2: return "0.021 s, 0 %";
    case 3: return "0.007 s, 0 %";
    case 5: return "0.015 s, 0 %";
    case 10: return "0.23 s, 0 %";
    case 15: return "16.856 s, 0 %";
    case 20: return "1000 s, 38.86 %";
    case 25: return "1000 s, 68.7 %";
    case 30: return "1000 s, 74.73 %";
    default: return "";
  }
}

const char* Goal(const std::string& family, int n) {
  if (n == 30) return "proven <= 0.05 s";
  if (n == 56) return "proven <= 0.2 s";
  if (n == 100) return "proven <= 3 s";
  if (n == 500) return "<= 1 % in 10 s";
  if (family == "room" && n == 10) return ">= 1000x faster than paper-milp";
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  double limit = 10.0, milp_limit = 30.0;
  int milp_max_n = 12;
  bool quick = false;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--limit") && i + 1 < argc) limit = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--milp-limit") && i + 1 < argc) milp_limit = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--milp-max-n") && i + 1 < argc) milp_max_n = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else out = argv[i];
  }
  struct Case { std::string family; int n; };
  std::vector<Case> cases;
  for (int n : {8, 10, 12, 30, 56, 100, 500}) cases.push_back({"facade", n});
  for (int n : {2, 3, 5, 10, 15, 20, 25, 30}) cases.push_back({"room", n});
  if (quick) milp_max_n = std::min(milp_max_n, 8), limit = std::min(limit, 2.0);

  std::printf("mission transit: exact vs paper-milp (CBC %s, time limit %.0f s) vs paper (Gurobi, 1000 s)\n",
              "2.10", milp_limit);
  std::printf("exact time limit %.0f s. gap = |cost - bound| / cost. paper-milp: polyhedral norm 32 x 17 facets "
              "(<= 0.97 %% under), cost = true metric of its points\n\n",
              limit);
  std::printf("%-7s %4s | %9s %-8s %8s %-26s | %9s %-8s %8s %8s | %-22s | %s\n", "family", "N", "exact s", "status",
              "gap %", "method/bound", "milp s", "status", "gap %", "cost/opt", "paper (Gurobi)", "goal");
  sweep::planner::Json rows = sweep::planner::Json::array();
  for (const Case& c : cases) {
    MissionInstance in = c.family == "facade" ? Facade(c.n, 1000 + c.n) : Room(c.n, 2000 + c.n);
    // The transit cost does not depend on the width; it only has to keep the instance's
    // coverage estimate under the 500000-waypoint bound (the 500-panel facade at 0.05 m is over).
    in.sensor_width = 0.1;
    const Run ex = Solve(in, "exact", limit);
    Run mi;
    if (c.n <= milp_max_n) mi = Solve(in, "paper-milp", milp_limit);
    char milp[96] = "";
    if (mi.ran && mi.ok)
      std::snprintf(milp, sizeof milp, "%9.3f %-8s %8.3f %8.4f", mi.seconds, mi.status.c_str(), 100 * mi.gap,
                    ex.ok ? mi.cost / ex.cost : 0.0);
    else if (mi.ran)
      std::snprintf(milp, sizeof milp, "%9.3f %-8s %8s %8s", mi.seconds, mi.status.c_str(), "-", "-");
    else
      std::snprintf(milp, sizeof milp, "%9s %-8s %8s %8s", "-", "not run", "-", "-");
    std::printf("%-7s %4d | %9.4f %-8s %8.4f %-26s | %s | %-22s | %s\n", c.family.c_str(), c.n, ex.seconds,
                ex.status.c_str(), 100 * ex.gap, ex.method.c_str(), milp, PaperAnchor(c.family, c.n),
                Goal(c.family, c.n));
    if (!ex.message.empty()) std::printf("   exact: %s\n", ex.message.c_str());
    if (!mi.message.empty()) std::printf("   paper-milp: %s\n", mi.message.c_str());
    std::fflush(stdout);
    sweep::planner::Json row{{"family", c.family},          {"n", c.n},
                             {"exact_seconds", ex.seconds}, {"exact_status", ex.status},
                             {"exact_gap", ex.gap},         {"exact_cost", ex.cost},
                             {"exact_bound", ex.bound},     {"exact_method", ex.method},
                             {"paper_anchor", PaperAnchor(c.family, c.n)}};
    if (mi.ran) {
      row["milp_seconds"] = mi.seconds;
      row["milp_status"] = mi.status;
      row["milp_gap"] = mi.gap;
      row["milp_cost"] = mi.cost;
    }
    rows.push_back(row);
  }
  // The `total` objective (transit + each surface's coverage path length; a generalised TSP over
  // the coverage stage's path variants, each also flown reversed). The time includes planning the
  // variants (a coverage plan per surface, no measure). Issue 15's goals: N = 30 proven optimal in
  // <= 2 s, N = 56 within 0.5 % in <= 1 s.
  std::printf("\nmission total (sensor width 0.1 m; time includes the coverage variants), exact, limit %.0f s\n",
              limit);
  std::printf("%-7s %4s | %9s %-8s %8s %-26s | %s\n", "family", "N", "exact s", "status", "gap %", "method/bound",
              "goal");
  std::vector<Case> total_cases = {{"facade", 12}, {"room", 30}, {"facade", 30}, {"facade", 56}};
  if (quick) total_cases.resize(2);
  for (const Case& c : total_cases) {
    MissionInstance in = c.family == "facade" ? Facade(c.n, 1000 + c.n) : Room(c.n, 2000 + c.n);
    in.objective = sweep::planner::Objective::kTotal;
    in.sensor_width = 0.1;
    const Run ex = Solve(in, "exact", limit);
    const char* goal = c.n == 30 ? "proven <= 2 s" : c.n == 56 ? "<= 0.5 % in <= 1 s" : "";
    std::printf("%-7s %4d | %9.4f %-8s %8.4f %-26s | %s\n", c.family.c_str(), c.n, ex.seconds, ex.status.c_str(),
                100 * ex.gap, ex.method.c_str(), goal);
    if (!ex.message.empty()) std::printf("   exact: %s\n", ex.message.c_str());
    std::fflush(stdout);
    rows.push_back(sweep::planner::Json{{"family", c.family},         {"n", c.n},
                                        {"objective", "total"},       {"exact_seconds", ex.seconds},
                                        {"exact_status", ex.status},  {"exact_gap", ex.gap},
                                        {"exact_cost", ex.cost},      {"exact_bound", ex.bound},
                                        {"exact_method", ex.method},  {"goal", goal}});
  }
  if (!out.empty()) {
    std::ofstream f(out);
    f << sweep::planner::Dump(rows, true) << "\n";
  }
  return 0;
}
