#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "sweep/core/check.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/surface/surface.h"

namespace sweep::surface {
namespace {

using geometry::MeshArea;

constexpr double kPi = 3.14159265358979323846;

// Open tube: n segments around, m rings along z; quads split into two triangles.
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
      const int c = a + segs, d = b + segs;
      t.faces.push_back({a, c, d});
      t.faces.push_back({a, d, b});
    }
  }
  return t;
}

double MaxEdgeError(const SurfaceMap& map) {
  double e = 0;
  const auto& m = map.mesh();
  for (const auto& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      e = std::max(e, std::abs((map.uv()[a] - map.uv()[b]).norm() - (m.vertices[a] - m.vertices[b]).norm()));
    }
  }
  return e;
}

TEST(Clean, MergesDropsAndKeepsLargest) {
  TriangleMesh soup;
  // two triangles of a unit square as an unshared soup, plus a duplicate and a degenerate face
  const Vec3 p[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (int k : {0, 1, 2, 0, 2, 3}) soup.vertices.push_back(p[k] + Vec3(1e-9, 0, 0));
  soup.faces = {{0, 1, 2}, {3, 4, 5}, {0, 1, 2}, {0, 0, 1}};
  // a tiny far-away component
  const int base = static_cast<int>(soup.vertices.size());
  soup.vertices.push_back({5, 5, 5});
  soup.vertices.push_back({5.01, 5, 5});
  soup.vertices.push_back({5, 5.01, 5});
  soup.faces.push_back({base, base + 1, base + 2});
  CleanReport rep;
  const TriangleMesh m = CleanMesh(soup, CleanOptions{}, &rep);
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(rep.merged_vertices, 2);
  EXPECT_EQ(rep.duplicate_faces, 1);
  EXPECT_EQ(rep.degenerate_faces, 1);
  EXPECT_EQ(rep.dropped_components, 1);
  EXPECT_NEAR(MeshArea(m), 1.0, 1e-6);
  TriangleMesh empty;
  EXPECT_THROW(CleanMesh(empty, CleanOptions{}), sweep::Error);
}

TEST(Orient, TubeNormalsPointAwayFromTheAxis) {
  TriangleMesh t = Tube(0.1, 0.5, 24, 10);
  std::mt19937 rng(3);
  for (auto& f : t.faces) {
    if (rng() % 2) std::swap(f[1], f[2]);
  }
  const std::string rule = OrientMesh(t, OrientOptions{});
  EXPECT_NE(rule.find("tube"), std::string::npos);
  for (const auto& f : t.faces) {
    const Vec3 n = (t.vertices[f[1]] - t.vertices[f[0]]).cross(t.vertices[f[2]] - t.vertices[f[0]]);
    const Vec3 c = (t.vertices[f[0]] + t.vertices[f[1]] + t.vertices[f[2]]) / 3.0;
    EXPECT_GT(n.dot(Vec3(c.x(), c.y(), 0)), 0);
  }
  // with a viewpoint inside the pipe the normals turn inwards
  OrientOptions inside;
  inside.viewpoint = Vec3(0, 0, 0.25);
  OrientMesh(t, inside);
  const auto& f = t.faces[5];
  const Vec3 n = (t.vertices[f[1]] - t.vertices[f[0]]).cross(t.vertices[f[2]] - t.vertices[f[0]]);
  EXPECT_LT(n.dot(Vec3(t.vertices[f[0]].x(), t.vertices[f[0]].y(), 0)), 0);
}

TEST(Topology, KindsAndCuts) {
  const TriangleMesh tube = Tube(0.1, 0.5, 24, 10);
  const Topology t = AnalyseTopology(tube);
  EXPECT_EQ(t.kind, "tube");
  EXPECT_EQ(t.boundary_loops, 2);
  for (double turning : t.loop_turning_rad) EXPECT_NEAR(turning, 0, 1e-9);
  const CutResult cut = CutToDisk(tube);
  ASSERT_EQ(cut.seams.size(), 1u);
  EXPECT_EQ(cut.seams[0].size(), 11u);  // a generator line: one vertex per ring
  EXPECT_EQ(cut.mesh.vertices.size(), tube.vertices.size() + 11);
  EXPECT_EQ(AnalyseTopology(cut.mesh).kind, "disk");
  // closed: a tube with both ends capped by fans
  TriangleMesh closed = tube;
  const int n = 24, m = 10;
  closed.vertices.emplace_back(0, 0, 0);
  closed.vertices.emplace_back(0, 0, 0.5);
  const int c0 = static_cast<int>(closed.vertices.size()) - 2, c1 = c0 + 1;
  for (int i = 0; i < n; ++i) {
    closed.faces.push_back({c0, (i + 1) % n, i});
    closed.faces.push_back({c1, m * n + i, m * n + (i + 1) % n});
  }
  EXPECT_EQ(AnalyseTopology(closed).kind, "closed");
  const CutResult cc = CutToDisk(closed);
  EXPECT_EQ(AnalyseTopology(cc.mesh).kind, "disk");
  FlattenReport rep;
  const SurfaceMap map = Flatten(cc.mesh, FlattenOptions{}, &rep);
  EXPECT_EQ(rep.method, "lscm");
  EXPECT_NEAR(map.area2(), map.area3(), 1e-9 * map.area3());
  // genus 1: a torus
  auto make_torus = [](int a, int b) {
    TriangleMesh t;
    for (int i = 0; i < a; ++i) {
      for (int j = 0; j < b; ++j) {
        const double u = 2 * kPi * i / a, v = 2 * kPi * j / b;
        t.vertices.emplace_back((1 + 0.3 * std::cos(v)) * std::cos(u), (1 + 0.3 * std::cos(v)) * std::sin(u),
                                0.3 * std::sin(v));
      }
    }
    for (int i = 0; i < a; ++i) {
      for (int j = 0; j < b; ++j) {
        const int p = i * b + j, q = ((i + 1) % a) * b + j, r = i * b + (j + 1) % b, s = ((i + 1) % a) * b + (j + 1) % b;
        t.faces.push_back({p, q, s});
        t.faces.push_back({p, s, r});
      }
    }
    return t;
  };
  // A torus is cut along two loops through one vertex (a meridian and a longitude of the
  // grid) into one disk, every face kept, every vertex copy mapped to its original.
  const TriangleMesh torus = make_torus(12, 8);
  const CutResult tc = CutToDisk(torus);
  const Topology tt = AnalyseTopology(tc.mesh);
  EXPECT_EQ(tt.kind, "disk");
  EXPECT_EQ(tt.boundary_loops, 1);
  EXPECT_EQ(tc.mesh.faces.size(), torus.faces.size());
  ASSERT_EQ(tc.seams.size(), 2u);
  std::set<std::pair<int, int>> loop_edges;
  double loops_length = 0;
  for (const auto& seam : tc.seams) {
    EXPECT_EQ(seam.front(), seam.back());  // a closed loop
    for (std::size_t i = 0; i + 1 < seam.size(); ++i) {
      loop_edges.insert(std::minmax(seam[i], seam[i + 1]));
      loops_length += (torus.vertices[seam[i]] - torus.vertices[seam[i + 1]]).norm();
    }
  }
  // No longer than the grid's meridian and outer longitude through the same vertex (the
  // greedy loops are the shortest: the longitude may cut across the hole's side).
  const double meridian = 8 * 2 * 0.3 * std::sin(kPi / 8), longitude = 12 * 2 * 1.3 * std::sin(kPi / 12);
  EXPECT_LE(loops_length, meridian + longitude + 1e-9);
  // No slit: every original edge on the disk's boundary is there exactly twice (both sides of
  // the cut), and the loops' edges are all cut.
  {
    const auto bl = geometry::BoundaryLoops(tc.mesh);
    ASSERT_EQ(bl.size(), 1u);
    std::map<std::pair<int, int>, int> sides;
    for (std::size_t i = 0; i < bl[0].size(); ++i)
      ++sides[std::minmax(tc.original_vertex[bl[0][i]], tc.original_vertex[bl[0][(i + 1) % bl[0].size()]])];
    for (const auto& [e, k] : sides) EXPECT_EQ(k, 2) << e.first << "-" << e.second;
    for (const auto& e : loop_edges) EXPECT_EQ(sides.count(e), 1u) << e.first << "-" << e.second;
  }
  for (std::size_t v = 0; v < tc.mesh.vertices.size(); ++v) {
    EXPECT_EQ(tc.mesh.vertices[v], torus.vertices[tc.original_vertex[v]]);
  }
  // With a hole (a face pair removed): genus 1 and a boundary loop. The loops cut the handle,
  // not round the hole: one component, genus 0, the hole still a hole or merged with the cut.
  TriangleMesh holed = torus;
  holed.faces.erase(holed.faces.begin(), holed.faces.begin() + 2);
  ASSERT_EQ(AnalyseTopology(holed).genus, 1);
  const CutResult hc = CutToDisk(holed);
  EXPECT_EQ(AnalyseTopology(hc.mesh).genus, 0);
  EXPECT_EQ(AnalyseTopology(hc.mesh).components, 1);
  EXPECT_EQ(hc.mesh.faces.size(), holed.faces.size());
  // A torus whose hole's rim lies on the shortest loops (a row of faces removed along the
  // inner equator: the meridians all pass by the rim): still cut, one component, genus 0.
  {
    TriangleMesh rim = torus;
    std::vector<std::array<int, 3>> keep;
    for (std::size_t f = 0; f < rim.faces.size(); ++f)
      if ((f / 2) % 8 != 4 || (f / 2) / 8 >= 6) keep.push_back(rim.faces[f]);  // j = 4, i < 6
    rim.faces = keep;  // half of the inner equator's band: a long hole, the handle still there
    const Topology rt = AnalyseTopology(rim);
    ASSERT_EQ(rt.components, 1);
    ASSERT_EQ(rt.genus, 1);
    const CutResult rc = CutToDisk(rim);
    EXPECT_EQ(AnalyseTopology(rc.mesh).genus, 0);
    EXPECT_EQ(AnalyseTopology(rc.mesh).components, 1);
  }
  // Genus 2: two holed tori joined by a tube between their holes. Four loops, one disk.
  TriangleMesh two = holed;
  {
    TriangleMesh other = torus;
    other.faces.erase(other.faces.begin() + 6 * 16, other.faces.begin() + 6 * 16 + 2);  // at u = pi
    const int off = static_cast<int>(two.vertices.size());
    for (const auto& p : other.vertices) two.vertices.emplace_back(p.x() + 2.6, p.y(), p.z());
    for (const auto& f : other.faces) two.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
    const auto h1 = geometry::BoundaryLoops(holed)[0];
    auto h2 = geometry::BoundaryLoops(other)[0];
    ASSERT_EQ(h1.size(), 4u);
    ASSERT_EQ(h2.size(), 4u);
    for (int k = 0; k < 4; ++k) {
      const int a = h1[k], b = h1[(k + 1) % 4], c = h2[(4 - k) % 4] + off, d = h2[(3 - k + 4) % 4] + off;
      two.faces.push_back({b, a, c});
      two.faces.push_back({b, c, d});
    }
  }
  ASSERT_EQ(AnalyseTopology(two).genus, 2);
  ASSERT_EQ(AnalyseTopology(two).non_manifold_edges, 0);
  const CutResult gc = CutToDisk(two);
  EXPECT_EQ(gc.seams.size(), 4u);
  EXPECT_EQ(AnalyseTopology(gc.mesh).kind, "disk");
  EXPECT_EQ(AnalyseTopology(gc.mesh).boundary_loops, 1);
  EXPECT_EQ(gc.mesh.faces.size(), two.faces.size());
  // The surface model keeps the fine torus as one chart (no feature edges at 40 degrees: one
  // part of genus 1, cut along its loops and flattened with low distortion).
  const TriangleMesh fine = make_torus(64, 24);
  const PreparedSurface ps = PrepareSurface(fine, SurfaceOptions{});
  EXPECT_EQ(ps.topology.genus, 1);
  EXPECT_EQ(ps.decomposed_parts, 0);
  ASSERT_EQ(ps.charts.size(), 1u);
  EXPECT_EQ(ps.charts[0].seams, 2);
  EXPECT_EQ(ps.charts[0].map.mesh().faces.size(), fine.faces.size());
  EXPECT_NEAR(ps.charts[0].map.area3(), geometry::MeshArea(fine), 1e-9 * geometry::MeshArea(fine));
  // A torus whose hole is almost closed (R = 1, r = 0.9: the inner side ~20x shorter than the
  // outer one): however it is charted, into disk charts that hold every face.
  const auto horn = [&] {
    TriangleMesh t = make_torus(96, 32);
    for (auto& p : t.vertices) {  // r 0.3 -> 0.9 about the tube's centre line
      const Vec3 c = Vec3(p.x(), p.y(), 0).normalized();
      p = c + 3.0 * (p - c);
    }
    return t;
  }();
  const PreparedSurface hs = PrepareSurface(horn, SurfaceOptions{});
  EXPECT_EQ(hs.topology.genus, 1);
  EXPECT_EQ(hs.dropped_area, 0.0);
  std::size_t faces = 0;
  for (const auto& c : hs.charts) {
    const Topology ct = AnalyseTopology(c.map.mesh());
    EXPECT_EQ(ct.genus, 0);
    EXPECT_EQ(ct.components, 1);
    EXPECT_GE(ct.boundary_loops, 1);
    faces += c.map.mesh().faces.size();
  }
  EXPECT_EQ(faces, horn.faces.size());
}

TEST(Flatten, CylinderUnrollsExactlyAndPaperShortens) {
  const TriangleMesh tube = Tube(0.15, 0.6, 48, 12);
  const CutResult cut = CutToDisk(tube);
  FlattenReport rep;
  const SurfaceMap map = Flatten(cut.mesh, FlattenOptions{}, &rep);
  EXPECT_EQ(rep.method, "hinge");
  EXPECT_LT(MaxEdgeError(map), 1e-9);
  EXPECT_NEAR(rep.sigma_min, 1, 1e-9);
  EXPECT_NEAR(rep.sigma_max, 1, 1e-9);
  // the unrolled strip is a rectangle: perimeter length x height
  const double chord = 2 * 0.15 * std::sin(kPi / 48);
  EXPECT_NEAR(map.area2(), 48 * chord * 0.6, 1e-9);
  FlattenOptions paper;
  paper.method = "paper";
  FlattenReport prep;
  const SurfaceMap pm = Flatten(cut.mesh, paper, &prep);
  EXPECT_EQ(prep.method, "paper");
  EXPECT_GT(prep.max_edge_error_rel, 1e-3);
  EXPECT_LT(pm.area2(), map.area2() * 0.999);
  EXPECT_GT(prep.sigma_max, 1.001);  // uv shorter than 3D: d p3 / d uv stretches
}

TEST(Flatten, PaperMethodShortensByTheCosineOfTheDihedral) {
  // Two triangles sharing the edge (0,0,0)-(1,0,0), folded by angle theta.
  for (double theta : {0.1, 0.4, 0.9}) {
    TriangleMesh m;
    m.vertices = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.8, 0}, {0.4, -0.7 * std::cos(theta), 0.7 * std::sin(theta)}};
    m.faces = {{0, 1, 2}, {1, 0, 3}};
    FlattenOptions paper;
    paper.method = "paper";
    const SurfaceMap pm = Flatten(m, paper);
    const SurfaceMap hm = Flatten(m, FlattenOptions{});
    // Whichever face is placed first, the other's apex is projected: the product of the two
    // apex heights over the hinge is 0.8 x 0.7 x cos(theta) (paper) or 0.8 x 0.7 (hinge).
    auto heights = [](const SurfaceMap& s) {
      const Vec2 a = s.uv()[0], b = s.uv()[1];
      const Vec2 e = (b - a).normalized();
      auto h = [&](const Vec2& c) { return std::abs(e.x() * (c - a).y() - e.y() * (c - a).x()); };
      return h(s.uv()[2]) * h(s.uv()[3]);
    };
    EXPECT_NEAR(heights(pm), 0.56 * std::cos(theta), 1e-12) << theta;
    EXPECT_NEAR(heights(hm), 0.56, 1e-12) << theta;
  }
}

