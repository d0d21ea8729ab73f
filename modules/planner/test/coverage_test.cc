// Coverage paths end to end (surface model + sweep + measure), checked against an independent
// brute-force footprint measure written here (stratified samples on every triangle, exact
// point-segment distances to the whole path), on generated surfaces and the real meshes.

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <unordered_map>

#include "sweep/core/check.h"
#include "sweep/geometry/distance.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/geometry/surface_map.h"
#include "sweep/planner/coverage.h"
#include "sweep/surface/surface.h"
#include "scanned_mug.h"

namespace sweep::planner {
namespace {

using geometry::Polygon3;
using geometry::TriangleMesh;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;

struct Independent {
  double coverage = 0;
  double max_gap = 0;
  double area = 0;
};

// Stratified, area-weighted samples (k x k sub-triangle centroids per face, k from the face's
// size), each weighted by its sub-triangle's area; distances to the polyline by brute force
// over segments pre-filtered with a uniform grid of radius w/2 + max_gap search.
Independent IndependentMeasure(const TriangleMesh& m, const std::vector<Waypoint>& path, double w, double spacing) {
  Independent out;
  std::vector<Vec3> P;
  for (const auto& q : path) P.push_back(q.p);
  if (P.size() == 1) P.push_back(P[0]);
  // segments by the grid cells (size w) their bounding boxes touch
  const double cell = w;
  auto cell_of = [&](const Vec3& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell)), static_cast<int>(std::floor(p.y() / cell)),
                           static_cast<int>(std::floor(p.z() / cell)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() & 0x1fffff) << 42) | (static_cast<std::uint64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(c.z() & 0x1fffff);
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (std::size_t s = 0; s + 1 < P.size(); ++s) {
    const Eigen::Vector3i lo = cell_of(P[s].cwiseMin(P[s + 1])), hi = cell_of(P[s].cwiseMax(P[s + 1]));
    for (int x = lo.x(); x <= hi.x(); ++x) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int z = lo.z(); z <= hi.z(); ++z) grid[key({x, y, z})].push_back(static_cast<int>(s));
      }
    }
  }
  double covered = 0;
  for (const auto& f : m.faces) {
    const Vec3 a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
    const double area = 0.5 * (b - a).cross(c - a).norm();
    if (area <= 0) continue;
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int k = std::max(1, static_cast<int>(std::ceil(longest / spacing)));
    const double sub = area / (k * k);
    for (int i = 0; i < k; ++i) {
      for (int j = 0; i + j < k; ++j) {
        // upward sub-triangle (i, j) and, when it exists, the downward one
        for (int down = 0; down < 2; ++down) {
          if (down && i + j + 1 >= k) continue;
          const double u = down ? (i + 2.0 / 3) / k : (i + 1.0 / 3) / k;
          const double v = down ? (j + 2.0 / 3) / k : (j + 1.0 / 3) / k;
          const Vec3 p = a + u * (b - a) + v * (c - a);
          double dmin = std::numeric_limits<double>::infinity();
          auto seg = [&](std::size_t s) {
            const Vec3 ab = P[s + 1] - P[s];
            const double l2 = ab.squaredNorm();
            const double t = l2 > 0 ? std::clamp((p - P[s]).dot(ab) / l2, 0.0, 1.0) : 0.0;
            dmin = std::min(dmin, (P[s] + t * ab - p).squaredNorm());
          };
          const Eigen::Vector3i cp = cell_of(p);
          for (int dx = -1; dx <= 1; ++dx) {
            for (int dy = -1; dy <= 1; ++dy) {
              for (int dz = -1; dz <= 1; ++dz) {
                auto it = grid.find(key(cp + Eigen::Vector3i(dx, dy, dz)));
                if (it != grid.end()) {
                  for (int s : it->second) seg(s);
                }
              }
            }
          }
          if (!(dmin <= 0.25 * w * w)) {  // not covered: the exact distance by brute force
            for (std::size_t s = 0; s + 1 < P.size(); ++s) seg(s);
          }
          dmin = std::sqrt(dmin);
          out.max_gap = std::max(out.max_gap, dmin);
          // The polyline between waypoints is a chord under a curved surface, sagitta s: a point
          // of the surface w/2 beside a lane is sqrt(w^2/4 + s^2) from it (2 um more for s =
          // 0.3 mm), and lanes exactly w apart put whole rows of samples on their midlines.
          if (dmin <= 0.5 * w * (1 + 1e-4)) covered += sub;
          out.area += sub;
        }
      }
    }
  }
  out.coverage = covered / out.area;
  return out;
}

// Contract checks: steps <= w/2, unit normals, points on the surface, normals agreeing with
// the surface's orientation (out of the material).
::testing::AssertionResult WellFormed(const CoveragePath& cp, const TriangleMesh& surface) {
  if (cp.waypoints.size() < 2) return ::testing::AssertionFailure() << "only " << cp.waypoints.size() << " waypoints";
  const geometry::MeshDistanceTree tree(surface);
  const auto vn = geometry::ComputeVertexNormals(surface);
  for (std::size_t i = 0; i < cp.waypoints.size(); ++i) {
    const auto& w = cp.waypoints[i];
    if (i > 0 && (w.p - cp.waypoints[i - 1].p).norm() > 0.5 * cp.sensor_width + 1e-9) {
      return ::testing::AssertionFailure() << "step " << i << " = " << (w.p - cp.waypoints[i - 1].p).norm();
    }
    if (std::abs(w.n.norm() - 1) > 1e-9) return ::testing::AssertionFailure() << "normal " << i << " is not unit";
    const auto cpnt = tree.Distance(w.p);
    if (cpnt.distance > 1e-6) return ::testing::AssertionFailure() << "waypoint " << i << " is " << cpnt.distance << " m off";
  }
  return ::testing::AssertionSuccess();
}

TriangleMesh Tube(double r, double h, int n, int m) {
  TriangleMesh t;
  for (int j = 0; j <= m; ++j) {
    for (int i = 0; i < n; ++i) {
      const double a = 2 * kPi * i / n;
      t.vertices.emplace_back(r * std::cos(a), r * std::sin(a), h * j / m);
    }
  }
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * n + i, b = j * n + (i + 1) % n, c = a + n, d = b + n;
      t.faces.push_back({a, b, d});
      t.faces.push_back({a, d, c});
    }
  }
  return t;
}

// Tube(r, h, n, m) closed by two flat fan caps round its axis.
TriangleMesh Capped(TriangleMesh tube, double h, int n, int m) {
  tube.vertices.emplace_back(0, 0, 0);
  tube.vertices.emplace_back(0, 0, h);
  const int c0 = static_cast<int>(tube.vertices.size()) - 2, c1 = c0 + 1;
  for (int i = 0; i < n; ++i) {
    tube.faces.push_back({c0, (i + 1) % n, i});
    tube.faces.push_back({c1, m * n + i, m * n + (i + 1) % n});
  }
  return tube;
}

