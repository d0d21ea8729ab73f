// Coverage benchmark: our flattening + sweep beside the paper's flattening, both measured with
// the project's footprint measure (area-uniform samples within w/2 of the path on the true 3D
// surface) and with the paper's contour-triangle measure, on flat / cylinder / pipe with a
// valve hole / hedge (a box, all sides) / doubly curved patch; the paper's Fig. 5 (coverage vs
// sensor width, flat); a 50k-triangle patch for time; and surfaces it was not tuned on (cone
// frustum, half cylinder with a hole, torus elbow, closed torus, noisy torus, noisy capped
// cylinder, a scanned mug: a capped cylinder with a handle, genus 1). Anchors: paper 99.6 %
// flat, 96.0 % cylinder.
// Usage: coverage_bench [OUT.json]

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "sweep/geometry/mesh_io.h"
#include "sweep/geometry/surface_map.h"
#include "sweep/planner/coverage.h"
#include "sweep/planner/formats.h"
#include "scanned_mug.h"  // modules/planner/test

namespace {

using sweep::geometry::Polygon3;
using sweep::geometry::TriangleMesh;
using sweep::geometry::Vec3;
using sweep::planner::CoverageOptions;
using sweep::planner::CoveragePath;
using sweep::planner::Json;

constexpr double kPi = 3.14159265358979323846;

TriangleMesh Grid(int n, int m, auto&& f, bool wrap) {
  TriangleMesh t;
  const int cols = wrap ? n : n + 1;
  for (int j = 0; j <= m; ++j) {
    for (int i = 0; i < cols; ++i) t.vertices.push_back(f(static_cast<double>(i) / n, static_cast<double>(j) / m));
  }
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * cols + i, b = j * cols + (i + 1) % cols, c = a + cols, d = b + cols;
      t.faces.push_back({a, b, d});
      t.faces.push_back({a, d, c});
    }
  }
  return t;
}

TriangleMesh Flat() {
  return Grid(40, 30, [](double u, double v) { return Vec3(1.0 * u, 0.6 * v, 0); }, false);
}
TriangleMesh Cylinder() {  // the paper's cylinder experiment: the outside of an open cylinder
  return Grid(96, 30, [](double u, double v) {
    return Vec3(0.2 * std::cos(2 * kPi * u), 0.2 * std::sin(2 * kPi * u), 0.6 * v);
  }, true);
}
TriangleMesh PipeWithValve() {
  TriangleMesh t = Grid(128, 60, [](double u, double v) {
    return Vec3(0.15 * std::cos(2 * kPi * u), 0.15 * std::sin(2 * kPi * u), 1.0 * v);
  }, true);
  std::vector<std::array<int, 3>> keep;
  for (const auto& f : t.faces) {
    const Vec3 c = (t.vertices[f[0]] + t.vertices[f[1]] + t.vertices[f[2]]) / 3.0;
    if ((c - Vec3(0.15, 0, 0.5)).norm() > 0.06) keep.push_back(f);
  }
  t.faces = keep;
  return t;
}
TriangleMesh Hedge() {  // a 1.2 x 0.5 x 0.8 box (closed, all sides), 4 triangles a side... refined
  TriangleMesh t;
  const Vec3 lo(0, 0, 0), hi(1.2, 0.5, 0.8);
  const int n = 12;
  auto face = [&](const Vec3& o, const Vec3& du, const Vec3& dv) {
    const int base = static_cast<int>(t.vertices.size());
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) t.vertices.push_back(o + du * (double(i) / n) + dv * (double(j) / n));
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const int a = base + j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
        t.faces.push_back({a, b, d});
        t.faces.push_back({a, d, c});
      }
    }
  };
  const Vec3 X(hi.x(), 0, 0), Y(0, hi.y(), 0), Z(0, 0, hi.z());
  face(lo, Y, X);          // bottom (normal -z)
  face(lo + Z, X, Y);      // top
  face(lo, X, Z);          // y = 0 (normal -y)
  face(lo + Y, Z, X);      // y = max
  face(lo, Z, Y);          // x = 0
  face(lo + X, Y, Z);      // x = max
  return t;  // the clean-up welds the shared edges
}
TriangleMesh Saddle(int n) {  // doubly curved patch: z = 0.4 (x^2 - y^2) over [-0.5, 0.5]^2
  return Grid(n, n, [](double u, double v) {
    const double x = u - 0.5, y = v - 0.5;
    return Vec3(x, y, 0.4 * (x * x - y * y));
  }, false);
}
TriangleMesh Dome(int n, double half = 0.25) {  // doubly curved: a square patch of a sphere of radius 0.5
  return Grid(n, n, [half](double u, double v) {
    const double x = (u - 0.5) * 2 * half, y = (v - 0.5) * 2 * half;
    return Vec3(x, y, std::sqrt(0.25 - x * x - y * y));
  }, false);
}

