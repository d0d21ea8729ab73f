// sweep-plan coverage: the coverage path of one surface (docs/formats.md#path).

#include <Eigen/Geometry>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>
#include <unordered_map>

#include "command.h"
#include "sweep/core/check.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/planner/coverage.h"
#include "sweep/planner/formats.h"

namespace {

struct Args {
  std::string surface;
  double width = 0.05;
  long max_waypoints = sweep::planner::CoverageOptions{}.max_waypoints;
  double overlap = 0.0;
  double standoff = 0.0;
  double floor_clearance = 0.0;
  int variant = 0;
  std::string flattening = "default";
  std::string out_ply;
  std::string out_svg;
};

using sweep::geometry::Vec2;
using sweep::geometry::Vec3;

// Approximate uv of 3D points: the uv of the nearest mesh vertex (hash grid).
std::vector<Vec2> ApproxUv(const sweep::geometry::SurfaceMap& map, const std::vector<Vec3>& pts) {
  const auto& V = map.mesh().vertices;
  double edge = 0;
  for (const auto& f : map.mesh().faces) edge += (V[f[0]] - V[f[1]]).norm();
  edge = std::max(edge / std::max<std::size_t>(1, map.mesh().faces.size()), 1e-9);
  auto key = [&](const Vec3& p, int dx, int dy, int dz) {
    const long x = static_cast<long>(std::floor(p.x() / edge)) + dx, y = static_cast<long>(std::floor(p.y() / edge)) + dy,
               z = static_cast<long>(std::floor(p.z() / edge)) + dz;
    return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) | (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(z & 0x1fffff);
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (int i = 0; i < static_cast<int>(V.size()); ++i) grid[key(V[i], 0, 0, 0)].push_back(i);
  std::vector<Vec2> out;
  for (const auto& p : pts) {
    int best = -1;
    double bd = 1e300;
    for (int r = 1; r <= 4 && best < 0; ++r) {
      for (int dx = -r; dx <= r; ++dx) {
        for (int dy = -r; dy <= r; ++dy) {
          for (int dz = -r; dz <= r; ++dz) {
            auto it = grid.find(key(p, dx, dy, dz));
            if (it == grid.end()) continue;
            for (int i : it->second) {
              const double d = (V[i] - p).squaredNorm();
              if (d < bd) {
                bd = d;
                best = i;
              }
            }
          }
        }
      }
    }
    if (best >= 0) out.push_back(map.uv()[best]);
  }
  return out;
}

void WriteSvg(const std::string& path, const sweep::planner::CoveragePath& cp,
              const sweep::planner::CoverageDiagnostics& d, int variant) {
  std::ofstream out(path);
  SWEEP_THROW_UNLESS(out.good(), "cannot write file '{}'", path);
  Eigen::AlignedBox2d box;
  for (const auto& p : d.maps.front().boundary().outer) box.extend(p);
  const double margin = 0.05 * box.diagonal().norm() + 1e-9;
  const double scale = 800.0 / std::max(box.diagonal().x() + 2 * margin, box.diagonal().y() + 2 * margin);
  const double W = (box.diagonal().x() + 2 * margin) * scale, H = (box.diagonal().y() + 2 * margin) * scale;
  auto X = [&](const Vec2& p) { return (p.x() - box.min().x() + margin) * scale; };
  auto Y = [&](const Vec2& p) { return H - (p.y() - box.min().y() + margin) * scale; };
  auto ring = [&](const std::vector<Vec2>& r) {
    std::string s;
    for (std::size_t i = 0; i < r.size(); ++i) s += fmt::format("{}{:.2f},{:.2f} ", i ? "L" : "M", X(r[i]), Y(r[i]));
    return s + "Z ";
  };
  out << fmt::format("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\">\n", W, H + 40);
  out << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  std::string poly = ring(d.maps.front().boundary().outer);
  for (const auto& h : d.maps.front().boundary().holes) poly += ring(h);
  out << "<path d=\"" << poly << "\" fill=\"#e8eef6\" fill-rule=\"evenodd\" stroke=\"#3060a0\" stroke-width=\"1.5\"/>\n";
  // footprint: the lanes drawn with the sensor width (in the plane)
  const double wpx = cp.sensor_width * scale;
  for (const auto& lane : d.plans.front().lanes2d) {
    std::string s;
    for (std::size_t i = 0; i < lane.size(); ++i) s += fmt::format("{}{:.2f},{:.2f} ", i ? "L" : "M", X(lane[i]), Y(lane[i]));
    out << "<path d=\"" << s << "\" fill=\"none\" stroke=\"#7ac77a\" stroke-opacity=\"0.35\" stroke-width=\"" << wpx
        << "\" stroke-linecap=\"round\"/>\n";
  }
  std::string s;
  // the largest chart's part of the flown variant (whose name is that chart's variant's)
  const auto& vs = d.plans.front().variants;
  const auto flown = std::find_if(vs.begin(), vs.end(), [&](const auto& v) { return v.name == cp.variants[variant].name; });
  const auto& pts = (flown != vs.end() ? *flown : vs.front()).points;
  for (std::size_t i = 0; i < pts.size(); ++i) s += fmt::format("{}{:.2f},{:.2f} ", i ? "L" : "M", X(pts[i].uv), Y(pts[i].uv));
  out << "<path d=\"" << s << "\" fill=\"none\" stroke=\"#c03030\" stroke-width=\"1\"/>\n";
  for (const auto& q : ApproxUv(d.maps.front(), d.report.uncovered)) {
    out << fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"1.2\" fill=\"black\"/>\n", X(q), Y(q));
  }
  if (!pts.empty()) {
    out << fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"4\" fill=\"green\"/>\n", X(pts.front().uv), Y(pts.front().uv));
    out << fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"4\" fill=\"red\"/>\n", X(pts.back().uv), Y(pts.back().uv));
  }
  out << fmt::format(
      "<text x=\"8\" y=\"{:.0f}\" font-family=\"sans-serif\" font-size=\"13\">{}: w {} m, coverage {:.3f} % "
      "(paper measure {:.3f} %), max gap {:.4f} m, length/(A/w) {:.3f}, flattening {} (green: footprint, red: path, "
      "black: uncovered samples)</text>\n",
      H + 25, cp.surface, cp.sensor_width, 100 * cp.coverage, 100 * cp.coverage_paper, cp.max_gap, cp.length_ratio,
      cp.flattening);
  out << "</svg>\n";
}

