// Flattening of a disk mesh: exact hinge unfolding, the paper's projection method, LSCM.

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "sweep/core/check.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/surface/surface.h"
#include "surface_internal.h"

namespace sweep::surface {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;

Vec2 Perp(const Vec2& t) { return {-t.y(), t.x()}; }

// Breadth-first unfolding over faces. hinge: each new vertex is placed from its exact 3D
// distances to the shared edge (rigid rotation about the hinge, an isometry for developable
// disks). paper: the new vertex is orthogonally projected into the plane of the face it is
// reached from and mapped with that face's (3D -> 2D) affine map (the paper's sec. II-B2 /
// ref. [30] "project adjacent vertices into the current face's plane").
std::vector<Vec2> Unfold(const TriangleMesh& m, bool paper) {
  EdgeFaces ef(m);
  const int nf = static_cast<int>(m.faces.size());
  std::vector<Vec2> uv(m.vertices.size(), Vec2::Zero());
  std::vector<char> placed(m.vertices.size(), 0), visited(nf, 0);
  Vec3 c = Vec3::Zero();
  for (const auto& v : m.vertices) c += v;
  c /= static_cast<double>(m.vertices.size());
  int start = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int f = 0; f < nf; ++f) {
    const auto& t = m.faces[f];
    const double d = ((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0 - c).squaredNorm();
    if (d < best) {
      best = d;
      start = f;
    }
  }
  auto place_hinge = [&](int a, int b, int cc) {
    const Vec3 e = m.vertices[b] - m.vertices[a];
    const Vec3 w = m.vertices[cc] - m.vertices[a];
    const Vec3 eh = e.normalized();
    const double x = w.dot(eh);
    const double y = eh.cross(w).norm();
    Vec2 t = uv[b] - uv[a];
    t = t.norm() > 0 ? Vec2(t.normalized()) : Vec2::UnitX();
    return Vec2(uv[a] + x * t + y * Perp(t));
  };
  {
    const auto& t = m.faces[start];
    uv[t[0]] = Vec2::Zero();
    uv[t[1]] = Vec2((m.vertices[t[1]] - m.vertices[t[0]]).norm(), 0);
    placed[t[0]] = placed[t[1]] = 1;
    uv[t[2]] = place_hinge(t[0], t[1], t[2]);
    placed[t[2]] = 1;
  }
  std::queue<int> q;
  q.push(start);
  visited[start] = 1;
  while (!q.empty()) {
    const int g = q.front();
    q.pop();
    const auto& tg = m.faces[g];
    for (int k = 0; k < 3; ++k) {
      const int a = tg[k], b = tg[(k + 1) % 3];
      const auto& fs = ef.Of(a, b);
      if (fs.size() != 2) continue;
      const int f = fs[0] == g ? fs[1] : fs[0];
      if (visited[f]) continue;
      visited[f] = 1;
      q.push(f);
      const auto& tf = m.faces[f];
      int j = 0;
      while (tf[j] == a || tf[j] == b) ++j;
      const int cc = tf[j];
      if (placed[cc]) continue;
      // In f the shared edge runs b -> a (consistent orientation): c is left of b -> a.
      if (!paper) {
        uv[cc] = place_hinge(b, a, cc);
      } else {
        const Vec3& p0 = m.vertices[tg[0]];
        const Vec3 e1 = m.vertices[tg[1]] - p0, e2 = m.vertices[tg[2]] - p0;
        const Vec3 n = e1.cross(e2).normalized();
        const Vec3 cp = m.vertices[cc] - (m.vertices[cc] - p0).dot(n) * n;  // projection into g's plane
        Eigen::Matrix2d G;
        G << e1.dot(e1), e1.dot(e2), e1.dot(e2), e2.dot(e2);
        const Eigen::Vector2d rhs((cp - p0).dot(e1), (cp - p0).dot(e2));
        const Eigen::Vector2d ab = G.ldlt().solve(rhs);
        uv[cc] = uv[tg[0]] + ab(0) * (uv[tg[1]] - uv[tg[0]]) + ab(1) * (uv[tg[2]] - uv[tg[0]]);
      }
      placed[cc] = 1;
    }
  }
  for (int f = 0; f < nf; ++f) {
    SWEEP_THROW_UNLESS(visited[f], "flatten: face {} is not connected to the rest of the mesh", f);
  }
  return uv;
}

double MaxEdgeError(const TriangleMesh& m, const std::vector<Vec2>& uv) {
  double e = 0;
  for (const auto& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      const double l3 = (m.vertices[a] - m.vertices[b]).norm();
      const double l2 = (uv[a] - uv[b]).norm();
      if (l3 > 0) e = std::max(e, std::abs(l2 / l3 - 1));
    }
  }
  return e;
}