TriangleMesh WithoutFacesNear(const TriangleMesh& t, const Vec3& c, double r) {
  TriangleMesh out = t;
  out.faces.clear();
  for (const auto& f : t.faces) {
    const Vec3 m = (t.vertices[f[0]] + t.vertices[f[1]] + t.vertices[f[2]]) / 3.0;
    if ((m - c).norm() >= r) out.faces.push_back(f);
  }
  return out;  // unused vertices are removed by the clean-up
}

TriangleMesh SphereCap(double R, double max_polar, int rings, int segs) {
  TriangleMesh t;
  t.vertices.emplace_back(0, 0, R);
  for (int j = 1; j <= rings; ++j) {
    const double p = max_polar * j / rings;
    for (int i = 0; i < segs; ++i) {
      const double a = 2 * kPi * i / segs;
      t.vertices.emplace_back(R * std::sin(p) * std::cos(a), R * std::sin(p) * std::sin(a), R * std::cos(p));
    }
  }
  for (int i = 0; i < segs; ++i) t.faces.push_back({0, 1 + i, 1 + (i + 1) % segs});
  for (int j = 1; j < rings; ++j) {
    for (int i = 0; i < segs; ++i) {
      const int a = 1 + (j - 1) * segs + i, b = 1 + (j - 1) * segs + (i + 1) % segs;
      t.faces.push_back({a, a + segs, b + segs});
      t.faces.push_back({a, b + segs, b});
    }
  }
  return t;
}

struct Case {
  CoveragePath path;
  CoverageDiagnostics diag;
  Independent ind;
};

Case RunMesh(const TriangleMesh& m, const std::string& name, CoverageOptions o, double spacing) {
  Case c;
  c.path = PlanCoverage(m, name, o, &c.diag);
  c.ind = IndependentMeasure(c.diag.surface, c.path.waypoints, o.width, spacing);
  std::printf("[ %s ] coverage %.4f (independent %.4f) paper %.4f max_gap %.4f (indep. %.4f) length/(A/w) %.3f "
              "charts %d %s %.3f s\n",
              name.c_str(), c.path.coverage, c.ind.coverage, c.path.coverage_paper, c.path.max_gap, c.ind.max_gap,
              c.path.length_ratio, c.path.charts, c.path.flattening.c_str(), c.path.seconds);
  return c;
}

TEST(CoveragePlan, TiltedPolygonWithHolesJsonContract) {
  // An L-shaped panel with two holes in a tilted plane.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.4, Vec3::UnitX()) * Eigen::AngleAxisd(0.3, Vec3::UnitZ())).matrix();
  auto P = [&](double x, double y) { return Vec3(R * Vec3(x, y, 0) + Vec3(1, 2, 0.5)); };
  Polygon3 poly;
  poly.outer = {P(0, 0), P(1.2, 0), P(1.2, 0.5), P(0.5, 0.5), P(0.5, 1.0), P(0, 1.0)};
  poly.holes = {{P(0.7, 0.1), P(0.7, 0.3), P(0.9, 0.3), P(0.9, 0.1)}, {P(0.1, 0.6), P(0.1, 0.8), P(0.3, 0.75)}};
  CoverageOptions o;
  o.width = 0.05;
  o.standoff = 0.02;
  CoverageDiagnostics d;
  const CoveragePath cp = PlanCoverage(poly, "panel", o, &d);
  EXPECT_TRUE(WellFormed(cp, d.surface));
  const Independent ind = IndependentMeasure(d.surface, cp.waypoints, o.width, 0.004);
  EXPECT_NEAR(ind.area, 1.2 * 0.5 + 0.5 * 0.5 - 0.04 - 0.5 * 0.2 * 0.2, 1e-9);
  EXPECT_NEAR(cp.area, ind.area, 1e-9);
  EXPECT_GE(cp.coverage, 0.999);
  EXPECT_GE(ind.coverage, 0.999);
  EXPECT_NEAR(cp.coverage, ind.coverage, 0.002);
  EXPECT_NEAR(cp.max_gap, ind.max_gap, 0.003);
  const Vec3 n = R * Vec3::UnitZ();  // right-hand rule of the outer ring
  for (const auto& w : cp.waypoints) EXPECT_NEAR(w.n.dot(n), 1, 1e-9);
  // sweep.path.v1 (docs/formats.md#path)
  const Json j = ToJson(cp);
  EXPECT_EQ(j.at("format"), "sweep.path.v1");
  EXPECT_EQ(j.at("surface"), "panel");
  for (const char* k : {"sensor_width", "standoff", "length", "area", "coverage", "max_gap", "seconds"}) {
    EXPECT_TRUE(j.at(k).is_number()) << k;
  }
  EXPECT_EQ(j.at("standoff").get<double>(), 0.02);
  ASSERT_EQ(j.at("waypoints").size(), cp.waypoints.size());
  EXPECT_EQ(j.at("waypoints")[0].at("p").size(), 3u);
  EXPECT_EQ(j.at("waypoints")[0].at("n").size(), 3u);
  const CoveragePath back = CoveragePathFromJson(j);
  EXPECT_EQ(back.waypoints.size(), cp.waypoints.size());
  EXPECT_EQ(back.variants.size(), cp.variants.size());
  EXPECT_DOUBLE_EQ(back.length, cp.length);
  // variants for the mission planner: end points on the surface, shortest first
  const auto vars = CoverageVariants(poly, o);
  ASSERT_GE(vars.size(), 2u);
  EXPECT_DOUBLE_EQ(vars[0].length, cp.length);
  const geometry::MeshDistanceTree tree(d.surface);
  for (const auto& v : vars) {
    EXPECT_GE(v.length, vars[0].length);
    EXPECT_LT(tree.Distance(v.start).distance, 1e-6);
    EXPECT_LT(tree.Distance(v.end).distance, 1e-6);
  }
}

// Join length of an order: exit of each chart to the entry of the next, straight.
double JoinLength(const std::vector<coverage::SweepPlan>& plans, const std::vector<ChartStep>& order) {
  double len = 0;
  for (std::size_t i = 1; i < order.size(); ++i) {
    const auto& a = plans[order[i - 1].chart].variants[order[i - 1].variant].points;
    const auto& b = plans[order[i].chart].variants[order[i].variant].points;
    len += ((order[i - 1].reversed ? a.front().p : a.back().p) - (order[i].reversed ? b.back().p : b.front().p)).norm();
  }
  return len;
}

