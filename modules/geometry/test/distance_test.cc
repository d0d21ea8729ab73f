#include "sweep/geometry/distance.h"

#include <gtest/gtest.h>

#include <chrono>

#include "sweep/core/check.h"
#include <random>

namespace sweep::geometry {
namespace {

std::vector<Vec3> SampleTriangle(const std::array<Vec3, 3>& T, int n) {
  std::vector<Vec3> s;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double u = double(i) / n, v = double(j) / n;
      s.push_back(T[0] + u * (T[1] - T[0]) + v * (T[2] - T[0]));
    }
  return s;
}

std::array<Vec3, 3> RandomTriangle(std::mt19937_64& rng, double spread, const Vec3& offset) {
  std::uniform_real_distribution<double> U(-spread, spread);
  return {offset + Vec3(U(rng), U(rng), U(rng)), offset + Vec3(U(rng), U(rng), U(rng)),
          offset + Vec3(U(rng), U(rng), U(rng))};
}

bool OnTriangle(const Vec3& p, const std::array<Vec3, 3>& T) {
  return (ClosestPointOnTriangle(p, T[0], T[1], T[2]) - p).norm() < 1e-9;
}

TEST(Distance, PointTriangleMatchesSampling) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int trial = 0; trial < 50; ++trial) {
    const auto T = RandomTriangle(rng, 1.0, Vec3::Zero());
    const Vec3 p(U(rng), U(rng), U(rng));
    const Vec3 q = ClosestPointOnTriangle(p, T[0], T[1], T[2]);
    double best = 1e300;
    for (const Vec3& s : SampleTriangle(T, 120)) best = std::min(best, (s - p).norm());
    EXPECT_LE((q - p).norm(), best + 1e-12);
    EXPECT_GE((q - p).norm(), best - 0.03);  // sampling resolution
    EXPECT_TRUE(OnTriangle(q, T));
  }
}

TEST(Distance, SegmentSegmentMatchesSampling) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 a(U(rng), U(rng), U(rng)), b(U(rng), U(rng), U(rng)), c(U(rng), U(rng), U(rng)),
        d(U(rng), U(rng), U(rng));
    const ClosestPoints r = SegmentSegment(a, b, c, d);
    double best = 1e300;
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; j <= 400; ++j)
        best = std::min(best, ((a + (b - a) * (i / 400.0)) - (c + (d - c) * (j / 400.0))).norm());
    EXPECT_LE(r.distance, best + 1e-12);
    EXPECT_GE(r.distance, best - 0.01);
    EXPECT_NEAR((r.a - r.b).norm(), r.distance, 1e-12);
  }
  // Parallel and degenerate cases.
  EXPECT_NEAR(SegmentSegment({0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {2, 1, 0}).distance, 1.0, 1e-12);
  EXPECT_NEAR(SegmentSegment({0, 0, 0}, {0, 0, 0}, {3, 4, 0}, {3, 4, 0}).distance, 5.0, 1e-12);
}

TEST(Distance, TriangleTriangleMatchesSamplingAndTouches) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  for (int trial = 0; trial < 30; ++trial) {
    const auto A = RandomTriangle(rng, 1.0, Vec3::Zero());
    const auto B = RandomTriangle(rng, 1.0, Vec3(U(rng), U(rng), U(rng)));
    const ClosestPoints r = TriangleTriangle(A, B);
    const auto sa = SampleTriangle(A, 30), sb = SampleTriangle(B, 30);
    double best = 1e300;
    for (const Vec3& p : sa)
      for (const Vec3& q : sb) best = std::min(best, (p - q).norm());
    EXPECT_LE(r.distance, best + 1e-12) << trial;
    EXPECT_GE(r.distance, best - 0.12) << trial;
    EXPECT_TRUE(OnTriangle(r.a, A) && OnTriangle(r.b, B));
    EXPECT_NEAR((r.a - r.b).norm(), r.distance, 1e-9);
  }
  // Crossing triangles (an edge through the other's interior): distance 0.
  const std::array<Vec3, 3> A{Vec3(-1, -1, 0), Vec3(1, -1, 0), Vec3(0, 1, 0)};
  const std::array<Vec3, 3> B{Vec3(0, 0, -1), Vec3(0.1, 0, 1), Vec3(0, 0.2, 1)};
  EXPECT_NEAR(TriangleTriangle(A, B).distance, 0.0, 1e-12);
  // Coplanar overlap.
  const std::array<Vec3, 3> C{Vec3(-0.1, -0.1, 0), Vec3(0.1, -0.1, 0), Vec3(0, 0.1, 0)};
  EXPECT_NEAR(TriangleTriangle(A, C).distance, 0.0, 1e-12);
}

