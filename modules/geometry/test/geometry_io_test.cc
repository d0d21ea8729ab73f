#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "sweep/core/check.h"
#include "sweep/core/crc32.h"
#include "sweep/geometry/image.h"
#include "sweep/geometry/cloud_io.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/geometry/polygon.h"
#include "sweep/geometry/surface_map.h"

namespace sweep::geometry {
namespace {

namespace fs = std::filesystem;

std::string TmpPath(const std::string& name) {
  return (fs::temp_directory_path() / ("sweep_geom_" + std::to_string(::getpid()) + "_" + name)).string();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TriangleMesh Grid(int nx, int ny) {
  TriangleMesh m;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) m.vertices.emplace_back(0.1 * i, 0.07 * j, 0.01 * i * j);
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i;
      m.faces.push_back({a, a + 1, a + nx + 2});
      m.faces.push_back({a, a + nx + 2, a + nx + 1});
    }
  }
  return m;
}

// Expects `fn` to throw sweep::Error whose message contains every needle.
template <typename Fn>
::testing::AssertionResult ThrowsWith(Fn&& fn, std::vector<std::string> needles) {
  try {
    fn();
  } catch (const sweep::Error& e) {
    const std::string msg = e.what();
    for (const auto& n : needles) {
      if (msg.find(n) == std::string::npos) return ::testing::AssertionFailure() << "message '" << msg << "' lacks '" << n << "'";
    }
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

TEST(MeshIo, PlyRoundTripBinaryAndAscii) {
  TriangleMesh m = Grid(5, 4);
  m.vertex_normals = ComputeVertexNormals(m);
  for (bool binary : {true, false}) {
    const std::string p = TmpPath(binary ? "b.ply" : "a.ply");
    SaveMeshPly(p, m, binary);
    const TriangleMesh r = LoadMesh(p);
    ASSERT_EQ(r.vertices.size(), m.vertices.size());
    ASSERT_EQ(r.faces, m.faces);
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      EXPECT_LT((r.vertices[i] - m.vertices[i]).norm(), 1e-12);
      EXPECT_LT((r.vertex_normals[i] - m.vertex_normals[i]).norm(), 1e-6);
    }
    EXPECT_TRUE(PlyHasFaces(p));
    fs::remove(p);
  }
}

TEST(MeshIo, BigEndianPlyReadsLikeLittleEndian) {
  // The same mesh written in both byte orders (a double, an int and an unsigned char list per
  // element, as other tools write them) reads to the same vertices and faces, as a mesh and
  // as a point cloud.
  const TriangleMesh m = Grid(3, 2);
  auto write = [&](const std::string& path, bool big) {
    std::ofstream out(path, std::ios::binary);
    out << "ply\nformat " << (big ? "binary_big_endian" : "binary_little_endian") << " 1.0\n"
        << "element vertex " << m.vertices.size() << "\nproperty double x\nproperty double y\n"
        << "property double z\nproperty short id\nelement face " << m.faces.size()
        << "\nproperty list uchar int vertex_indices\nend_header\n";
    auto put = [&](auto v) {
      char b[sizeof(v)];
      std::memcpy(b, &v, sizeof(v));
      if (big) std::reverse(b, b + sizeof(v));
      out.write(b, sizeof(v));
    };
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) put(m.vertices[i][k]);
      put(static_cast<std::int16_t>(i));
    }
    for (const auto& f : m.faces) {
      put(static_cast<std::uint8_t>(3));
      for (int k = 0; k < 3; ++k) put(static_cast<std::int32_t>(f[k]));
    }
  };
  const std::string le = TmpPath("le.ply"), be = TmpPath("be.ply");
  write(le, false);
  write(be, true);
  const TriangleMesh a = LoadMesh(le), b = LoadMesh(be);
  ASSERT_EQ(b.faces, m.faces);
  ASSERT_EQ(b.vertices.size(), m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    EXPECT_EQ(b.vertices[i], m.vertices[i]);
    EXPECT_EQ(a.vertices[i], b.vertices[i]);
  }
  const PointCloud c = LoadCloud(be);
  ASSERT_EQ(c.points.size(), m.vertices.size());
  EXPECT_EQ(c.points.back(), m.vertices.back());
  fs::remove(le);
  fs::remove(be);
}