TEST(Flatten, SphereCapUsesLscmWithBoundedDistortion) {
  const TriangleMesh cap = SphereCap(0.5, 0.8, 16, 48);
  FlattenReport rep;
  const SurfaceMap map = Flatten(cap, FlattenOptions{}, &rep);
  EXPECT_EQ(rep.method, "lscm");
  EXPECT_GT(rep.max_angle_defect_rad, 1e-4);
  EXPECT_NEAR(map.area2(), map.area3(), 1e-9 * map.area3());
  EXPECT_LT(rep.sigma_max, 1.3);
  EXPECT_GT(rep.sigma_min, 0.75);
  FlattenOptions forced;
  forced.method = "nonsense";
  EXPECT_THROW(Flatten(cap, forced), sweep::Error);
}

TEST(Meshing, PlaneAndCylinderClouds) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.0005);
  PointCloud plane;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 30; ++j) plane.points.emplace_back(0.01 * i + noise(rng), 0.01 * j + noise(rng), 0.3 + noise(rng));
  }
  std::string model;
  const TriangleMesh pm = MeshPointCloud(plane, MeshingOptions{}, &model);
  EXPECT_EQ(model, "plane");
  EXPECT_NEAR(MeshArea(pm), 0.39 * 0.29, 0.01);
  PointCloud cyl;
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 30; ++j) {
      const double a = 2 * kPi * i / 60;
      cyl.points.emplace_back(0.1 * std::cos(a), 0.1 * std::sin(a), 0.01 * j);
      cyl.normals.emplace_back(std::cos(a), std::sin(a), 0);
    }
  }
  const TriangleMesh cm = MeshPointCloud(cyl, MeshingOptions{}, &model);
  EXPECT_EQ(model, "cylinder");
  // cut at one angular gap: 59 of 60 columns of quads
  EXPECT_NEAR(MeshArea(cm), 59.0 / 60.0 * 2 * kPi * 0.1 * 0.29, 0.01);
  for (const auto& f : cm.faces) {
    const Vec3 n = (cm.vertices[f[1]] - cm.vertices[f[0]]).cross(cm.vertices[f[2]] - cm.vertices[f[0]]);
    const Vec3 c = cm.vertices[f[0]];
    EXPECT_GT(n.dot(Vec3(c.x(), c.y(), 0)), 0);
  }
  PointCloud sparse;
  sparse.points = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(MeshPointCloud(sparse, MeshingOptions{}), sweep::Error);
}