bool AllPositive(const TriangleMesh& m, const std::vector<Vec2>& uv) {
  for (const auto& f : m.faces) {
    const Vec2 a = uv[f[1]] - uv[f[0]], b = uv[f[2]] - uv[f[0]];
    if (a.x() * b.y() - a.y() * b.x() <= 0) return false;
  }
  return true;
}

}  // namespace

std::vector<std::string> FlattenOptions::Validate() const {
  std::vector<std::string> e;
  if (method != "default" && method != "paper" && method != "lscm" && method != "hinge") {
    e.push_back(fmt::format("flattening must be default|paper|lscm|hinge, got '{}'", method));
  }
  if (!(developable_tolerance_rad > 0 && developable_tolerance_rad < 0.1)) {
    e.push_back(fmt::format("flatten.developable_tolerance_rad must be in (0, 0.1), got {}", developable_tolerance_rad));
  }
  return e;
}

SurfaceMap Flatten(const TriangleMesh& disk, const FlattenOptions& options, FlattenReport* report) {
  const auto problems = options.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "flatten options: {}", fmt::join(problems, "; "));
  geometry::ValidateMesh(disk, "flatten input");
  const Topology t = AnalyseTopology(disk);
  SWEEP_THROW_UNLESS(t.components == 1 && t.genus == 0 && t.non_manifold_edges == 0 && t.boundary_loops >= 1 &&
                         t.kind == "disk",
                     "flatten: mesh is not a topological disk (kind {}, {} components, genus {}, {} loops, {} "
                     "non-manifold edges); cut it first",
                     t.kind, t.components, t.genus, t.boundary_loops, t.non_manifold_edges);
  FlattenReport rep;
  // Angle defect at interior vertices (discrete Gaussian curvature).
  const std::vector<double> angle_sum = geometry::VertexAngleSums(disk);
  std::vector<char> boundary(disk.vertices.size(), 0);
  for (const auto& l : geometry::BoundaryLoops(disk)) {
    for (int v : l) boundary[v] = 1;
  }
  for (std::size_t v = 0; v < disk.vertices.size(); ++v) {
    if (!boundary[v]) rep.max_angle_defect_rad = std::max(rep.max_angle_defect_rad, std::abs(kTwoPi - angle_sum[v]));
  }
  std::vector<Vec2> uv;
  std::string method = options.method;
  if (method == "default") method = rep.max_angle_defect_rad <= options.developable_tolerance_rad ? "hinge" : "lscm";
  if (method == "hinge") {
    uv = Unfold(disk, false);
    const double err = MaxEdgeError(disk, uv);
    if ((err > 1e-5 || !AllPositive(disk, uv)) && options.method == "default") {
      method = "lscm";  // not developable enough, or the unfolding overlaps itself
    }
  }
  if (method == "paper") uv = Unfold(disk, true);
  if (method == "lscm") {
    std::string error;
    SWEEP_THROW_UNLESS(LscmParameterize(disk, &uv, &error), "flatten: {}", error);
    // Rescale so that the total area is preserved (the map is conformal, scale varies).
    double a2 = 0, a3 = geometry::MeshArea(disk);
    for (const auto& f : disk.faces) {
      const Vec2 a = uv[f[1]] - uv[f[0]], b = uv[f[2]] - uv[f[0]];
      a2 += 0.5 * std::abs(a.x() * b.y() - a.y() * b.x());
    }
    SWEEP_THROW_UNLESS(a2 > 0, "flatten: LSCM produced a degenerate map");
    const double s = std::sqrt(a3 / a2);
    for (auto& p : uv) p *= s;
  }
  rep.method = method;
  rep.max_edge_error_rel = MaxEdgeError(disk, uv);
  SurfaceMap map(disk, std::move(uv), method);
  rep.sigma_min = std::numeric_limits<double>::infinity();
  rep.sigma_max = 0;
  for (const auto& s : map.stretch()) {
    rep.sigma_min = std::min(rep.sigma_min, s.sigma_min);
    rep.sigma_max = std::max(rep.sigma_max, s.sigma_max);
  }
  rep.area_ratio = map.area2() > 0 ? map.area3() / map.area2() : 0;
  if (report) *report = rep;
  return map;
}

}  // namespace sweep::surface