TEST(MeshIo, PointsPlyRoundTrip) {
  PointCloud c;
  for (int i = 0; i < 10; ++i) {
    c.points.emplace_back(i, 2 * i, -i);
    c.normals.emplace_back(0, 0, 1);
    c.colors.push_back({static_cast<std::uint8_t>(i), 100, 200});
  }
  for (bool binary : {true, false}) {
    const std::string p = TmpPath("pts.ply");
    SavePointsPly(p, c, binary);
    EXPECT_FALSE(PlyHasFaces(p));
    const PointCloud r = LoadPointCloud(p);
    ASSERT_EQ(r.size(), c.size());
    EXPECT_EQ(r.colors[7][0], 7);
    EXPECT_EQ(r.colors[7][2], 200);
    EXPECT_NEAR(r.points[9].y(), 18, 1e-6);
    EXPECT_NEAR(r.normals[3].z(), 1, 1e-6);
    EXPECT_TRUE(ThrowsWith([&] { LoadMesh(p); }, {p, "no faces"}));
    fs::remove(p);
  }
}

TEST(MeshIo, ObjWithQuadsAndNegativeIndices) {
  const std::string p = TmpPath("q.obj");
  WriteText(p, "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 4/1\nf -4 -2 -1\n");
  const TriangleMesh m = LoadMesh(p);
  EXPECT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.faces.size(), 3u);
  EXPECT_EQ(m.faces[2], (std::array<int, 3>{0, 2, 3}));
  fs::remove(p);
}

TEST(MeshIo, StlAsciiAndBinaryWeld) {
  const std::string pa = TmpPath("a.stl");
  WriteText(pa,
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
            "facet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
  const TriangleMesh a = LoadMesh(pa);
  EXPECT_EQ(a.vertices.size(), 4u);  // 6 corners welded
  EXPECT_EQ(a.faces.size(), 2u);
  // binary: same two facets
  const std::string pb = TmpPath("b.stl");
  {
    std::ofstream out(pb, std::ios::binary);
    char header[80] = {0};
    out.write(header, 80);
    const std::uint32_t n = 2;
    out.write(reinterpret_cast<const char*>(&n), 4);
    const float tris[2][12] = {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 0}};
    for (const auto& t : tris) {
      out.write(reinterpret_cast<const char*>(t), 48);
      const std::uint16_t attr = 0;
      out.write(reinterpret_cast<const char*>(&attr), 2);
    }
  }
  const TriangleMesh b = LoadMesh(pb);
  EXPECT_EQ(b.vertices.size(), 4u);
  EXPECT_EQ(b.faces.size(), 2u);
  EXPECT_NEAR(MeshArea(b), 1.0, 1e-12);
  fs::remove(pa);
  fs::remove(pb);
}

TEST(MeshIo, ErrorsNameFileAndElement) {
  const std::string p = TmpPath("bad.obj");
  WriteText(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(p); }, {p, ":4:", "out of range"}));
  WriteText(p, "v 0 0 0\nv 1 0\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(p); }, {p, ":2:", "3 numbers"}));
  WriteText(p, "# nothing\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(p); }, {p, "no vertices"}));
  fs::remove(p);
  // truncated binary PLY
  const std::string q = TmpPath("trunc.ply");
  SaveMeshPly(q, Grid(3, 3), true);
  const auto size = fs::file_size(q);
  fs::resize_file(q, size - 10);
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(q); }, {q, "truncated", "face"}));
  // out-of-range index in an ascii PLY
  WriteText(q, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(q); }, {q, "face 0", "index 3 out of range"}));
  fs::remove(q);
  // truncated STL (neither a binary size nor ascii)
  const std::string s = TmpPath("t.stl");
  WriteText(s, std::string(100, 'x'));
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(s); }, {s, "truncated"}));
  fs::remove(s);
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh("/nonexistent/x.obj"); }, {"/nonexistent/x.obj"}));
  EXPECT_TRUE(ThrowsWith([&] { LoadMesh(TmpPath("x.xyz")); }, {"unknown mesh extension"}));
}