TEST(Meshing, ScannedPlaneWithAHoleAndSpeckleBecomesOneManifoldDiskWithAHole) {
  // A table top as a TSDF gives it: 0.6 x 0.4 m at ~1 cm, 2 mm noise, points missing at random
  // (5 %), no points where a 0.12 m object stands, and a few stray points around it. The
  // Delaunay route made handles of such speckle (genus 1..11 on TUM fr1_rpy's desk and floor).
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.002);
  std::uniform_real_distribution<double> uni(0, 1);
  PointCloud table;
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 40; ++j) {
      const double x = 0.01 * i + noise(rng), y = 0.01 * j + noise(rng);
      if (std::hypot(x - 0.3, y - 0.2) < 0.06 && uni(rng) > 0.03) continue;  // the object's footprint
      if (uni(rng) < 0.05) continue;
      table.points.emplace_back(x, y, 0.75 + noise(rng));
    }
  std::string model;
  const TriangleMesh m = MeshPointCloud(table, MeshingOptions{}, &model);
  EXPECT_EQ(model, "plane");
  const Topology t = AnalyseTopology(m);
  EXPECT_EQ(t.non_manifold_edges, 0);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(t.boundary_loops, 2) << "the outline and the object's footprint";
  EXPECT_NEAR(MeshArea(m), 0.6 * 0.4 - M_PI * 0.06 * 0.06, 0.025);
  for (const auto& v : m.vertices) EXPECT_NEAR(v.z(), 0.75, 0.005);  // on the fitted plane
  // It is a surface the coverage planner takes: it cuts into a disk without error.
  EXPECT_NO_THROW(CutToDisk(m));
}