TEST(CoveragePlan, ChartsAreJoinedInTheShortestOrder) {
  // Charts whose variants are short segments scattered in a box: the order OrderCharts gives
  // (chart 0 first in its variant) against every order, variant and direction by brute force.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  int greedy_worse = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 4;  // 3..6 charts, 2 variants each
    std::vector<coverage::SweepPlan> plans(n);
    for (auto& p : plans)
      for (int v = 0; v < 2; ++v) {
        coverage::SweepVariant var;
        const Vec3 a(U(rng), U(rng), U(rng)), b = a + 0.3 * Vec3(U(rng), U(rng), U(rng));
        var.points.resize(2);
        var.points[0].p = a;
        var.points[1].p = b;
        p.variants.push_back(var);
      }
    const std::vector<ChartStep> got = OrderCharts(plans, 1);
    ASSERT_EQ(static_cast<int>(got.size()), n);
    EXPECT_EQ(got[0].chart, 0u);
    EXPECT_EQ(got[0].variant, 1);
    EXPECT_FALSE(got[0].reversed);
    std::vector<int> seen(n, 0);
    for (const auto& st : got) ++seen[st.chart];
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), n);
    // brute force: permutations of charts 1..n-1, each with 2 variants x 2 directions
    std::vector<int> perm(n - 1);
    std::iota(perm.begin(), perm.end(), 1);
    double best = 1e300;
    do {
      for (int code = 0; code < (1 << (2 * (n - 1))); ++code) {
        std::vector<ChartStep> o{{0, 1, false}};
        for (int k = 0; k < n - 1; ++k)
          o.push_back({static_cast<std::size_t>(perm[k]), (code >> (2 * k)) & 1, ((code >> (2 * k + 1)) & 1) != 0});
        best = std::min(best, JoinLength(plans, o));
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_NEAR(JoinLength(plans, got), best, 1e-9) << "trial " << trial;
    // the nearest chart next, for comparison: the test sees the difference
    std::vector<ChartStep> greedy{{0, 1, false}};
    std::vector<char> used(n, 0);
    used[0] = 1;
    for (int k = 1; k < n; ++k) {
      const auto& last = plans[greedy.back().chart].variants[greedy.back().variant].points;
      const Vec3 at = greedy.back().reversed ? last.front().p : last.back().p;
      double bd = 1e300;
      ChartStep bs;
      for (int c = 0; c < n; ++c)
        for (int v = 0; v < 2 && !used[c]; ++v)
          for (bool r : {false, true}) {
            const auto& pts = plans[c].variants[v].points;
            const double d = (at - (r ? pts.back().p : pts.front().p)).norm();
            if (d < bd) bd = d, bs = {static_cast<std::size_t>(c), v, r};
          }
      used[bs.chart] = 1;
      greedy.push_back(bs);
    }
    greedy_worse += JoinLength(plans, greedy) > best + 1e-9;
  }
  EXPECT_GT(greedy_worse, 0);
}

TEST(CoveragePlan, TheChosenVariantIsTheOneFlown) {
  // A mission's `total` objective picks variant k by its ends and length: the path planned with
  // options.variant = k must run between exactly those ends, at that length, covering as well.
  Polygon3 poly;
  poly.outer = {Vec3(0, 0, 0), Vec3(1.0, 0, 0), Vec3(1.0, 0.6, 0), Vec3(0, 0.6, 0)};
  poly.holes = {{Vec3(0.4, 0.2, 0), Vec3(0.4, 0.35, 0), Vec3(0.6, 0.35, 0), Vec3(0.6, 0.2, 0)}};
  CoverageOptions o;
  o.width = 0.08;
  const auto vars = CoverageVariants(poly, o);
  ASSERT_GE(vars.size(), 3u);
  bool some_differs = false;
  for (std::size_t k = 0; k < vars.size(); ++k) {
    o.variant = static_cast<int>(k);
    const CoveragePath cp = PlanCoverage(poly, "plate", o);
    ASSERT_FALSE(cp.waypoints.empty());
    EXPECT_LT((cp.waypoints.front().p - vars[k].start).norm(), 1e-9) << k;
    EXPECT_LT((cp.waypoints.back().p - vars[k].end).norm(), 1e-9) << k;
    EXPECT_NEAR(cp.length, vars[k].length, 1e-9) << k;
    EXPECT_EQ(cp.variants.size(), vars.size());  // the list itself does not depend on the choice
    EXPECT_GE(cp.coverage, 0.999) << k;
    some_differs |= (vars[k].start - vars[0].start).norm() > 0.05;
  }
  EXPECT_TRUE(some_differs);  // the variants really are different paths
  o.variant = static_cast<int>(vars.size());
  try {
    PlanCoverage(poly, "plate", o);
    ADD_FAILURE() << "variant past the last accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find(fmt::format("has {} (0..{})", vars.size(), vars.size() - 1)),
              std::string::npos)
        << e.what();
  }
  o.variant = -1;
  EXPECT_FALSE(o.Validate().empty());
}

TEST(CoveragePlan, FloorClearanceKeepsTheToolOffTheFloorAndTheFootprintCoversBelow) {
  // A wall standing on the floor (x = 0.3, 1.2 m wide, 0.6 m high) and a floor patch.
  Polygon3 wall;
  wall.outer = {Vec3(0.3, 0, 0), Vec3(0.3, 1.2, 0), Vec3(0.3, 1.2, 0.6), Vec3(0.3, 0, 0.6)};
  Polygon3 floor;
  floor.outer = {Vec3(1, 0, 0), Vec3(1.8, 0, 0), Vec3(1.8, 0.8, 0), Vec3(1, 0.8, 0)};
  CoverageOptions o;
  o.width = 0.1;
  const CoveragePath plain = PlanCoverage(wall, "wall", o);
  double low = 1e9;
  for (const auto& w : plain.waypoints) low = std::min(low, w.p.z());
  ASSERT_LT(low, 0.07);  // without the rule the lowest lane and its turns run lower: the test can fail
  // Above what the footprint (w/2 = 0.05) reaches from the lowest lane: every waypoint at least
  // that high, still on the wall, and the strip left at the foot shows in the figure, which an
  // independent measure confirms.
  o.floor_clearance = 0.08;
  CoverageDiagnostics d;
  const CoveragePath high = PlanCoverage(wall, "wall", o, &d);
  for (std::size_t i = 0; i < high.waypoints.size(); ++i) {
    const auto& w = high.waypoints[i];
    EXPECT_GE(w.p.z(), 0.08 - 1e-9);
    EXPECT_NEAR(w.p.x(), 0.3, 1e-9);
    if (i > 0) {
      EXPECT_LE((w.p - high.waypoints[i - 1].p).norm(), 0.45 * o.width + 1e-9) << i;  // spacing kept
    }
  }
  const Independent ind = IndependentMeasure(d.surface, high.waypoints, o.width, 0.004);
  EXPECT_LT(high.coverage, 0.98);
  EXPECT_GT(high.coverage, 0.9);
  EXPECT_NEAR(high.coverage, ind.coverage, 0.005);
  // Within the footprint's reach nothing is lost.
  o.floor_clearance = 0.05;
  const CoveragePath kept = PlanCoverage(wall, "wall", o);
  EXPECT_GE(kept.coverage, 0.999);
  // A floor-level patch is not steep: its waypoints stay where they are.
  o.floor_clearance = 0.05;
  const CoveragePath f1 = PlanCoverage(floor, "floor", o);
  o.floor_clearance = 0;
  const CoveragePath f0 = PlanCoverage(floor, "floor", o);
  ASSERT_EQ(f1.waypoints.size(), f0.waypoints.size());
  for (std::size_t i = 0; i < f1.waypoints.size(); ++i) EXPECT_TRUE(f1.waypoints[i].p.isApprox(f0.waypoints[i].p));
  o.floor_clearance = -1;
  EXPECT_FALSE(o.Validate().empty());
}