// Surfaces it was not tuned on (issue 12): developable with and without holes, doubly
// curved, genus 1, and scan-like noise.
TriangleMesh ConeFrustum() {  // r from 0.25 to 0.10 m over 0.5 m
  return Grid(96, 30, [](double u, double v) {
    const double r = 0.25 - 0.15 * v;
    return Vec3(r * std::cos(2 * kPi * u), r * std::sin(2 * kPi * u), 0.5 * v);
  }, true);
}
TriangleMesh TorusSection() {  // a quarter of a torus R = 0.4, r = 0.12 (a pipe elbow)
  return Grid(64, 48, [](double u, double v) {
    const double a = 2 * kPi * u, b = 0.5 * kPi * v;
    return Vec3((0.4 + 0.12 * std::cos(a)) * std::cos(b), (0.4 + 0.12 * std::cos(a)) * std::sin(b), 0.12 * std::sin(a));
  }, true);
}
TriangleMesh HalfCylinderWithHole() {
  TriangleMesh t = Grid(64, 40, [](double u, double v) {
    return Vec3(0.2 * std::cos(kPi * u), 0.2 * std::sin(kPi * u), 0.6 * v);
  }, false);
  std::vector<std::array<int, 3>> keep;
  for (const auto& f : t.faces) {
    const Vec3 c = (t.vertices[f[0]] + t.vertices[f[1]] + t.vertices[f[2]]) / 3.0;
    if ((c - Vec3(0, 0.2, 0.3)).norm() > 0.08) keep.push_back(f);
  }
  t.faces = keep;
  return t;
}
double Jitter(std::uint64_t& state) {  // deterministic, in [-1, 1]
  state = state * 6364136223846793005ull + 1442695040888963407ull;
  return static_cast<double>(state >> 11) / static_cast<double>(1ull << 53) * 2 - 1;
}
TriangleMesh ClosedTorus(double noise) {  // R = 0.4, r = 0.12: genus 1
  TriangleMesh t;
  const int a = 96, b = 32;
  std::uint64_t st = 7;
  for (int i = 0; i < a; ++i) {
    for (int j = 0; j < b; ++j) {
      const double u = 2 * kPi * i / a, v = 2 * kPi * j / b, r = 0.12 + noise * Jitter(st);
      t.vertices.emplace_back((0.4 + r * std::cos(v)) * std::cos(u), (0.4 + r * std::cos(v)) * std::sin(u),
                              r * std::sin(v));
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
}
TriangleMesh NoisyCappedCylinder() {  // closed, r = 0.15, h = 0.5, 2 mm radial noise (TSDF-like)
  const int n = 96, m = 32;
  TriangleMesh t = Grid(n, m, [](double u, double v) {
    return Vec3(0.15 * std::cos(2 * kPi * u), 0.15 * std::sin(2 * kPi * u), 0.5 * v);
  }, true);
  std::uint64_t st = 11;
  for (auto& p : t.vertices) {
    const double k = 1 + 0.002 / 0.15 * Jitter(st);
    p.x() *= k;
    p.y() *= k;
  }
  t.vertices.emplace_back(0, 0, 0);
  t.vertices.emplace_back(0, 0, 0.5);
  const int c0 = static_cast<int>(t.vertices.size()) - 2, c1 = c0 + 1;
  for (int i = 0; i < n; ++i) {
    t.faces.push_back({c0, (i + 1) % n, i});
    t.faces.push_back({c1, m * n + i, m * n + (i + 1) % n});
  }
  return t;
}

struct Row {
  std::string name, flattening;
  CoveragePath p;
};

Row Run(const std::string& name, const TriangleMesh& m, double w, const std::string& flattening) {
  CoverageOptions o;
  o.width = w;
  o.flattening = flattening;
  Row r{name, flattening, sweep::planner::PlanCoverage(m, name, o)};
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const double w = 0.05;
  struct Surf {
    std::string name;
    TriangleMesh mesh;
    std::string anchor;
    double goal;
  };
  std::vector<Surf> surfs = {{"flat", Flat(), "99.6", 0.999},
                             {"cylinder", Cylinder(), "96.0", 0.995},
                             {"pipe+valve", PipeWithValve(), "-", 0.995},
                             {"hedge (box)", Hedge(), "-", 0.995},
                             {"saddle", Saddle(60), "-", 0.98},
                             {"dome", Dome(60), "95.9 (NUC, curved)", 0.98},
                             {"steep dome", Dome(60, 0.35), "-", 0.98},
                             {"cone frustum", ConeFrustum(), "-", 0.995},
                             {"half cyl+hole", HalfCylinderWithHole(), "-", 0.995},
                             {"torus elbow", TorusSection(), "-", 0.98},
                             {"closed torus", ClosedTorus(0), "-", 0.98},
                             {"noisy torus", ClosedTorus(0.002), "-", 0.98},
                             {"noisy capped cyl", NoisyCappedCylinder(), "-", 0.98},
                             {"scanned mug", sweep::planner::test_shapes::ScannedMug(), "-", 0.98}};
  // SWEEP_BENCH_MESHES=DIR writes each surface as DIR/<name>.ply, to look at one with
  // `sweep-plan coverage` (its charts, lanes and log) outside the bench.
  if (const char* dir = std::getenv("SWEEP_BENCH_MESHES")) {
    for (const auto& s : surfs) {
      std::string file = s.name;
      for (char& c : file)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      sweep::geometry::SaveMeshPly(std::string(dir) + "/" + file + ".ply", s.mesh);
    }
  }
  Json out;
  out["bench"] = "coverage";
  out["width"] = w;
  std::printf("Coverage, w = %.3f m (ours: footprint measure on the true surface; paper = its contour-triangle "
              "measure)\n",
              w);
  std::printf("%-12s %-8s %-12s %9s %9s %9s %9s %8s %6s %8s %s\n", "surface", "flatten", "method", "coverage",
              "paper-msr", "max_gap", "len/(A/w)", "seconds", "charts", "goal", "paper's figure");
  for (const auto& s : surfs) {
    for (const char* fl : {"default", "paper"}) {
      const Row r = Run(s.name, s.mesh, w, fl);
      const bool ours = std::string(fl) == "default";
      std::printf("%-12s %-8s %-12s %8.3f%% %8.3f%% %9.4f %9.3f %8.3f %6d %7.1f%% %s\n", s.name.c_str(), fl,
                  r.p.flattening.c_str(), 100 * r.p.coverage, 100 * r.p.coverage_paper, r.p.max_gap,
                  r.p.length_ratio, r.p.seconds, r.p.charts, ours ? 100 * s.goal : 0.0,
                  ours ? s.anchor.c_str() : "");
      out["table"].push_back({{"surface", s.name},
                              {"flattening", fl},
                              {"method", r.p.flattening},
                              {"coverage", r.p.coverage},
                              {"coverage_paper", r.p.coverage_paper},
                              {"max_gap", r.p.max_gap},
                              {"length_ratio", r.p.length_ratio},
                              {"seconds", r.p.seconds},
                              {"goal", ours ? s.goal : 0.0},
                              {"anchor", s.anchor}});
    }
  }
  // The paper's Fig. 5: coverage vs sensor width on a flat surface.
  std::printf("\nFig. 5 (flat 1.0 x 0.6 m): coverage vs sensor width\n%8s %10s %10s %10s %9s\n", "w", "ours",
              "paper-msr", "max_gap", "len/(A/w)");
  for (double ww : {0.02, 0.04, 0.06, 0.08, 0.10, 0.15, 0.20}) {
    const Row r = Run("flat", Flat(), ww, "default");
    std::printf("%8.3f %9.3f%% %9.3f%% %10.4f %9.3f\n", ww, 100 * r.p.coverage, 100 * r.p.coverage_paper, r.p.max_gap,
                r.p.length_ratio);
    out["fig5"].push_back({{"width", ww}, {"coverage", r.p.coverage}, {"coverage_paper", r.p.coverage_paper},
                           {"max_gap", r.p.max_gap}});
  }
  // Time on a 50k-triangle doubly curved patch (goal < 1 s), planning without and with the measure.
  {
    const TriangleMesh big = Dome(158);  // 2 x 158^2 = 49928 triangles
    CoverageOptions o;
    o.width = w;
    o.measure = false;
    const auto t0 = std::chrono::steady_clock::now();
    const CoveragePath p = sweep::planner::PlanCoverage(big, "dome-50k", o);
    const double plan_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    o.measure = true;
    const CoveragePath pm = sweep::planner::PlanCoverage(big, "dome-50k", o);
    std::printf("\n50k-triangle dome (%zu faces): plan %.3f s (goal < 1 s), plan + measure %.3f s, coverage %.3f%%\n",
                big.faces.size(), plan_s, pm.seconds, 100 * pm.coverage);
    out["big"] = {{"faces", big.faces.size()}, {"plan_seconds", plan_s}, {"with_measure_seconds", pm.seconds},
                  {"coverage", pm.coverage}, {"waypoints", p.waypoints.size()}};
  }
  if (argc > 1) {
    std::ofstream f(argv[1]);
    f << out.dump(2) << "\n";
  }
  return 0;
}