TEST(Meshing, TwoNoisySheetsOfAnObjectBecomeOneImplicitSheet) {
  // A sphere cap down to 30 degrees below the equator (no height field over any plane), scanned
  // twice by frames that registered 4 mm apart: two sheets of points with their normals, as a
  // TSDF of a real object gives them. A reconstruction through the points (advancing front)
  // keeps both sheets and doubles the area; the implicit surface is one sheet between them.
  const double R = 0.15, max_polar = 2 * kPi / 3;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.0015);
  PointCloud cloud;
  for (double offset : {0.0, 0.004}) {
    for (double p = 0; p <= max_polar; p += 0.006 / R) {
      const int segs = std::max(1, static_cast<int>(2 * kPi * R * std::sin(p) / 0.006));
      for (int i = 0; i < segs; ++i) {
        const double a = 2 * kPi * (i + 0.5 * offset / 0.004) / segs;
        const Vec3 n(std::sin(p) * std::cos(a), std::sin(p) * std::sin(a), std::cos(p));
        cloud.points.push_back((R + offset + noise(rng)) * n);
        cloud.normals.push_back(n);
      }
    }
  }
  std::string model;
  const TriangleMesh m = MeshPointCloud(cloud, MeshingOptions{}, &model);
  EXPECT_EQ(model, "implicit");
  const double area = 2 * kPi * R * R * (1 - std::cos(max_polar));
  EXPECT_NEAR(MeshArea(m), area, 0.08 * area) << "one sheet, not two";
  const Topology t = AnalyseTopology(m);
  EXPECT_EQ(t.non_manifold_edges, 0);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(t.boundary_loops, 1);
  int outward = 0;
  for (const auto& f : m.faces) {
    const Vec3 fn = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
    outward += fn.dot(m.vertices[f[0]]) > 0;
    EXPECT_NEAR(m.vertices[f[0]].norm(), R + 0.002, 0.004);  // between the sheets
  }
  // Faces along the points' normals (a few at the rim, where the level set bends round the
  // sheet's edge, may face sideways).
  EXPECT_GE(outward, 0.995 * static_cast<double>(m.faces.size()));
  EXPECT_NO_THROW(PrepareSurface(m, SurfaceOptions{}));
  PointCloud bare;
  bare.points = cloud.points;
  EXPECT_THROW(MeshOrientedPoints(bare, 0.01), sweep::Error);
  EXPECT_THROW(MeshOrientedPoints(cloud, 0.0), sweep::Error);
  EXPECT_THROW(MeshOrientedPoints(cloud, 0.01, 4.0), sweep::Error);  // trim beyond 3 steps
  EXPECT_THROW(MeshOrientedPoints(cloud, 1e-8), sweep::Error);  // 0.3 m in 1e-8 m steps: too many
  // Points that are not finite or have no normal take no part (and do not crash the grid).
  PointCloud dirty = cloud;
  dirty.points.emplace_back(std::nan(""), 0.0, 0.0);
  dirty.normals.emplace_back(0.0, 0.0, 1.0);
  dirty.points.emplace_back(std::numeric_limits<double>::infinity(), 0.0, 0.0);
  dirty.normals.emplace_back(0.0, 0.0, 1.0);
  dirty.points.emplace_back(0.0, 0.0, 0.5);
  dirty.normals.emplace_back(0.0, 0.0, 0.0);
  const TriangleMesh dm = MeshOrientedPoints(dirty, 0.01, 1.6), clean = MeshOrientedPoints(cloud, 0.01, 1.6);
  EXPECT_EQ(dm.faces.size(), clean.faces.size());
  EXPECT_DOUBLE_EQ(MeshArea(dm), MeshArea(clean));
  EXPECT_NEAR(MeshArea(dm), area, 0.1 * area);
  for (const auto& v : dm.vertices) EXPECT_TRUE(v.allFinite());
}