TEST(CoveragePlan, DevelopableSurfaces) {
  CoverageOptions o;
  o.width = 0.05;
  {  // half cylinder (open, developable: hinge unfolding is exact)
    TriangleMesh half;
    const int n = 48, m = 20;
    for (int j = 0; j <= m; ++j) {
      for (int i = 0; i <= n; ++i) {
        const double a = kPi * i / n;
        half.vertices.emplace_back(0.2 * std::cos(a), 0.2 * std::sin(a), 0.6 * j / m);
      }
    }
    for (int j = 0; j < m; ++j) {
      for (int i = 0; i < n; ++i) {
        const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
        half.faces.push_back({a, b, d});
        half.faces.push_back({a, d, c});
      }
    }
    const Case c = RunMesh(half, "half-cylinder", o, 0.003);
    EXPECT_EQ(c.path.flattening, "hinge");
    EXPECT_GE(c.ind.coverage, 0.995);
    EXPECT_LE(c.path.length_ratio, 1.12);  // 0.38 m^2, 12 lanes: the turns cost 1 / 12
    EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
  }
  {  // full pipe with a valve hole: cut along a seam, the valve is a hole
    const double r = 0.15;
    const TriangleMesh pipe = WithoutFacesNear(Tube(r, 0.8, 96, 40), Vec3(r, 0, 0.4), 0.06);
    const Case c = RunMesh(pipe, "pipe-valve", o, 0.003);
    EXPECT_EQ(c.path.surface_kind, "tube");
    EXPECT_GE(c.ind.coverage, 0.995);
    EXPECT_GE(c.path.coverage, 0.995);
    EXPECT_LE(c.path.length_ratio, 1.10);
    EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
    for (const auto& w : c.path.waypoints) EXPECT_GT(w.n.dot(Vec3(w.p.x(), w.p.y(), 0).normalized()), 0.9);
  }
}

TEST(CoveragePlan, ClosedCylinderIsCoveredWholeWhenTheSplitIsLonger) {
  // Split at its rims it is 3 charts (side and caps) whose joined path is longer than
  // 1.15 x A/w; cut whole between the cap centres it is covered ring by ring, shorter.
  const TriangleMesh closed = Capped(Tube(0.1, 0.4, 48, 16), 0.4, 48, 16);
  CoverageOptions o;
  o.width = 0.04;
  const Case c = RunMesh(closed, "closed-cylinder", o, 0.003);
  EXPECT_EQ(c.path.charts, 1);
  EXPECT_LE(c.path.length_ratio, 1.15);
  EXPECT_GE(c.ind.coverage, 0.995);
  EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
}

TEST(CoveragePlan, DoublyCurvedSphereCap) {
  CoverageOptions o;
  o.width = 0.04;
  const Case c = RunMesh(SphereCap(0.4, 0.9, 24, 64), "sphere-cap", o, 0.003);
  EXPECT_EQ(c.path.flattening, "lscm");
  EXPECT_GE(c.ind.coverage, 0.98);
  EXPECT_GE(c.path.coverage, 0.98);
  EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
  for (const auto& w : c.path.waypoints) EXPECT_GT(w.n.dot(w.p.normalized()), 0.99);
  // the paper's flattening on the same surface, for comparison (no target)
  o.flattening = "paper";
  const CoveragePath pp = PlanCoverage(SphereCap(0.4, 0.9, 24, 64), "sphere-cap-paper", o);
  EXPECT_EQ(pp.flattening, "paper");
  std::printf("[ sphere-cap-paper ] coverage %.4f max_gap %.4f\n", pp.coverage, pp.max_gap);
}

// A hole the footprint spans (a scan's pinhole, 2 cm across for w = 6 cm) is charted closed:
// the lanes cross it, the sweep stays one cell, and the coverage is judged on the plate with
// its hole.
// An nx x ny grid of quads, each split along its diagonal (i, j) - (i + 1, j + 1); vertex (i, j)
// at at(i, j).
template <typename At>
TriangleMesh QuadGrid(int nx, int ny, At at) {
  TriangleMesh t;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) t.vertices.push_back(at(i, j));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      t.faces.push_back({a, b, d});
      t.faces.push_back({a, d, c});
    }
  return t;
}

TEST(CoveragePlan, APinholeIsSweptAcrossAndJudgedWithItsHole) {
  const TriangleMesh plate = QuadGrid(60, 40, [](int i, int j) { return Vec3(0.01 * i, 0.01 * j, 0); });
  CoverageOptions o;
  o.width = 0.06;
  // The hole: the cells round the grid vertex nearest to where the whole plate's path passes
  // closest to the plate's middle, so that a lane runs over it.
  const CoveragePath whole = PlanCoverage(plate, "plate", o);
  Vec3 mid = whole.waypoints[0].p;
  for (const auto& w : whole.waypoints)
    if ((w.p - Vec3(0.3, 0.2, 0)).norm() < (mid - Vec3(0.3, 0.2, 0)).norm()) mid = w.p;
  const Vec3 centre(0.01 * std::round(mid.x() / 0.01), 0.01 * std::round(mid.y() / 0.01), 0);
  TriangleMesh holed = plate;  // without the 6 faces round that vertex: 2.8 cm corner to corner
  holed.faces.clear();
  for (const auto& f : plate.faces) {
    bool at = false;
    for (int v : f) at |= (plate.vertices[v] - centre).norm() < 1e-3;
    if (!at) holed.faces.push_back(f);
  }
  ASSERT_EQ(holed.faces.size(), plate.faces.size() - 6);
  CoverageDiagnostics d;
  const CoveragePath cp = PlanCoverage(holed, "pinhole", o, &d);
  EXPECT_EQ(cp.charts, 1);
  EXPECT_EQ(cp.cells, 1);
  EXPECT_NEAR(cp.area, 0.6 * 0.4 - 3 * 0.01 * 0.01, 1e-9);  // the true plate, hole and all
  EXPECT_EQ(geometry::BoundaryLoops(d.surface).size(), 2u);
  EXPECT_GE(cp.coverage, 0.999);
  const Independent ind = IndependentMeasure(d.surface, cp.waypoints, o.width, 0.003);
  EXPECT_GE(ind.coverage, 0.999);
  // A lane runs across the hole: its waypoints there lie on the fan that closed it, in the
  // plate's plane, at most w/4 from the plate.
  double nearest = 1;
  for (const auto& w : cp.waypoints) {
    nearest = std::min(nearest, (w.p - centre).norm());
    EXPECT_NEAR(w.p.z(), 0, 1e-9);
    EXPECT_NEAR(w.n.z(), 1, 1e-9);
  }
  EXPECT_LT(nearest, 0.01);
  // Wider than w/2 (4 x 4 cells for w = 6 cm) it is a hole the lanes go round or stop at.
  CoverageDiagnostics dbig;
  const CoveragePath big = PlanCoverage(WithoutFacesNear(plate, centre, 0.02), "hole", o, &dbig);
  EXPECT_TRUE(WellFormed(big, dbig.surface));  // every waypoint on the plate itself
  EXPECT_FALSE(WellFormed(cp, d.surface));     // (the pinhole's path crosses its hole)
  EXPECT_GE(big.coverage, 0.999);
}

