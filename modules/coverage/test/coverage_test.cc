// Coverage module: the footprint measure against hand-computed cases, the paper's measure, and
// boustrophedon paths on generated maps checked with the independent footprint measure.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <random>

#include "sweep/core/check.h"
#include "sweep/coverage/coverage.h"
#include "sweep/geometry/polygon.h"
#include "sweep/geometry/surface_map.h"

namespace sweep::coverage {
namespace {

using geometry::Polygon2;
using geometry::SurfaceMap;
using geometry::TriangleMesh;

constexpr double kPi = 3.14159265358979323846;

// A planar polygon in z = 0 as a map (identity flattening).
SurfaceMap PlaneMap(const Polygon2& poly) {
  const auto faces = geometry::TriangulatePolygon2(poly);
  TriangleMesh m;
  std::vector<Vec2> uv;
  auto add = [&](const std::vector<Vec2>& r) {
    for (const auto& p : r) {
      m.vertices.emplace_back(p.x(), p.y(), 0);
      uv.push_back(p);
    }
  };
  add(poly.outer);
  for (const auto& h : poly.holes) add(h);
  m.faces = faces;
  return SurfaceMap(m, uv, "plane");
}

Polygon2 Rect(double a, double b) { return Polygon2{{{0, 0}, {a, 0}, {a, b}, {0, b}}, {}}; }

// A map on an (n + 1) x (m + 1) grid of vertices: `at(i, j)` gives a vertex and its plane
// point, each grid cell two triangles; faces for which `keep(centroid)` is false are left out,
// and so are the vertices no face uses.
SurfaceMap GridMap(int n, int m, const std::function<std::pair<Vec3, Vec2>(int, int)>& at,
                   const std::function<bool(const Vec3&)>& keep, const std::string& method) {
  TriangleMesh t;
  std::vector<Vec2> uv;
  for (int j = 0; j <= m; ++j) {
    for (int i = 0; i <= n; ++i) {
      const auto [p, q] = at(i, j);
      t.vertices.push_back(p);
      uv.push_back(q);
    }
  }
  const int row = n + 1;
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * row + i, b = a + 1, c = a + row, d = b + row;
      for (const std::array<int, 3>& f : {std::array<int, 3>{a, b, d}, std::array<int, 3>{a, d, c}}) {
        if (keep((t.vertices[f[0]] + t.vertices[f[1]] + t.vertices[f[2]]) / 3.0)) t.faces.push_back(f);
      }
    }
  }
  std::vector<int> map(t.vertices.size(), -1);
  TriangleMesh out;
  std::vector<Vec2> ouv;
  for (auto f : t.faces) {
    for (int& v : f) {
      if (map[v] < 0) {
        map[v] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(t.vertices[v]);
        ouv.push_back(uv[v]);
      }
      v = map[v];
    }
    out.faces.push_back(f);
  }
  return SurfaceMap(out, ouv, method);
}

// A (partial) cylinder of radius r about the z axis, angles [0, span], cut open along the
// first and last generator, uv by exact unrolling of the facets (chord per column). Faces
// whose centroid is within `hole_r` of `hole_c` are left out (a valve on the pipe).
SurfaceMap CylinderMap(double r, double h, double span, int n, int m, const Vec3& hole_c = Vec3::Zero(),
                       double hole_r = 0) {
  const double chord = 2 * r * std::sin(span / n / 2);
  return GridMap(
      n, m,
      [&](int i, int j) {
        const double a = span * i / n;
        return std::make_pair(Vec3(r * std::cos(a), r * std::sin(a), h * j / m), Vec2(chord * i, h * j / m));
      },
      [&](const Vec3& c) { return !(hole_r > 0 && (c - hole_c).norm() < hole_r); }, "hinge");
}

std::vector<Vec3> Positions(const SweepVariant& v) { return coverage::Positions(v.points); }

// Contract checks of a path on a map: steps <= w/2, points on the surface, unit normals
// consistent with the faces' orientation.
::testing::AssertionResult PathIsWellFormed(const SurfaceMap& map, const SweepVariant& v, double w) {
  if (v.points.size() < 2) return ::testing::AssertionFailure() << "path has " << v.points.size() << " points";
  for (std::size_t i = 0; i < v.points.size(); ++i) {
    const auto& q = v.points[i];
    if (i > 0 && (q.p - v.points[i - 1].p).norm() > 0.5 * w + 1e-9) {
      return ::testing::AssertionFailure() << "step " << i << " is " << (q.p - v.points[i - 1].p).norm() << " m > w/2";
    }
    if (std::abs(q.n.norm() - 1) > 1e-9) return ::testing::AssertionFailure() << "normal " << i << " not unit";
    const geometry::SurfacePoint sp = map.Locate(q.uv);
    if ((sp.p - q.p).norm() > 1e-6) {
      return ::testing::AssertionFailure() << "point " << i << " is " << (sp.p - q.p).norm() << " m off the surface";
    }
    if (sp.n.dot(q.n) < 0.9) return ::testing::AssertionFailure() << "normal " << i << " disagrees with the surface";
  }
  return ::testing::AssertionSuccess();
}