const bool kRegistered = sweep::cli::Register(30, [](CLI::App& root, const sweep::cli::GlobalOptions& g) {
  auto args = std::make_shared<Args>();
  CLI::App* sub = root.add_subcommand(
      "coverage",
      "Plan a coverage path over one surface and measure it. SURFACE is a mesh (.obj, .ply, .stl), a point cloud "
      "(.pcd, or .ply without faces: meshed first) or a polygon JSON {\"polygon\": [[x,y,z],...], \"holes\": "
      "[[[x,y,z],...]]}. The surface is cleaned, oriented (normals out of the material), cut into a disk along a seam "
      "if closed or tubular, flattened (default: exact hinge unfolding when developable, else LSCM; 'paper': the "
      "paper's projection method), covered by boustrophedon lanes spaced by the sensor width on the 3D surface, and "
      "the result is measured with area-uniform samples on the true surface. Prints sweep.path.v1 JSON.");
  sub->add_option("SURFACE", args->surface, "mesh, point cloud or polygon JSON file")->required();
  sub->add_option("--width", args->width, "sensor footprint width w in m (covered within w/2)")->capture_default_str();
  sub->add_option("--overlap", args->overlap, "fraction of w that neighbouring lanes overlap, [0, 1)")
      ->capture_default_str();
  sub->add_option("--standoff", args->standoff, "tool tip distance from the surface along the normal, m")
      ->capture_default_str();
  sub->add_option("--flattening", args->flattening, "default|paper")->capture_default_str();
  sub->add_option("--floor-clearance", args->floor_clearance,
                  "the floor is z = 0: on steep surfaces keep waypoints at least this high above it, m (a tool "
                  "held along the normal cannot reach lower without touching the floor; its footprint still "
                  "covers below). 0: off, for frames without a floor at z = 0")
      ->capture_default_str();
  sub->add_option("--variant", args->variant,
                  "which path variant the waypoints follow: 0 the shortest, or the 'variant' a mission planned "
                  "with --objective total chose for this surface (the path's 'variants' list them, shortest first)")
      ->capture_default_str();
  sub->add_option("--max-waypoints", args->max_waypoints,
                  "refuse a surface whose path would need more waypoints than this (estimated from its area "
                  "and the width before any work; catches meshes in millimetres)")
      ->capture_default_str();
  sub->add_option("--out-ply", args->out_ply, "write the surface (grey) and the path (red, with normals) as PLY points");
  sub->add_option("--out-svg", args->out_svg, "write the flattened polygon (largest chart), footprint, path and uncovered samples as SVG");
  return sweep::cli::Registered{sub, [args, &g]() -> int {
    (void)g;
    sweep::planner::CoverageOptions o;
    o.width = args->width;
    o.overlap = args->overlap;
    o.standoff = args->standoff;
    o.floor_clearance = args->floor_clearance;
    o.variant = args->variant;
    o.flattening = args->flattening;
    o.max_waypoints = args->max_waypoints;
    sweep::planner::CoverageDiagnostics diag;
    const auto path = sweep::planner::PlanCoverageFile(args->surface, o, &diag);
    if (!args->out_ply.empty()) {
      sweep::geometry::PointCloud c;
      for (const auto& v : diag.surface.vertices) {
        c.points.push_back(v);
        c.normals.push_back(Vec3::Zero());
        c.colors.push_back({160, 160, 160});
      }
      if (diag.surface.vertex_normals.size() == diag.surface.vertices.size()) {
        for (std::size_t i = 0; i < diag.surface.vertices.size(); ++i) c.normals[i] = diag.surface.vertex_normals[i];
      }
      for (const auto& w : path.waypoints) {
        c.points.push_back(w.p + path.standoff * w.n);
        c.normals.push_back(w.n);
        c.colors.push_back({220, 30, 30});
      }
      sweep::geometry::SavePointsPly(args->out_ply, c);
    }
    if (!args->out_svg.empty()) WriteSvg(args->out_svg, path, diag, args->variant);
    std::cout << sweep::planner::ToJson(path).dump(2) << "\n";
    return 0;
  }};
});

}  // namespace