// A square patch |x|, |y| <= h of the sphere of radius 0.5 (h = 0.35: near vertical at the
// corners), an n x n grid in x and y: its triangles stretch up to 5:1 on the steep parts.
TriangleMesh SpherePatch(double h, int n) {
  return QuadGrid(n, n, [&](int i, int j) {
    const double x = (2.0 * i / n - 1) * h, y = (2.0 * j / n - 1) * h;
    return Vec3(x, y, std::sqrt(0.25 - x * x - y * y));
  });
}

// Lanes from a side of a steep dome, one spacing apart on the surface: the distance from a side
// is a distance from a line (marched with the plane front: 1.20 x A/w; with the point front the
// lanes near the side drift by up to 30 % of a spacing on the stretched triangles, the gaps
// take spurs and the path is 1.26 x A/w, 1.28 with the wider lane margin of before).
TEST(CoveragePlan, SteepDomeLanesFromASideAreShort) {
  CoverageOptions o;
  o.width = 0.05;
  const Case c = RunMesh(SpherePatch(0.35, 60), "steep-dome", o, 0.003);
  EXPECT_GE(c.ind.coverage, 0.98);
  EXPECT_GE(c.path.coverage, 0.98);
  EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
  EXPECT_LE(c.path.length_ratio, 1.25);
}

TriangleMesh Torus(double R, double r, int a, int b, double noise) {
  TriangleMesh torus;
  std::uint64_t state = 12345;
  auto rnd = [&] {  // deterministic, in [-1, 1]
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / static_cast<double>(1ull << 53) * 2 - 1;
  };
  for (int i = 0; i < a; ++i) {
    for (int j = 0; j < b; ++j) {
      const double u = 2 * kPi * i / a, v = 2 * kPi * j / b;
      const double rr = r + noise * rnd();
      torus.vertices.emplace_back((R + rr * std::cos(v)) * std::cos(u), (R + rr * std::cos(v)) * std::sin(u),
                                  rr * std::sin(v));
    }
  }
  for (int i = 0; i < a; ++i) {
    for (int j = 0; j < b; ++j) {
      const int p = i * b + j, q = ((i + 1) % a) * b + j, r2 = i * b + (j + 1) % b, s = ((i + 1) % a) * b + (j + 1) % b;
      torus.faces.push_back({p, q, s});
      torus.faces.push_back({p, s, r2});
    }
  }
  return torus;
}

TEST(CoveragePlan, HandlesNeverBlockAPlan) {
  // A closed torus (genus 1: no single seam cuts it into a disk) and the same with 2 mm of
  // scan-like noise on every vertex: cut along a meridian and a longitude into one disk chart,
  // covered with lanes that run round it (before the loop cut: 10 charts, length ratio 1.70).
  CoverageOptions o;
  o.width = 0.05;
  o.samples_per_m2 = 2e5;
  for (double noise : {0.0, 0.002}) {
    const TriangleMesh torus = Torus(0.4, 0.12, 96, 32, noise);
    const Case c = RunMesh(torus, noise > 0 ? "noisy-torus" : "torus", o, 0.004);
    EXPECT_EQ(c.path.charts, 1);
    EXPECT_LE(c.path.length_ratio, 1.25);  // the goal for doubly curved surfaces
    EXPECT_GE(c.path.coverage, 0.98);
    EXPECT_GE(c.ind.coverage, 0.98);
    EXPECT_NEAR(c.path.area, geometry::MeshArea(torus), 1e-9);
    EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
  }
  // A fat torus (R = 0.17, r = 0.12): its inner side is so much smaller than its outer one
  // that one flattened chart would stretch more than 3x; whichever charts it gets, covered.
  const TriangleMesh fat = Torus(0.17, 0.12, 64, 32, 0);
  const Case c = RunMesh(fat, "fat-torus", o, 0.004);
  EXPECT_GE(c.path.coverage, 0.98);
  EXPECT_GE(c.ind.coverage, 0.98);
  EXPECT_NEAR(c.path.area, geometry::MeshArea(fat), 1e-9);
  EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
}

TEST(CoveragePlan, AScannedMugWithAHandleIsCovered) {
  const TriangleMesh mug = test_shapes::ScannedMug();
  const surface::Topology t = surface::AnalyseTopology(mug);
  ASSERT_EQ(t.components, 1);
  ASSERT_EQ(t.boundary_loops, 0);
  ASSERT_EQ(t.genus, 1);
  CoverageOptions o;
  o.width = 0.05;
  const Case c = RunMesh(mug, "scanned-mug", o, 0.003);
  EXPECT_GE(c.ind.coverage, 0.98);
  EXPECT_GE(c.path.coverage, 0.98);
  // Near the surface everywhere: split into charts, a path jumped 9 cm across the handle's
  // opening, 34 mm off the surface, before jumps of more than 2 steps were routed along it.
  // A chord shorter than that across a fold of the chart's stretched flattening can still
  // leave the surface by a few mm (0 here; 3.4 mm in the sanitizer build, 4.9 mm split into
  // charts): not yet fixed, so the bound is w/4, not WellFormed's 1e-6.
  const geometry::MeshDistanceTree tree(c.diag.surface);
  double worst = 0;
  for (const auto& w : c.path.waypoints) worst = std::max(worst, tree.Distance(w.p).distance);
  EXPECT_LE(worst, o.width / 4);
  // Split by normal cones it was 14 charts and 1.87 x A/w; cut whole along its loop system
  // (round and along the handle) it is one chart swept by geodesic lanes, 1.18 x A/w (1.23
  // in the sanitizer build).
  EXPECT_EQ(c.path.charts, 1);
  EXPECT_LE(c.path.length_ratio, 1.25);
}