TEST(MeshIo, RealMeshes) {
  const std::string dir = std::string(SWEEP_TEST_DATA) + "/meshes";
  ASSERT_TRUE(fs::exists(dir)) << "test data missing: " << dir;
  for (const char* name : {"cylinder.stl", "plate_holes.STL", "tube.obj", "wavy_mesh_with_hole.ply"}) {
    SCOPED_TRACE(name);
    const TriangleMesh m = LoadMesh(dir + "/" + name);
    EXPECT_GT(m.faces.size(), 50u);
    EXPECT_GT(MeshArea(m), 0);
    EXPECT_NO_THROW(ValidateMesh(m, name));
  }
  const TriangleMesh w = LoadMesh(dir + "/wavy_mesh_with_hole.ply");
  EXPECT_EQ(w.vertices.size(), 757u);
  EXPECT_EQ(w.faces.size(), 1347u);
  EXPECT_EQ(w.vertex_normals.size(), 757u);
}

// ------------------------------------------------------------------ polygons
Polygon3 Square(double s) {
  Polygon3 p;
  p.outer = {{0, 0, 0}, {s, 0, 0}, {s, s, 0}, {0, s, 0}};
  return p;
}

TEST(Polygon, JsonParseAndErrors) {
  const auto j = nlohmann::json::parse(R"({"polygon": [[0,0,1],[1,0,1],[1,1,1],[0,1,1]], "holes": [[[0.4,0.4,1],[0.6,0.4,1],[0.5,0.6,1]]]})");
  const Polygon3 p = Polygon3FromJson(j, "t.json");
  EXPECT_EQ(p.outer.size(), 4u);
  ASSERT_EQ(p.holes.size(), 1u);
  EXPECT_NO_THROW(ValidatePolygon3(p, "t.json"));
  EXPECT_TRUE(ThrowsWith([] { Polygon3FromJson(nlohmann::json::parse(R"({"holes": []})"), "f"); }, {"f", "'polygon'"}));
  EXPECT_TRUE(ThrowsWith([] { Polygon3FromJson(nlohmann::json::parse(R"({"polygon": [[0,0],[1,0,0]]})"), "f"); },
                         {"polygon[0]"}));
}

TEST(Polygon, ValidationNamesTheProblem) {
  Polygon3 two;
  two.outer = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(two, "p"); }, {"p", "outer boundary has 2 vertices"}));
  Polygon3 bow;  // self-intersecting bow tie
  bow.outer = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(bow, "p"); }, {"self-intersecting"}));
  Polygon3 warped = Square(1);
  warped.outer[2].z() = 0.1;
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(warped, "p"); }, {"not planar"}));
  Polygon3 outside = Square(1);
  outside.holes.push_back({{2, 2, 0}, {3, 2, 0}, {2, 3, 0}});
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(outside, "p"); }, {"hole 0 is not inside"}));
  Polygon3 crossing = Square(1);
  crossing.holes.push_back({{0.5, 0.5, 0}, {1.5, 0.5, 0}, {0.5, 0.7, 0}});
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(crossing, "p"); }, {"intersects"}));
  Polygon3 line;
  line.outer = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(line, "p"); }, {"degenerate"}));
  Polygon3 repeated = Square(1);
  repeated.outer.push_back(repeated.outer.front());
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(repeated, "p"); }, {"coincide"}));
  Polygon3 nested = Square(1);
  nested.holes.push_back({{0.1, 0.1, 0}, {0.9, 0.1, 0}, {0.9, 0.9, 0}, {0.1, 0.9, 0}});
  nested.holes.push_back({{0.4, 0.4, 0}, {0.6, 0.4, 0}, {0.5, 0.6, 0}});
  EXPECT_TRUE(ThrowsWith([&] { ValidatePolygon3(nested, "p"); }, {"inside hole"}));
}

TEST(Polygon, TriangulationWithHolesPreservesArea) {
  // L-shape with two holes, tilted in 3D.
  Polygon3 p;
  p.outer = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  p.holes.push_back({{0.2, 0.2, 0}, {0.2, 0.6, 0}, {0.6, 0.6, 0}, {0.6, 0.2, 0}});  // clockwise on purpose
  p.holes.push_back({{1.3, 0.3, 0}, {1.8, 0.3, 0}, {1.5, 0.7, 0}});
  const Iso3 X = Iso3(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())) * Eigen::Translation3d(0.5, -1, 2);
  for (auto& v : p.outer) v = X * v;
  for (auto& h : p.holes) {
    for (auto& v : h) v = X * v;
  }
  const TriangleMesh m = TriangulatePolygon3(p, "L");
  const double expected = 3.0 - 0.16 - 0.5 * 0.5 * 0.4;
  EXPECT_NEAR(MeshArea(m), expected, 1e-9);
  // consistent orientation along the right-hand normal of the outer ring
  const Vec3 n = (X.linear() * Vec3::UnitZ()).normalized();
  for (const auto& f : m.faces) {
    const Vec3 fn = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
    EXPECT_GT(fn.dot(n), 0);
  }
  // boundary loops: outer + 2 holes
  EXPECT_EQ(BoundaryLoops(m).size(), 3u);
}