TEST(Measure, HandComputedSquare) {
  // Unit square; a single pass along y = 0.5 with w = 0.5 covers the band |y - 0.5| <= 0.25.
  const SurfaceMap sq = PlaneMap(Rect(1, 1));
  MeasureOptions mo;
  mo.width_m = 0.5;
  mo.min_samples = 200000;
  const CoverageReport one = MeasureCoverage(sq.mesh(), {{0, 0.5, 0}, {1, 0.5, 0}}, mo);
  EXPECT_NEAR(one.coverage, 0.5, 0.005);
  EXPECT_NEAR(one.max_gap_m, 0.5, 0.01);  // the edges y = 0 and y = 1
  EXPECT_NEAR(one.area_m2, 1, 1e-12);
  EXPECT_NEAR(one.length_ratio, 1 * 0.5 / 1, 1e-12);
  EXPECT_NEAR(one.mean_passes, 1, 1e-12);
  // Two lanes 0.5 apart at 0.25 and 0.75, joined at x = 1: covers all, largest gap 0.25 at
  // the corners (0, 0) and (0, 1).
  const CoverageReport two = MeasureCoverage(sq.mesh(), {{0, 0.25, 0}, {1, 0.25, 0}, {1, 0.75, 0}, {0, 0.75, 0}}, mo);
  EXPECT_EQ(two.coverage, 1.0);
  EXPECT_NEAR(two.max_gap_m, 0.25, 0.005);
  EXPECT_LE(two.max_gap_m, 0.25 + 1e-12);
  // A path off the surface by 0.3 m covers nothing.
  const CoverageReport off = MeasureCoverage(sq.mesh(), {{0, 0.5, 0.3}, {1, 0.5, 0.3}}, mo);
  EXPECT_EQ(off.coverage, 0.0);
  EXPECT_EQ(off.uncovered.size(), static_cast<std::size_t>(mo.keep_uncovered));
  EXPECT_THROW(MeasureCoverage(sq.mesh(), {}, mo), sweep::Error);
  mo.width_m = 0;
  EXPECT_THROW(MeasureCoverage(sq.mesh(), {{0, 0, 0}}, mo), sweep::Error);
}

TEST(Measure, PaperMeasureIsLenientWhereOursIsNot) {
  // Two straight lanes d apart, w = 0.1: the paper's triangle-strip estimate reads 100 % at
  // d = w (exact) but still 50 % at d = 2 w, where the true band coverage is 50 %; at d = 3 w
  // it reads 1/3 + ... (hand: a = b = w/2, h = 3w: 1 - (5/6)^2 + (1/6)^2 = 1/3).
  for (auto [d, expect] : {std::pair{0.1, 1.0}, std::pair{0.2, 0.5}, std::pair{0.3, 1.0 / 3}}) {
    std::vector<Vec3> a, b;
    for (int i = 0; i <= 20; ++i) {
      a.emplace_back(0.05 * i, 0, 0);
      b.emplace_back(0.05 * i, d, 0);
    }
    EXPECT_NEAR(PaperCoverage({a, b}, {{0, 1}}, 0.1), expect, 1e-9) << d;
  }
}

TEST(Sweep, FlatRectangle) {
  const SurfaceMap map = PlaneMap(Rect(1.0, 0.6));
  SweepOptions so;
  so.width_m = 0.05;
  const SweepPlan plan = PlanSweep(map, so);
  ASSERT_FALSE(plan.variants.empty());
  const SweepVariant& v = plan.variants.front();
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.999);
  EXPECT_LE(r.max_gap_m, 0.5 * so.width_m);
  EXPECT_LE(r.length_ratio, 1.10);
  EXPECT_NEAR(r.length_m, v.length_m, 1e-9);
  // lanes at most w apart: 0.6 / 0.05 = 12 lanes along the long side
  EXPECT_EQ(plan.lanes, 12);
  EXPECT_EQ(plan.cells, 1);
  // variants: distinct start corners, shortest first
  ASSERT_GE(plan.variants.size(), 2u);
  for (std::size_t i = 1; i < plan.variants.size(); ++i) {
    EXPECT_GE(plan.variants[i].length_m, plan.variants[0].length_m - 1e-12);
    EXPECT_NE(plan.variants[i].name, plan.variants[0].name);
    EXPECT_TRUE(PathIsWellFormed(map, plan.variants[i], so.width_m));
  }
  // overlap: lanes closer, more of them, coverage stays
  so.overlap = 0.3;
  const SweepPlan dense = PlanSweep(map, so);
  EXPECT_GE(dense.lanes, 18);
  EXPECT_GT(MeasureCoverage(map.mesh(), Positions(dense.variants.front()), mo).mean_passes, 1.2);
}