TEST(CoveragePlan, ClosedCapsuleIsCoveredRingByRing) {
  // A closed cylinder with flat caps (r = 0.15 m, h = 0.5 m, 2 mm radial noise on the side):
  // split into a side and two caps it is 3 charts and 1.32 x A/w (the caps' short lanes and
  // the joins); cut whole between the cap centres it is covered in rings round one cap centre,
  // cap to side to cap, one chart.
  TriangleMesh side = Tube(0.15, 0.5, 96, 32);
  std::uint64_t state = 11;
  for (auto& p : side.vertices) {  // radius 0.15 + 0.002 x [-1, 1]
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    const double k = (0.15 + 0.002 * (static_cast<double>(state >> 11) / static_cast<double>(1ull << 53) * 2 - 1)) / 0.15;
    p.x() *= k;
    p.y() *= k;
  }
  const TriangleMesh t = Capped(side, 0.5, 96, 32);
  CoverageOptions o;
  o.width = 0.05;
  o.samples_per_m2 = 2e5;
  const Case c = RunMesh(t, "capsule", o, 0.004);
  EXPECT_EQ(c.path.charts, 1);
  EXPECT_EQ(c.path.surface_kind, "closed");
  EXPECT_LE(c.path.length_ratio, 1.15);
  EXPECT_GE(c.path.coverage, 0.995);
  EXPECT_GE(c.ind.coverage, 0.995);
  EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
  // The same choice without the measure (the mission stage plans so) and for another variant.
  o.measure = false;
  const CoveragePath quick = PlanCoverage(t, "capsule", o);
  EXPECT_EQ(quick.charts, 1);
  EXPECT_DOUBLE_EQ(quick.length, c.path.length);
  o.variant = 1;
  EXPECT_EQ(PlanCoverage(t, "capsule", o).charts, 1);
  // A box is split into its six faces and stays so (its split path is short already).
  TriangleMesh box;
  for (int k = 0; k < 6; ++k) {
    const int axis = k / 2;
    const double side = k % 2 ? 0.4 : 0.0;
    const int base = static_cast<int>(box.vertices.size());
    for (int j = 0; j <= 10; ++j) {
      for (int i = 0; i <= 10; ++i) {
        Vec3 p;
        p[axis] = side;
        p[(axis + 1) % 3] = 0.4 * i / 10;
        p[(axis + 2) % 3] = 0.4 * j / 10;
        box.vertices.push_back(p);
      }
    }
    for (int j = 0; j < 10; ++j) {
      for (int i = 0; i < 10; ++i) {
        const int a = base + j * 11 + i, b = a + 1, cc = a + 11, d = cc + 1;
        box.faces.push_back({a, b, d});
        box.faces.push_back({a, d, cc});
      }
    }
  }
  o.measure = true;
  o.variant = 0;
  const CoveragePath bp = PlanCoverage(box, "box", o);
  EXPECT_EQ(bp.charts, 6);
  EXPECT_GE(bp.coverage, 0.995);
}

// One case per file: they run in parallel, and a slow one (plate_holes takes half the time) has
// its own timeout.
struct RealMesh {
  const char* file;
  double goal;  // minimum coverage
  friend void PrintTo(const RealMesh& m, std::ostream* os) { *os << m.file << " (coverage >= " << m.goal << ")"; }
};
class CoverageRealMesh : public ::testing::TestWithParam<RealMesh> {};

TEST_P(CoverageRealMesh, IsCoveredWithAWellFormedPath) {
  const std::string dir = std::string(SWEEP_TEST_DATA) + "/meshes";
  ASSERT_TRUE(std::filesystem::exists(dir)) << "test data missing: " << dir;
  const auto [name, goal] = GetParam();
  const TriangleMesh mesh = geometry::LoadMesh(dir + "/" + name);
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  CoverageOptions o;
  o.width = box.diagonal().norm() / 18;  // the files' units differ
  o.samples_per_m2 = 4e5 / geometry::MeshArea(mesh);
  o.max_samples = 400000;
  const Case c = RunMesh(mesh, name, o, o.width / 8);
  EXPECT_GE(c.path.coverage, goal);
  EXPECT_GE(c.ind.coverage, goal);
  EXPECT_TRUE(WellFormed(c.path, c.diag.surface));
}

INSTANTIATE_TEST_SUITE_P(Files, CoverageRealMesh,
                         ::testing::Values(RealMesh{"cylinder.stl", 0.995}, RealMesh{"wavy_mesh_with_hole.ply", 0.98},
                                           RealMesh{"tube.obj", 0.98}, RealMesh{"plate_holes.STL", 0.995}),
                         [](const auto& info) {
                           std::string n = info.param.file;
                           return n.substr(0, n.find('.'));
                         });

TEST(CoveragePlan, BadInputNamesTheProblem) {
  CoverageOptions o;
  auto expect_error = [&](const Polygon3& p, const std::string& what) {
    try {
      PlanCoverage(p, "bad", o);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const sweep::Error& e) {
      EXPECT_EQ(e.status(), Status::kInvalidArgument);
      EXPECT_FALSE(std::string(e.what()).empty());
      std::printf("[ %s ] %s\n", what.c_str(), e.what());
    }
  };
  Polygon3 bowtie;
  bowtie.outer = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
  expect_error(bowtie, "self-intersecting");
  Polygon3 two;
  two.outer = {{0, 0, 0}, {1, 0, 0}};
  expect_error(two, "two vertices");
  Polygon3 line;
  line.outer = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  expect_error(line, "zero area");
  Polygon3 nan;
  nan.outer = {{0, 0, 0}, {1, 0, 0}, {std::nan(""), 1, 0}};
  expect_error(nan, "NaN");
  Polygon3 hole_out;
  hole_out.outer = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  hole_out.holes = {{{2, 2, 0}, {2, 3, 0}, {3, 3, 0}}};
  expect_error(hole_out, "hole outside");
  Polygon3 ok;
  ok.outer = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  o.width = 0;
  expect_error(ok, "width 0");
  o.width = 5;
  expect_error(ok, "width larger than the surface");
  o.width = 0.05;
  o.overlap = 1.5;
  expect_error(ok, "overlap");
  o.overlap = 0;
  TriangleMesh empty;
  EXPECT_THROW(PlanCoverage(empty, "empty", o), sweep::Error);
  TriangleMesh bad_index;
  bad_index.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  bad_index.faces = {{0, 1, 7}};
  EXPECT_THROW(PlanCoverage(bad_index, "index", o), sweep::Error);
  geometry::PointCloud sparse;
  sparse.points = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(PlanCoverageFromCloud(sparse, "sparse", o), sweep::Error);
  EXPECT_THROW(PlanCoverageFile("/nonexistent/surface.obj", o), sweep::Error);
  EXPECT_THROW(PlanCoverageFile("surface.xyz", o), sweep::Error);
}

TEST(CoveragePlan, PointCloudOfAPlate) {
  geometry::PointCloud cloud;
  for (int i = 0; i <= 60; ++i) {
    for (int j = 0; j <= 40; ++j) cloud.points.emplace_back(0.01 * i, 0.01 * j, 0.0);
  }
  CoverageOptions o;
  o.width = 0.05;
  CoverageDiagnostics d;
  const CoveragePath cp = PlanCoverageFromCloud(cloud, "plate", o, &d);
  EXPECT_NEAR(cp.area, 0.6 * 0.4, 1e-6);
  EXPECT_GE(cp.coverage, 0.999);
  EXPECT_GE(cp.mesh_coverage, 0.999);
  EXPECT_GE(cp.model_fraction, 0.999);
  EXPECT_EQ(cp.input_points, 61 * 41);
  EXPECT_TRUE(WellFormed(cp, d.surface));
  const Json j = ToJson(cp);
  EXPECT_TRUE(j.contains("model_fraction"));
  EXPECT_EQ(CoveragePathFromJson(j).model_fraction, cp.model_fraction);
}