TEST(Polygon, RandomStarPolygonsTriangulateExactly) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.3, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Polygon2 p;
    const int n = 5 + trial;
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      const double r = U(rng);
      p.outer.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    p.holes.push_back({{0.05, 0.05}, {-0.05, 0.05}, {-0.05, -0.05}, {0.05, -0.05}});
    ASSERT_NO_THROW(ValidatePolygon2(p, "star"));
    const auto tris = TriangulatePolygon2(p);
    std::vector<Vec2> pts = p.outer;
    pts.insert(pts.end(), p.holes[0].begin(), p.holes[0].end());
    double a = 0;
    for (const auto& t : tris) a += SignedArea({pts[t[0]], pts[t[1]], pts[t[2]]});
    EXPECT_NEAR(a, Area(p), 1e-12) << "trial " << trial;
    EXPECT_EQ(tris.size(), static_cast<std::size_t>(n + 4 + 2 - 2));  // n + h + 2 (holes) - 2
  }
}

// ------------------------------------------------------------------ surface map
TEST(SurfaceMap, LocateAndStretchOfAScaledMap) {
  TriangleMesh m = Grid(4, 3);
  for (auto& v : m.vertices) v.z() = 0;
  std::vector<Vec2> uv;
  for (const auto& v : m.vertices) uv.emplace_back(2 * v.x(), v.y());  // u stretched by 2
  const SurfaceMap map(m, uv, "test");
  for (const auto& s : map.stretch()) {
    EXPECT_NEAR(s.sigma_max, 1.0, 1e-12);
    EXPECT_NEAR(s.sigma_min, 0.5, 1e-12);
  }
  EXPECT_NEAR(map.CrossStretch(0, Vec2(0, 1)), 1.0, 1e-12);  // lanes along u, spaced in v: no stretch
  EXPECT_NEAR(map.CrossStretch(0, Vec2(1, 0)), 0.5, 1e-12);
  const SurfacePoint sp = map.Locate(Vec2(0.5, 0.1));
  EXPECT_TRUE(sp.inside);
  EXPECT_LT((sp.p - Vec3(0.25, 0.1, 0)).norm(), 1e-12);
  const SurfacePoint out = map.Locate(Vec2(-1, 0.1));
  EXPECT_FALSE(out.inside);
  EXPECT_LT((out.p - Vec3(0, 0.1, 0)).norm(), 1e-12);
  EXPECT_EQ(map.boundary().outer.size(), 14u);
  EXPECT_NEAR(SignedArea(map.boundary().outer), 0.8 * 0.21, 1e-12);
}

TEST(CloudIo, OrganisedCloudsLoadWithTheirInvalidPixelsDroppedAndCounted) {
  // An organised 3 x 2 PCD as PCL writes it: missing pixels are NaN (docs/formats.md#cloud).
  const std::string pcd = TmpPath("organised.pcd");
  WriteText(pcd,
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 2\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n"
            "0 0 1\nnan nan nan\n0.1 0 1\n0 0.1 1\nnan nan nan\n0.1 0.1 1\n");
  std::size_t invalid = 99;
  CloudLoadOptions o;
  o.invalid_points = &invalid;
  const PointCloud c = LoadCloud(pcd, o);
  EXPECT_EQ(c.size(), 4u);
  EXPECT_EQ(invalid, 2u);
  for (const auto& p : c.points) EXPECT_TRUE(p.allFinite());
  // The same in ASCII PLY, with an infinite coordinate too.
  const std::string ply = TmpPath("organised.ply");
  WriteText(ply, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "end_header\n0 0 1\nnan 0 1\n0 inf 1\n");
  EXPECT_EQ(LoadCloud(ply, o).size(), 1u);
  EXPECT_EQ(invalid, 2u);
  // Strict loading still refuses them, naming the count; a cloud of NaNs only is always an error.
  CloudLoadOptions strict;
  strict.drop_non_finite = false;
  try {
    LoadCloud(pcd, strict);
    ADD_FAILURE() << "strict load accepted NaN points";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("2 of 6"), std::string::npos) << e.what();
  }
  const std::string all_nan = TmpPath("all_nan.pcd");
  WriteText(all_nan,
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"
            "DATA ascii\nnan nan nan\nnan nan nan\n");
  try {
    LoadCloud(all_nan);
    ADD_FAILURE() << "a cloud without a valid point loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no valid point"), std::string::npos) << e.what();
  }
}

