// A scan-like test surface shared by the planner tests and coverage_bench.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include "sweep/geometry/types.h"
#include "sweep/surface/surface.h"

namespace sweep::planner::test_shapes {

// A mug: a closed cylinder (r = 0.15, h = 0.5) with a handle (a torus of radii 0.1 and 0.025
// in the x-z plane, centred on the side), scanned with 1.5 mm noise every 5 mm and meshed as a
// TSDF would be (the zero level set of the oriented points' signed distance, 1 cm grid): a
// noisy closed surface of genus 1.
inline geometry::TriangleMesh ScannedMug() {
  const double r = 0.15, h = 0.5, R = 0.1, rr = 0.025, step = 0.005;
  using geometry::Vec3;
  constexpr double kPi = 3.14159265358979323846;
  const Vec3 tc(r, 0, h / 2);
  auto in_torus = [&](const Vec3& p) {
    const Vec3 q = p - tc;
    return std::hypot(std::hypot(q.x(), q.z()) - R, q.y()) < rr;
  };
  auto in_cylinder = [&](const Vec3& p) { return std::hypot(p.x(), p.y()) < r && p.z() > 0 && p.z() < h; };
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.0015);
  surface::PointCloud cloud;
  auto add = [&](const Vec3& p, const Vec3& n) {
    cloud.points.push_back(p + noise(rng) * n);
    cloud.normals.push_back(n);
  };
  for (double z = step / 2; z < h; z += step)
    for (int i = 0, n = static_cast<int>(2 * kPi * r / step); i < n; ++i) {
      const double a = 2 * kPi * i / n;
      const Vec3 nn(std::cos(a), std::sin(a), 0), p = r * nn + Vec3(0, 0, z);
      if (!in_torus(p)) add(p, nn);
    }
  for (double rho = step / 2; rho < r; rho += step)
    for (int i = 0, n = std::max(1, static_cast<int>(2 * kPi * rho / step)); i < n; ++i) {
      const double a = 2 * kPi * i / n;
      add(Vec3(rho * std::cos(a), rho * std::sin(a), 0), Vec3(0, 0, -1));
      add(Vec3(rho * std::cos(a), rho * std::sin(a), h), Vec3(0, 0, 1));
    }
  for (int i = 0, n = static_cast<int>(2 * kPi * R / step); i < n; ++i)
    for (int j = 0, m = static_cast<int>(2 * kPi * rr / step); j < m; ++j) {
      const double a = 2 * kPi * i / n, b = 2 * kPi * j / m;
      const Vec3 ring(std::cos(a), 0, std::sin(a));
      const Vec3 nn = std::cos(b) * ring + std::sin(b) * Vec3::UnitY(), p = tc + R * ring + rr * nn;
      if (!in_cylinder(p)) add(p, nn);
    }
  return surface::MeshOrientedPoints(cloud, 0.01);
}

}  // namespace sweep::planner::test_shapes