TEST(Prepare, ClosedCylinderSplitsIntoSideAndCaps) {
  // A closed cylinder (tube + two fan caps): one seam-cut LSCM chart would be badly
  // distorted, so it is split at its 90 degree rims into a side (cut, hinge-unrolled) and caps.
  TriangleMesh closed = Tube(0.1, 0.5, 32, 10);
  const int n = 32, m = 10;
  closed.vertices.emplace_back(0, 0, 0);
  closed.vertices.emplace_back(0, 0, 0.5);
  const int c0 = static_cast<int>(closed.vertices.size()) - 2, c1 = c0 + 1;
  for (int i = 0; i < n; ++i) {
    closed.faces.push_back({c0, (i + 1) % n, i});
    closed.faces.push_back({c1, m * n + i, m * n + (i + 1) % n});
  }
  const PreparedSurface s = PrepareSurface(closed, SurfaceOptions{});
  EXPECT_TRUE(s.split);
  ASSERT_EQ(s.charts.size(), 3u);
  EXPECT_EQ(s.charts[0].topology.kind, "tube");
  EXPECT_EQ(s.charts[0].flatten.method, "hinge");
  EXPECT_EQ(s.charts[0].seams, 1);
  for (const auto& c : s.charts) {
    EXPECT_NEAR(c.flatten.sigma_max, 1, 1e-9);
    EXPECT_NEAR(c.flatten.sigma_min, 1, 1e-9);
  }
  // normals: out of the volume (closed: positive volume), not averaged across the rims
  for (const auto& c : s.charts) {
    const auto& cm = c.map.mesh();
    for (std::size_t v = 0; v < cm.vertices.size(); ++v) {
      const Vec3& p = cm.vertices[v];
      const Vec3& nv = cm.vertex_normals[v];
      if (std::abs(nv.z()) > 0.5) {
        EXPECT_NEAR(std::abs(nv.z()), 1, 1e-9);
        EXPECT_GT(nv.z() * (p.z() - 0.25), 0);
      } else {
        EXPECT_NEAR(nv.z(), 0, 1e-9);
        EXPECT_GT(nv.dot(Vec3(p.x(), p.y(), 0)), 0);
      }
    }
  }
  // ... and it is also cut whole, between its cap centres (the ends along its axis), for a
  // planner that covers it ring by ring: one chart holding every face, its seam running from
  // one cap centre to the other.
  ASSERT_TRUE(s.whole.has_value());
  const auto& wm = s.whole->map.mesh();
  EXPECT_EQ(wm.faces.size(), closed.faces.size());
  EXPECT_EQ(s.whole->seams, 1);
  EXPECT_EQ(AnalyseTopology(wm).kind, "disk");
  const std::vector<double> angle = geometry::VertexAngleSums(wm);
  std::vector<Vec3> tips;  // boundary vertices with faces all round them: the seam's ends
  const auto whole_loops = geometry::BoundaryLoops(wm);
  ASSERT_EQ(whole_loops.size(), 1u);
  for (int v : whole_loops[0])
    if (angle[v] > 1.9 * kPi) tips.push_back(wm.vertices[v]);
  ASSERT_EQ(tips.size(), 2u);
  EXPECT_NEAR(tips[0].head<2>().norm() + tips[1].head<2>().norm(), 0, 1e-12);
  EXPECT_NEAR(std::abs(tips[0].z() - tips[1].z()), 0.5, 1e-12);
  // An open surface, or one left whole, has no such alternative.
  EXPECT_FALSE(PrepareSurface(Tube(0.1, 0.5, 32, 10), SurfaceOptions{}).whole.has_value());
  // SplitAtFeatureEdges alone: a flat sheet stays one chart
  EXPECT_EQ(SplitAtFeatureEdges(Tube(0.1, 0.5, 400, 2), 0.7).size(), 1u);
}