TEST(CoveragePlan, ACloudOfPureNoiseGetsAPlanOrAClearError) {
  // 3000 points uniform in a 0.3 m cube: no surface at all. Either a plan whose figures say
  // how little of the points it covers and represents, or a sweep::Error; never a crash or an
  // empty success.
  geometry::PointCloud cloud;
  std::uint64_t st = 99;
  auto rnd = [&] {
    st = st * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(st >> 11) / static_cast<double>(1ull << 53);
  };
  for (int i = 0; i < 3000; ++i) cloud.points.emplace_back(0.3 * rnd(), 0.3 * rnd(), 0.3 * rnd());
  CoverageOptions o;
  o.width = 0.05;
  try {
    const CoveragePath cp = PlanCoverageFromCloud(cloud, "noise", o);
    std::printf("[ noise ] coverage %.4f model_fraction %.4f charts %d waypoints %zu\n", cp.coverage,
                cp.model_fraction, cp.charts, cp.waypoints.size());
    EXPECT_FALSE(cp.waypoints.empty());
    EXPECT_GE(cp.coverage, 0.0);
    EXPECT_LE(cp.coverage, 1.0);
    EXPECT_GE(cp.model_fraction, 0.0);
    EXPECT_LE(cp.model_fraction, 1.0);
  } catch (const sweep::Error& e) {
    std::printf("[ noise ] refused: %s\n", e.what());
    EXPECT_FALSE(std::string(e.what()).empty());
  }
}

TEST(CoveragePlan, AMeshOfPureNoiseGetsAPlanOrAClearError) {
  // 150 triangles with random corners in a 0.3 m cube (a triangle soup, the mesh a broken
  // exporter or a failed reconstruction writes): crossing, non-manifold, no surface. Either a
  // plan that covers what it planned, or a sweep::Error that says the input is bad; never a
  // crash, another exception or an empty success.
  TriangleMesh soup;
  std::uint64_t st = 5;
  auto rnd = [&] {
    st = st * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(st >> 11) / static_cast<double>(1ull << 53);
  };
  for (int i = 0; i < 150; ++i) {
    for (int k = 0; k < 3; ++k) soup.vertices.emplace_back(0.3 * rnd(), 0.3 * rnd(), 0.3 * rnd());
    soup.faces.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  // ... and the same corners shared between faces at random (non-manifold edges and fans).
  TriangleMesh tangled = soup;
  tangled.faces.clear();
  for (int i = 0; i < 150; ++i) {
    const int n = static_cast<int>(soup.vertices.size()) / 8;
    int a = static_cast<int>(rnd() * n), b = static_cast<int>(rnd() * n), c = static_cast<int>(rnd() * n);
    if (a == b || b == c || a == c) continue;
    tangled.faces.push_back({a, b, c});
  }
  CoverageOptions o;
  o.width = 0.05;
  // Every sample of the measure lies near tens of passes here (the charts cross each other):
  // fewer samples keep the test short.
  o.samples_per_m2 = 5e4;
  for (const auto* m : {&soup, &tangled}) {
    const std::string name = m == &soup ? "soup" : "tangled";
    try {
      const CoveragePath cp = PlanCoverage(*m, name, o);
      std::printf("[ %s ] coverage %.4f charts %d waypoints %zu\n", name.c_str(), cp.coverage, cp.charts,
                  cp.waypoints.size());
      EXPECT_FALSE(cp.waypoints.empty()) << name;
      EXPECT_GT(cp.area, 0) << name;
      EXPECT_GE(cp.coverage, 0.0) << name;
      EXPECT_LE(cp.coverage, 1.0) << name;
    } catch (const sweep::Error& e) {
      std::printf("[ %s ] refused: %s\n", name.c_str(), e.what());
      EXPECT_EQ(e.status(), Status::kInvalidArgument) << name << ": " << e.what();
      EXPECT_FALSE(std::string(e.what()).empty());
    }
  }
}

// Distance of p to the path, the steps into lifted waypoints left out (the tool is off the surface).
double BruteDistance(const CoveragePath& cp, const Vec3& p) {
  double dmin = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < cp.waypoints.size(); ++k) {
    const Vec3 b = cp.waypoints[k].p;
    const Vec3 a = k == 0 || cp.waypoints[k].lift ? b : cp.waypoints[k - 1].p;
    const double t = std::clamp((p - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-18), 0.0, 1.0);
    dmin = std::min(dmin, (a + t * (b - a) - p).norm());
  }
  return dmin;
}

TEST(CoveragePlan, ACloudIsJudgedOnItsPointsNotOnTheMesh) {
  // Three plates of one selection: two large ones 0.5 m apart and at an angle, both planned
  // (two pieces joined by a lift of the tool), and a crumb of 2 % of the largest's area, which
  // the planner drops. The mesh measure reads ~100 %; `coverage` must read the fraction of the
  // selection, checked here by brute force (uniform spacing: every point stands for the same
  // area), the lifted step judged as no footprint.
  geometry::PointCloud cloud;
  for (int i = 0; i <= 60; ++i) {
    for (int j = 0; j <= 40; ++j) cloud.points.emplace_back(0.01 * i, 0.01 * j, 0.0);
  }
  for (int i = 0; i <= 30; ++i) {
    for (int j = 0; j <= 30; ++j) cloud.points.emplace_back(0.01 * i, 0.9 + 0.01 * j * std::cos(0.6), 0.5 + 0.01 * j * std::sin(0.6));
  }
  const std::size_t crumb = cloud.points.size();
  for (int i = 0; i <= 5; ++i) {
    for (int j = 0; j <= 7; ++j) cloud.points.emplace_back(1.2 + 0.01 * i, 0.01 * j, 0.3);
  }
  CoverageOptions o;
  o.width = 0.05;
  CoverageDiagnostics d;
  const CoveragePath cp = PlanCoverageFromCloud(cloud, "three-plates", o, &d);
  std::size_t near_path = 0, near_mesh = 0, crumb_near_mesh = 0;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Vec3& p = cloud.points[i];
    near_path += BruteDistance(cp, p) <= 0.5 * o.width + 1e-9;
    const bool on_mesh = geometry::PointMeshDistance(p, d.surface).distance <= 0.25 * o.width;
    near_mesh += on_mesh;
    crumb_near_mesh += i >= crumb && on_mesh;
  }
  int lifts = 0;
  for (const auto& w : cp.waypoints) lifts += w.lift;
  const double brute = static_cast<double>(near_path) / cloud.points.size();
  const double brute_model = static_cast<double>(near_mesh) / cloud.points.size();
  std::printf("[ three-plates ] %d pieces, %d lifts, coverage %.4f (brute force %.4f) mesh %.4f model_fraction %.4f "
              "(brute %.4f), %zu of %zu points in the crumb\n",
              cp.pieces, lifts, cp.coverage, brute, cp.mesh_coverage, cp.model_fraction, brute_model,
              cloud.points.size() - crumb, cloud.points.size());
  EXPECT_EQ(cp.pieces, 2);
  EXPECT_EQ(lifts, 1);
  EXPECT_EQ(crumb_near_mesh, 0u);  // the crumb is not planned ...
  EXPECT_NEAR(cp.model_fraction, brute_model, 1e-12);
  EXPECT_NEAR(cp.coverage, brute, 0.02);  // area weights vs. equal weights at the plates' borders
  EXPECT_LT(cp.model_fraction, 1.0);      // ... and what is not planned is not covered
  EXPECT_LT(cp.coverage, 0.995);
  EXPECT_GE(cp.coverage, 0.95);
  EXPECT_GE(cp.mesh_coverage, 0.99);
  EXPECT_EQ(cp.uncovered_points, static_cast<int>(cloud.points.size() - near_path));
  // The lift survives the document, and a bad one is refused naming it.
  const Json j = ToJson(cp);
  ASSERT_EQ(j.at("lifts").size(), 1u);
  EXPECT_EQ(j.at("pieces"), 2);
  const CoveragePath back = CoveragePathFromJson(j);
  for (std::size_t k = 0; k < cp.waypoints.size(); ++k) EXPECT_EQ(back.waypoints[k].lift, cp.waypoints[k].lift) << k;
  for (const char* bad : {"[0]", "[1, 1]", "[\"3\"]", "[1e9]", "{}"}) {
    Json b = j;
    b["lifts"] = Json::parse(bad);
    try {
      (void)CoveragePathFromJson(b);
      ADD_FAILURE() << "lifts " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("lifts"), std::string::npos) << e.what();
    }
  }
}