TEST(Sweep, LShapeWithHoles) {
  Polygon2 L{{{0, 0}, {1.0, 0}, {1.0, 0.4}, {0.4, 0.4}, {0.4, 1.0}, {0, 1.0}}, {}};
  L.holes.push_back({{0.6, 0.1}, {0.6, 0.25}, {0.75, 0.25}, {0.75, 0.1}});          // clockwise
  L.holes.push_back({{0.1, 0.6}, {0.1, 0.8}, {0.25, 0.85}, {0.3, 0.7}, {0.2, 0.6}});  // clockwise, slanted
  geometry::ValidatePolygon2(L, "L");
  const SurfaceMap map = PlaneMap(L);
  SweepOptions so;
  so.width_m = 0.04;
  const SweepPlan plan = PlanSweep(map, so);
  const SweepVariant& v = plan.variants.front();
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  EXPECT_GE(plan.cells, 3);  // the L and the holes split the sweep
  for (const auto& p : v.points) EXPECT_TRUE(geometry::Inside(map.boundary(), p.uv) ||
                                             [&] {
                                               double d;
                                               geometry::ClosestBoundaryPoint(map.boundary(), p.uv, &d);
                                               return d < 1e-6;
                                             }());
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.999);
  EXPECT_LE(r.max_gap_m, 0.5 * so.width_m * 1.2);
  EXPECT_LE(r.length_ratio, 1.10 + 0.15);  // transitions around holes cost extra on small shapes
}

TEST(Sweep, HalfCylinderLanesStayWApartOnTheSurface) {
  const SurfaceMap map = CylinderMap(0.2, 0.5, kPi, 64, 20);
  SweepOptions so;
  so.width_m = 0.05;
  const SweepPlan plan = PlanSweep(map, so);
  const SweepVariant& v = plan.variants.front();
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.995);
  EXPECT_LE(r.length_ratio, 1.10);
  // normals point away from the axis (the faces' orientation, counter-clockwise in uv)
  for (const auto& p : v.points) EXPECT_GT(p.n.dot(Vec3(p.p.x(), p.p.y(), 0)), 0);
}

TEST(Sweep, PipeWithValveHoleIsCoveredAroundTheHole) {
  // Full pipe cut along a generator, a valve of radius 0.06 m on its side.
  const double R = 0.15;
  const SurfaceMap map = CylinderMap(R, 0.8, 2 * kPi, 96, 40, Vec3(R * std::cos(2.0), R * std::sin(2.0), 0.4), 0.06);
  ASSERT_EQ(map.boundary().holes.size(), 1u);
  SweepOptions so;
  so.width_m = 0.04;
  const SweepPlan plan = PlanSweep(map, so);
  const SweepVariant& v = plan.variants.front();
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.995);
  EXPECT_LE(r.length_ratio, 1.10);
  // nothing of the path runs through the valve
  for (const auto& p : v.points) {
    EXPECT_GT((p.p - Vec3(R * std::cos(2.0), R * std::sin(2.0), 0.4)).norm(), 0.06 - 0.02);
  }
}

TEST(Sweep, LanesGoRoundASmallHoleInsteadOfSplittingTheSweep) {
  // A half cylinder 0.63 x 0.6 m with a hole of radius 0.09 m: lanes along the circumference
  // (12 at w = 0.05) of which 4 meet the hole. Split at the hole, the sweep is 4 cells whose
  // even lane counts force a transit across the chart; round the hole, it is one cell.
  const Vec3 centre(0, 0.2, 0.3);
  const SurfaceMap map = CylinderMap(0.2, 0.6, kPi, 96, 60, centre, 0.09);
  ASSERT_EQ(map.boundary().holes.size(), 1u);
  SweepOptions so;
  so.width_m = 0.05;
  const SweepPlan plan = PlanSweep(map, so);
  const SweepVariant& v = plan.variants.front();
  EXPECT_NE(v.name.find("round-holes"), std::string::npos) << v.name;
  EXPECT_EQ(plan.cells, 1);
  EXPECT_EQ(plan.lanes, 12);
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.995);
  EXPECT_LE(r.length_ratio, 1.18);  // 8.22 m; split, the shortest is 8.43 m (13 lanes along z)
  for (const auto& p : v.points) EXPECT_GT((p.p - centre).norm(), 0.09 - 0.02);
  // The split plans are still there to choose from, and longer.
  bool split_seen = false;
  for (const auto& other : plan.variants) {
    if (other.name.find("round-holes") != std::string::npos) continue;
    split_seen = true;
    EXPECT_GT(other.length_m, 1.02 * v.length_m);
  }
  EXPECT_TRUE(split_seen);
}