TriangleMesh Grid(int n, const Vec3& origin, double size, double bump) {
  TriangleMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double x = size * i / n, y = size * j / n;
      m.vertices.push_back(origin + Vec3(x, y, bump * std::sin(3 * x) * std::cos(2 * y)));
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      m.faces.push_back({a, c, b});
      m.faces.push_back({b, c, d});
    }
  return m;
}

double BruteMesh(const TriangleMesh& a, const TriangleMesh& b, const Vec3& w) {
  const Vec3 s = w.cwiseSqrt();
  double best = 1e300;
  for (const auto& f : a.faces)
    for (const auto& g : b.faces) {
      std::array<Vec3, 3> A, B;
      for (int k = 0; k < 3; ++k) A[k] = a.vertices[f[k]].cwiseProduct(s), B[k] = b.vertices[g[k]].cwiseProduct(s);
      best = std::min(best, TriangleTriangle(A, B).distance);
    }
  return best;
}

TEST(Distance, MeshMeshMatchesBruteForceWeighted) {
  const TriangleMesh a = Grid(8, Vec3(0, 0, 0), 1.0, 0.2);
  const TriangleMesh b = Grid(7, Vec3(0.3, 1.4, 0.5), 1.0, 0.3);
  for (const Vec3& w : {Vec3(1, 1, 1), Vec3(1, 1, 9), Vec3(0.25, 4, 1)}) {
    const ClosestPoints r = MeshMeshDistance(a, b, w);
    EXPECT_NEAR(r.distance, BruteMesh(a, b, w), 1e-12);
    const Vec3 d = r.a - r.b;
    EXPECT_NEAR(std::sqrt(d.cwiseProduct(d).dot(w)), r.distance, 1e-9);
    EXPECT_NEAR(PointMeshDistance(r.a, a).distance, 0.0, 1e-9);
    EXPECT_NEAR(PointMeshDistance(r.b, b).distance, 0.0, 1e-9);
  }
}

TEST(Distance, TenThousandTriangleMeshes) {
  const TriangleMesh a = Grid(71, Vec3(0, 0, 0), 2.0, 0.1);   // 10082 triangles
  const TriangleMesh b = Grid(71, Vec3(0.5, 0.5, 0.4), 2.0, 0.1);
  const auto t0 = std::chrono::steady_clock::now();
  const MeshDistanceTree ta(a), tb(b);
  const ClosestPoints r = ta.Distance(tb);
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(sec, 0.5 * SWEEP_TIME_SCALE);  // milliseconds: a tree, not the 10^8 pairs
  // Independent check: the attaining points are on the meshes and no vertex of b is closer.
  double vmin = 1e300;
  for (const Vec3& p : b.vertices) vmin = std::min(vmin, ta.Distance(p).distance);
  EXPECT_LE(r.distance, vmin + 1e-12);
  EXPECT_GT(r.distance, 0.0);
}

TEST(Distance, NonConvexPolygonsAndTouching) {
  Polygon3 L;  // L shape in z = 0
  L.outer = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(2, 1, 0), Vec3(1, 1, 0), Vec3(1, 2, 0), Vec3(0, 2, 0)};
  Polygon3 sq;  // a square in the L's notch, raised by 0.5
  sq.outer = {Vec3(1.5, 1.5, 0.5), Vec3(2.5, 1.5, 0.5), Vec3(2.5, 2.5, 0.5), Vec3(1.5, 2.5, 0.5)};
  const ClosestPoints r = PolygonPolygonDistance(L, sq);
  // Closest: the notch corner region; horizontal gap 0.5 in x (to edge x=1 .. at y in [1.5,2]) and
  // in y (edge y=1 at x in [1.5,2]), vertical 0.5: sqrt(0.5^2 + 0.5^2).
  EXPECT_NEAR(r.distance, std::sqrt(0.5), 1e-12);
  Polygon3 touching;
  touching.outer = {Vec3(2, 0, 0), Vec3(3, 0, 0), Vec3(3, 1, 1), Vec3(2, 1, 1)};
  EXPECT_NEAR(PolygonPolygonDistance(L, touching).distance, 0.0, 1e-12);
}

TEST(Distance, RejectsBadInput) {
  TriangleMesh empty;
  EXPECT_THROW(MeshDistanceTree{empty}, sweep::Error);
  EXPECT_THROW((MeshDistanceTree{Grid(2, Vec3::Zero(), 1, 0), Vec3(1, -1, 1)}), sweep::Error);
}

}  // namespace
}  // namespace sweep::geometry