TEST(CoveragePlan, TwoSeparateMeshPiecesAreBothCoveredWithOneLift) {
  // Two squares of one mesh, 0.3 m apart in the same plane: both covered, each finished before
  // the tool lifts to the other, and the lifted step covers nothing (it crosses the gap, where
  // there is no surface, and passes over no other part).
  TriangleMesh m;
  for (const double x0 : {0.0, 0.7}) {
    const int o = static_cast<int>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {Vec3(x0, 0, 0), Vec3(x0 + 0.4, 0, 0), Vec3(x0 + 0.4, 0.4, 0), Vec3(x0, 0.4, 0)});
    m.faces.push_back({o, o + 1, o + 2});
    m.faces.push_back({o, o + 2, o + 3});
  }
  CoverageOptions o;
  o.width = 0.05;
  CoverageDiagnostics d;
  const CoveragePath cp = PlanCoverage(m, "two-squares", o, &d);
  int lifts = 0;
  std::size_t at = 0;
  for (std::size_t k = 0; k < cp.waypoints.size(); ++k)
    if (cp.waypoints[k].lift) ++lifts, at = k;
  EXPECT_EQ(cp.pieces, 2);
  EXPECT_EQ(cp.surface_kind, "2 pieces");
  ASSERT_EQ(lifts, 1);
  EXPECT_NE(cp.waypoints[at].p.x() < 0.55, cp.waypoints[at - 1].p.x() < 0.55);  // the lift crosses the gap
  for (std::size_t k = 0; k < cp.waypoints.size(); ++k)  // one piece, then the other
    EXPECT_EQ(cp.waypoints[k].p.x() < 0.55, k < at ? cp.waypoints[0].p.x() < 0.55 : cp.waypoints[at].p.x() < 0.55) << k;
  EXPECT_GE(cp.coverage, 0.999);
  EXPECT_EQ(d.surface.faces.size(), 4u);
  // Without the lift the straight step would be judged as covering the gap's strip: measured
  // on a plate that fills the gap, the lifted path leaves it uncovered.
  TriangleMesh gap;
  gap.vertices = {Vec3(0.45, 0.0, 0), Vec3(0.65, 0.0, 0), Vec3(0.65, 0.4, 0), Vec3(0.45, 0.4, 0)};
  gap.faces = {{0, 1, 2}, {0, 2, 3}};
  std::vector<Vec3> poly;
  for (const auto& w : cp.waypoints) poly.push_back(w.p);
  coverage::MeasureOptions mo;
  mo.width_m = o.width;
  const double joined = coverage::MeasureCoverage(gap, poly, mo).coverage;
  mo.lifts = {at};
  const double lifted = coverage::MeasureCoverage(gap, poly, mo).coverage;
  std::printf("[ two-squares ] %zu waypoints, lift at %zu, coverage %.4f; the gap plate: %.4f joined, %.4f lifted\n",
              cp.waypoints.size(), at, cp.coverage, joined, lifted);
  EXPECT_GT(joined, 0.0);
  EXPECT_EQ(lifted, 0.0);
  // A third piece that cannot be charted (three faces on one edge, away from the others) is
  // left out with a warning; the two squares are still planned.
  TriangleMesh fin = m;
  const int o3 = static_cast<int>(fin.vertices.size());
  fin.vertices.insert(fin.vertices.end(), {Vec3(0, 1, 0), Vec3(0.2, 1, 0), Vec3(0.1, 1.15, 0), Vec3(0.1, 1, 0.15),
                                           Vec3(0.1, 0.9, 0.1)});
  fin.faces.push_back({o3, o3 + 1, o3 + 2});
  fin.faces.push_back({o3, o3 + 1, o3 + 3});
  fin.faces.push_back({o3, o3 + 1, o3 + 4});
  const CoveragePath with_fin = PlanCoverage(fin, "with-fin", o);
  EXPECT_EQ(with_fin.pieces, 2);
  EXPECT_GE(with_fin.coverage, 0.85);  // judged on every planned piece; the fin is not among them
}

}  // namespace
TEST(CoveragePlan, WorkBeyondTheBoundIsRefusedBeforeItIsDoneAndNamesTheUnitMistake) {
  // A plate of 0.3 m x 0.2 m in millimetres (300 x 200 "m"): about 5e7 waypoints at w = 0.05.
  // Refused at once with the estimate, the area, the width and the likely mistake; the same
  // plate in metres is planned.
  TriangleMesh mm;
  mm.vertices = {Vec3(0, 0, 0), Vec3(300, 0, 0), Vec3(300, 200, 0), Vec3(0, 200, 0)};
  mm.faces = {{0, 1, 2}, {0, 2, 3}};
  CoverageOptions o;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    PlanCoverage(mm, "plate_mm", o);
    FAIL() << "a 60000 m^2 plate at w = 0.05 m was planned";
  } catch (const Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    const std::string w = e.what();
    for (const char* s : {"plate_mm", "waypoints", "6e+04 m^2", "width 0.05 m", "max_waypoints 500000", "millimetres"})
      EXPECT_NE(w.find(s), std::string::npos) << s << " not in: " << w;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  TriangleMesh m = mm;
  for (auto& v : m.vertices) v *= 0.001;
  o.measure = false;
  EXPECT_NO_THROW(PlanCoverage(m, "plate", o));
  // The bound is the user's: a small one refuses the metre plate too, without the unit hint.
  o.max_waypoints = 10;
  try {
    PlanCoverage(m, "plate", o);
    FAIL() << "max_waypoints 10 was not enforced";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find("millimetres"), std::string::npos) << e.what();
  }
  o.max_waypoints = 0;
  EXPECT_THROW(PlanCoverage(m, "plate", o), Error);
}

}  // namespace sweep::planner