// A cone frustum (radius r0 at z = 0 to r1 at z = h) cut open along one generator, uv by
// unrolling: an annular sector, on which no family of straight lanes is parallel to the rims.
SurfaceMap ConeMap(double r0, double r1, double h, int n, int m) {
  const double slant = std::hypot(r0 - r1, h), k = (r0 - r1) / slant;  // sin of the half angle
  return GridMap(
      n, m,
      [&](int i, int j) {
        const double r = r0 + (r1 - r0) * j / m, rho = r / k, a = 2 * kPi * i / n;
        return std::make_pair(Vec3(r * std::cos(a), r * std::sin(a), h * j / m),
                              Vec2(rho * std::cos(k * a), rho * std::sin(k * a)));
      },
      [](const Vec3&) { return true; }, "unrolled");
}

TEST(GeodesicSweep, ConeLanesFollowTheRimsAndAreShort) {
  const SurfaceMap map = ConeMap(0.25, 0.10, 0.5, 96, 30);
  SweepOptions so;
  so.width_m = 0.05;
  const SweepPlan geo = PlanGeodesicSweep(map, so, 0.999);
  ASSERT_FALSE(geo.variants.empty());
  const SweepVariant& v = geo.variants.front();
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.999);
  EXPECT_LE(r.max_gap_m, 0.5 * so.width_m * 1.05);
  EXPECT_LE(r.length_ratio, 1.15);
  // rings round the cone: the slant height 0.52 m over a spacing of 0.98 w is 11 levels
  EXPECT_EQ(geo.lanes, 11);
  // the straight lanes of the same map cover it with a much longer path
  const SweepPlan straight = PlanSweep(map, so);
  const CoverageReport rs = MeasureCoverage(map.mesh(), Positions(straight.variants.front()), mo);
  EXPECT_GT(rs.length_ratio, 1.3 * r.length_ratio);
  for (std::size_t i = 1; i < geo.variants.size(); ++i) {
    EXPECT_GE(geo.variants[i].length_m, geo.variants[0].length_m - 1e-12);
    EXPECT_TRUE(PathIsWellFormed(map, geo.variants[i], so.width_m));
  }
}

// A 1.0 x 0.6 m plate meshed at 1 cm with a round hole of radius 0.1 m at (0.4, 0.3).
SurfaceMap PlateWithHole() {
  return GridMap(
      100, 60, [](int i, int j) { return std::make_pair(Vec3(0.01 * i, 0.01 * j, 0), Vec2(0.01 * i, 0.01 * j)); },
      [](const Vec3& c) { return std::hypot(c.x() - 0.4, c.y() - 0.3) >= 0.1; }, "plane");
}

TEST(GeodesicSweep, PlateWithAHoleIsCoveredAroundIt) {
  const SurfaceMap map = PlateWithHole();
  ASSERT_EQ(map.boundary().holes.size(), 1u);
  SweepOptions so;
  so.width_m = 0.05;
  const SweepPlan geo = PlanGeodesicSweep(map, so, 0.999);
  const SweepVariant& v = geo.variants.front();
  EXPECT_TRUE(PathIsWellFormed(map, v, so.width_m));
  MeasureOptions mo;
  mo.width_m = so.width_m;
  const CoverageReport r = MeasureCoverage(map.mesh(), Positions(v), mo);
  EXPECT_GE(r.coverage, 0.999);
  EXPECT_LE(r.length_ratio, 1.25);
  for (const auto& q : v.points) EXPECT_GT((q.p - Vec3(0.4, 0.3, 0)).norm(), 0.1 - 0.015);  // not over the hole
  // A coverage no path reaches: an error naming what each source achieved.
  try {
    PlanGeodesicSweep(map, so, 1.01);
    ADD_FAILURE() << "min_coverage 101 % accepted";
  } catch (const sweep::Error& e) {
    EXPECT_NE(std::string(e.what()).find("geodesic-side0 covers"), std::string::npos) << e.what();
  }
}

TEST(Sweep, BadOptions) {
  const SurfaceMap map = PlaneMap(Rect(1, 1));
  SweepOptions so;
  so.width_m = -1;
  EXPECT_THROW(PlanSweep(map, so), sweep::Error);
  so.width_m = 0.05;
  so.overlap = 1.0;
  EXPECT_THROW(PlanSweep(map, so), sweep::Error);
  so.overlap = std::nan("");
  try {
    PlanSweep(map, so);
    ADD_FAILURE() << "NaN overlap accepted";
  } catch (const sweep::Error& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sweep::coverage