// A 1 x 0.6 m plate meshed at 1 cm (random diagonals, orientation flipped on every other row
// before orienting) with two square holes: 2 x 2 cm at (0.2, 0.3) and 10 x 10 cm at (0.7, 0.3).
TriangleMesh PlateWithTwoHoles() {
  TriangleMesh t;
  const int nx = 100, ny = 60;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) t.vertices.emplace_back(0.01 * i, 0.01 * j, 0.002 * std::sin(7.0 * i / nx));
  std::mt19937 rng(3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double cx = 0.01 * i + 0.005, cy = 0.01 * j + 0.005;
      if (std::abs(cx - 0.2) < 0.01 && std::abs(cy - 0.3) < 0.01) continue;
      if (std::abs(cx - 0.7) < 0.05 && std::abs(cy - 0.3) < 0.05) continue;
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      std::array<int, 3> f1{a, b, d}, f2{a, d, c};
      if (rng() % 2) f1 = {a, b, c}, f2 = {b, d, c};
      if (j % 2) std::swap(f1[1], f1[2]), std::swap(f2[1], f2[2]);
      t.faces.push_back(f1);
      t.faces.push_back(f2);
    }
  return t;
}

TEST(Prepare, SmallHolesAreChartedClosedAndTheTrueSurfaceKeepsThem) {
  const TriangleMesh plate = PlateWithTwoHoles();
  // Off by default: both holes are kept.
  const PreparedSurface kept = PrepareSurface(plate, SurfaceOptions{});
  EXPECT_EQ(kept.filled_holes, 0);
  ASSERT_EQ(kept.charts.size(), 1u);
  EXPECT_EQ(geometry::BoundaryLoops(kept.charts[0].map.mesh()).size(), 3u);
  // Up to 3 cm across (the small hole's diagonal is 2.8 cm): the small one is closed, the big one kept.
  SurfaceOptions so;
  so.fill_holes_m = 0.03;
  const PreparedSurface s = PrepareSurface(plate, so);
  EXPECT_EQ(s.filled_holes, 1);
  ASSERT_EQ(s.charts.size(), 1u);
  const TriangleMesh& cm = s.charts[0].map.mesh();
  const Topology t = AnalyseTopology(cm);
  EXPECT_EQ(t.boundary_loops, 2);
  EXPECT_EQ(t.non_manifold_edges, 0);
  EXPECT_EQ(t.genus, 0);
  EXPECT_NEAR(MeshArea(cm), 0.6 - 0.01, 1e-4);
  // The fan is oriented with the plate (one outside: all normals up, as the majority chose).
  for (const auto& f : cm.faces) {
    const Vec3 n = (cm.vertices[f[1]] - cm.vertices[f[0]]).cross(cm.vertices[f[2]] - cm.vertices[f[0]]);
    EXPECT_GT(n.z() * cm.vertex_normals[f[0]].z(), 0);
  }
  // The true surface has both holes.
  EXPECT_EQ(geometry::BoundaryLoops(s.surface).size(), 3u);
  EXPECT_NEAR(MeshArea(s.surface), 0.6 - 0.0004 - 0.01, 1e-4);
  // Too small a limit closes nothing; the outer loop is never closed, however small.
  so.fill_holes_m = 0.02;
  EXPECT_EQ(PrepareSurface(plate, so).filled_holes, 0);
  TriangleMesh a = s.surface;  // oriented
  EXPECT_EQ(FillSmallHoles(a, 10.0), 2);
  EXPECT_EQ(geometry::BoundaryLoops(a).size(), 1u);
  EXPECT_EQ(AnalyseTopology(a).non_manifold_edges, 0);
  // Unoriented (every other row flipped): the loops are not consistently faced, and no fan is
  // made.
  TriangleMesh b = plate;
  EXPECT_EQ(FillSmallHoles(b, 10.0), 0);
  // One face next to the small hole flipped: that hole's loop is no longer faced from one
  // side, and it is left open; the big hole is still closed, and no edge gets a third face.
  TriangleMesh c = s.surface;
  const auto small_loop = [&] {
    auto loops = geometry::BoundaryLoops(c);
    for (const auto& l : loops)
      if ((c.vertices[l[0]] - Vec3(0.2, 0.3, 0)).head<2>().norm() < 0.02) return l;
    return std::vector<int>{};
  }();
  ASSERT_FALSE(small_loop.empty());
  for (auto& f : c.faces) {
    int on = 0;
    for (int v : f) on += std::count(small_loop.begin(), small_loop.end(), v) ? 1 : 0;
    if (on == 2) {
      std::swap(f[1], f[2]);
      break;
    }
  }
  EXPECT_EQ(FillSmallHoles(c, 10.0), 1);
  EXPECT_EQ(AnalyseTopology(c).non_manifold_edges, 0);
  EXPECT_EQ(geometry::BoundaryLoops(c).size(), 2u);
  // A bad limit is named.
  so.fill_holes_m = -1;
  try {
    PrepareSurface(plate, so);
    ADD_FAILURE() << "fill_holes_m -1 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fill_holes_m"), std::string::npos) << e.what();
  }
}

TEST(Prepare, RealMeshes) {
  const std::string dir = std::string(SWEEP_TEST_DATA) + "/meshes";
  ASSERT_TRUE(std::filesystem::exists(dir)) << "test data missing: " << dir;
  for (const char* name : {"tube.obj", "wavy_mesh_with_hole.ply", "plate_holes.STL", "cylinder.stl"}) {
    SCOPED_TRACE(name);
    const TriangleMesh m = geometry::LoadMesh(dir + "/" + name);
    const PreparedSurface s = PrepareSurface(m, SurfaceOptions{});
    ASSERT_FALSE(s.charts.empty());
    double area3 = 0;
    for (const auto& c : s.charts) {
      EXPECT_GE(c.map.boundary().outer.size(), 3u);
      EXPECT_NEAR(c.map.area2(), c.map.area3(), 0.02 * c.map.area3()) << c.flatten.method;
      EXPECT_LE(c.flatten.sigma_min, 1.0 + 1e-6);
      area3 += c.map.area3();
    }
    // the charts partition the true surface
    EXPECT_NEAR(area3, MeshArea(s.surface), 1e-9 * area3);
  }
}

}  // namespace
}  // namespace sweep::surface