TEST(CloudIo, HeaderClaimsAreCheckedAgainstTheDataBeforeAnythingIsSized) {
  // Each of these once crashed, allocated gigabytes or hung (issue 13): now an error naming it.
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  struct Case {
    std::string name, text, says;
  };
  const std::vector<Case> cases = {
      {"neg_count.pcd", head + "COUNT 1 -5 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n" + std::string(12, '\0'),
       "COUNT -5"},
      {"huge_count.pcd", head + "COUNT 1 1 2000000000\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 0\n", "COUNT"},
      {"huge_points.pcd", head + "COUNT 1 1 1\nWIDTH 2000000000\nHEIGHT 1\nPOINTS 2000000000\nDATA binary\n" +
                              std::string(24, '\0'),
       "truncated"},
      {"huge_ascii.pcd", head + "COUNT 1 1 1\nWIDTH 2000000000\nHEIGHT 1\nPOINTS 2000000000\nDATA ascii\n0 0 0\n",
       "truncated"},
      {"huge_compressed.pcd", head + "COUNT 1 1 1\nWIDTH 100000000\nHEIGHT 1\nPOINTS 100000000\nDATA binary_compressed\n" +
                                  std::string("\x04\x00\x00\x00\x00\x84\xd7\x17\x01\x02\x03\x04", 12),
       "compressed"},
      {"elements.ply", "ply\nformat binary_little_endian 1.0\nelement junk 1000000000000000000\nproperty float a\n"
                       "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n" +
                           std::string(12, '\0'),
       "junk"},
      {"vertices.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                       "property float z\nend_header\n0 0 0\n",
       "truncated"},
  };
  for (const auto& c : cases) {
    const std::string path = TmpPath(c.name);
    WriteText(path, c.text);
    const auto t0 = std::chrono::steady_clock::now();
    try {
      LoadCloud(path);
      ADD_FAILURE() << c.name << " loaded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << c.name << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(c.name), std::string::npos) << c.name << ": " << e.what();
    }
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1 * SWEEP_TIME_SCALE)) << c.name;
  }
  // The mesh reader's PCD path is the same reader; its PLY path bounds element counts too.
  WriteText(TmpPath("neg_count2.pcd"), cases[0].text);
  EXPECT_THROW(LoadPointCloud(TmpPath("neg_count2.pcd")), Error);
  WriteText(TmpPath("mesh_elements.ply"),
            "ply\nformat binary_little_endian 1.0\nelement junk 1000000000000000000\nelement vertex 1\n"
            "property float x\nproperty float y\nproperty float z\nend_header\n" + std::string(12, '\0'));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(LoadPointCloud(TmpPath("mesh_elements.ply")).size(), 1u);  // a property-less element: nothing to read
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
}

TEST(ImageIo, PngHeaderClaimingHugeSizeIsRefusedBeforeAllocation) {
  // A valid PNG signature and IHDR chunk claiming 200000 x 200000 16-bit gray pixels (80 GB),
  // a few bytes of data and IEND: refused by its claim, not by running out of memory.
  auto be32 = [](std::string& s, std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  };
  auto chunk = [&](std::string& out, const std::string& type, const std::string& data) {
    be32(out, static_cast<std::uint32_t>(data.size()));
    const std::string td = type + data;
    out += td;
    be32(out, sweep::Crc32(td.data(), td.size()));
  };
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  be32(ihdr, 200000);
  be32(ihdr, 200000);
  ihdr += std::string("\x10\x00\x00\x00\x00", 5);  // 16-bit, gray, deflate, filter 0, no interlace
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8));  // a few bytes of zlib
  chunk(png, "IEND", "");
  const std::string path = ::testing::TempDir() + "/huge.png";
  std::ofstream(path, std::ios::binary) << png;
  try {
    LoadDepthPng(path);
    ADD_FAILURE() << "huge PNG accepted";
  } catch (const sweep::Error& e) {
    EXPECT_EQ(e.status(), Status::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("200000x200000"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sweep::geometry
