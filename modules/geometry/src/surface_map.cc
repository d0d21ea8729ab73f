#include "sweep/geometry/surface_map.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "sweep/core/check.h"
#include "sweep/geometry/polygon.h"

namespace sweep::geometry {
namespace {

double Cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

Vec3 Barycentric(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  const double d = Cross2(b - a, c - a);
  if (std::abs(d) < 1e-300) return Vec3(-1, -1, -1);
  const double l1 = Cross2(p - a, c - a) / d;
  const double l2 = Cross2(b - a, p - a) / d;
  return Vec3(1 - l1 - l2, l1, l2);
}

Vec2 ClosestOnSeg(const Vec2& a, const Vec2& b, const Vec2& p) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

}  // namespace

std::vector<std::vector<int>> BoundaryLoops(const TriangleMesh& mesh, int* non_manifold_edges) {
  std::map<std::pair<int, int>, int> count;  // undirected edge -> uses
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  }
  int nm = 0;
  std::multimap<int, int> next;  // directed boundary half-edges a -> b
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      const int c = count[{std::min(a, b), std::max(a, b)}];
      if (c == 1) next.emplace(a, b);
    }
  }
  for (const auto& [e, c] : count) {
    if (c > 2) ++nm;
  }
  if (non_manifold_edges) *non_manifold_edges = nm;
  std::vector<std::vector<int>> loops;
  while (!next.empty()) {
    auto it = next.begin();
    const int start = it->first;
    std::vector<int> loop{start};
    int cur = it->second;
    next.erase(it);
    while (cur != start) {
      loop.push_back(cur);
      auto nx = next.find(cur);
      if (nx == next.end()) break;  // open chain (inconsistent orientation): keep what we have
      cur = nx->second;
      next.erase(nx);
    }
    if (loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

std::vector<Vec3> ComputeVertexNormals(const TriangleMesh& mesh) {
  std::vector<Vec3> n(mesh.vertices.size(), Vec3::Zero());
  for (const auto& f : mesh.faces) {
    const Vec3 fn = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    for (int v : f) n[v] += fn;
  }
  for (auto& v : n) {
    const double l = v.norm();
    v = l > 0 ? Vec3(v / l) : Vec3::UnitZ();
  }
  return n;
}

std::vector<double> VertexAngleSums(const TriangleMesh& mesh) {
  std::vector<double> sum(mesh.vertices.size(), 0.0);
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = mesh.vertices[f[(k + 1) % 3]] - mesh.vertices[f[k]];
      const Vec3 b = mesh.vertices[f[(k + 2) % 3]] - mesh.vertices[f[k]];
      sum[f[k]] += std::atan2(a.cross(b).norm(), a.dot(b));
    }
  }
  return sum;
}

double MeshArea(const TriangleMesh& mesh) {
  double a = 0;
  for (const auto& f : mesh.faces) {
    a += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
  }
  return a;
}

SurfaceMap::SurfaceMap(TriangleMesh mesh, std::vector<Vec2> uv, std::string method)
    : mesh_(std::move(mesh)), uv_(std::move(uv)), method_(std::move(method)) {
  SWEEP_THROW_UNLESS(!mesh_.faces.empty(), "surface map: mesh has no faces");
  SWEEP_THROW_UNLESS(uv_.size() == mesh_.vertices.size(), "surface map: {} uv points for {} vertices", uv_.size(),
                     mesh_.vertices.size());
  double signed_area = 0;
  for (const auto& f : mesh_.faces) signed_area += 0.5 * Cross2(uv_[f[1]] - uv_[f[0]], uv_[f[2]] - uv_[f[0]]);
  if (signed_area < 0) {
    for (auto& p : uv_) p.x() = -p.x();
  }
  if (mesh_.vertex_normals.size() != mesh_.vertices.size()) mesh_.vertex_normals = ComputeVertexNormals(mesh_);
  jac_.resize(mesh_.faces.size());
  stretch_.resize(mesh_.faces.size());
  area3_ = area2_ = 0;
  for (std::size_t i = 0; i < mesh_.faces.size(); ++i) {
    const auto& f = mesh_.faces[i];
    Eigen::Matrix<double, 3, 2> P;
    P.col(0) = mesh_.vertices[f[1]] - mesh_.vertices[f[0]];
    P.col(1) = mesh_.vertices[f[2]] - mesh_.vertices[f[0]];
    Eigen::Matrix2d U;
    U.col(0) = uv_[f[1]] - uv_[f[0]];
    U.col(1) = uv_[f[2]] - uv_[f[0]];
    const double det = U.determinant();
    area3_ += 0.5 * P.col(0).cross(P.col(1)).norm();
    area2_ += 0.5 * std::abs(det);
    if (std::abs(det) < 1e-300) {
      jac_[i].setZero();
      stretch_[i] = {std::numeric_limits<double>::infinity(), 0, Vec2::UnitX()};
      continue;
    }
    jac_[i] = P * U.inverse();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(jac_[i].transpose() * jac_[i]);
    stretch_[i].sigma_min = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
    stretch_[i].sigma_max = std::sqrt(std::max(0.0, es.eigenvalues()(1)));
    stretch_[i].dir_max = es.eigenvectors().col(1);
  }
  BuildBoundary();
  BuildIndex();
}

double SurfaceMap::CrossStretch(int f, const Vec2& d) const {
  const Eigen::Matrix2d G = jac_[f].transpose() * jac_[f];
  const double det = G.determinant();
  if (!(det > 1e-300)) return std::numeric_limits<double>::infinity();
  const Eigen::Matrix2d Gi = G.inverse();
  const double g = d.dot(Gi * d);
  return g > 0 ? 1.0 / std::sqrt(g) : std::numeric_limits<double>::infinity();
}

Vec3 SurfaceMap::FaceNormal(int f) const {
  const auto& t = mesh_.faces[f];
  const Vec3 n = (mesh_.vertices[t[1]] - mesh_.vertices[t[0]]).cross(mesh_.vertices[t[2]] - mesh_.vertices[t[0]]);
  const double l = n.norm();
  return l > 0 ? Vec3(n / l) : Vec3::UnitZ();
}

void SurfaceMap::BuildBoundary() {
  const auto loops = BoundaryLoops(mesh_);
  std::vector<std::vector<Vec2>> rings;
  for (const auto& l : loops) {
    std::vector<Vec2> r;
    for (int v : l) r.push_back(uv_[v]);
    rings.push_back(std::move(r));
  }
  boundary_ = Polygon2{};
  if (rings.empty()) return;
  std::size_t outer = 0;
  for (std::size_t i = 1; i < rings.size(); ++i) {
    if (std::abs(SignedArea(rings[i])) > std::abs(SignedArea(rings[outer]))) outer = i;
  }
  boundary_.outer = rings[outer];
  for (std::size_t i = 0; i < rings.size(); ++i) {
    if (i != outer) boundary_.holes.push_back(rings[i]);
  }
  boundary_ = Normalized(boundary_);
}

void SurfaceMap::BuildIndex() {
  Eigen::AlignedBox2d box;
  for (const auto& p : uv_) box.extend(p);
  grid_min_ = box.min();
  const Vec2 ext = box.diagonal().cwiseMax(1e-12);
  cell_ = std::max(1.5 * std::sqrt(std::max(area2_, 1e-300) / mesh_.faces.size()), 1e-12);
  const double max_cells = 4e6;
  if ((ext.x() / cell_ + 1) * (ext.y() / cell_ + 1) > max_cells) {
    cell_ = std::sqrt(ext.x() * ext.y() / max_cells) * 1.01 + 1e-12;
  }
  nx_ = static_cast<int>(ext.x() / cell_) + 1;
  ny_ = static_cast<int>(ext.y() / cell_) + 1;
  cells_.assign(static_cast<std::size_t>(nx_) * ny_, {});
  for (std::size_t i = 0; i < mesh_.faces.size(); ++i) {
    Eigen::AlignedBox2d fb;
    for (int v : mesh_.faces[i]) fb.extend(uv_[v]);
    const int x0 = std::clamp(static_cast<int>((fb.min().x() - grid_min_.x()) / cell_), 0, nx_ - 1);
    const int x1 = std::clamp(static_cast<int>((fb.max().x() - grid_min_.x()) / cell_), 0, nx_ - 1);
    const int y0 = std::clamp(static_cast<int>((fb.min().y() - grid_min_.y()) / cell_), 0, ny_ - 1);
    const int y1 = std::clamp(static_cast<int>((fb.max().y() - grid_min_.y()) / cell_), 0, ny_ - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) cells_[static_cast<std::size_t>(y) * nx_ + x].push_back(static_cast<int>(i));
    }
  }
}

SurfacePoint SurfaceMap::At(int f, const Vec3& bary) const {
  SurfacePoint s;
  s.face = f;
  s.bary = bary;
  const auto& t = mesh_.faces[f];
  s.p = bary[0] * mesh_.vertices[t[0]] + bary[1] * mesh_.vertices[t[1]] + bary[2] * mesh_.vertices[t[2]];
  Vec3 n = bary[0] * mesh_.vertex_normals[t[0]] + bary[1] * mesh_.vertex_normals[t[1]] +
           bary[2] * mesh_.vertex_normals[t[2]];
  s.n = n.norm() > 1e-12 ? Vec3(n.normalized()) : FaceNormal(f);
  s.inside = true;
  return s;
}

SurfacePoint SurfaceMap::Locate(const Vec2& q) const {
  SWEEP_CHECK(!cells_.empty());
  const int cx = static_cast<int>(std::floor((q.x() - grid_min_.x()) / cell_));
  const int cy = static_cast<int>(std::floor((q.y() - grid_min_.y()) / cell_));
  const double tol = -1e-10;
  if (cx >= 0 && cy >= 0 && cx < nx_ && cy < ny_) {
    for (int f : cells_[static_cast<std::size_t>(cy) * nx_ + cx]) {
      const auto& t = mesh_.faces[f];
      const Vec3 b = Barycentric(q, uv_[t[0]], uv_[t[1]], uv_[t[2]]);
      if (b.minCoeff() >= tol) {
        const Vec3 bc = b.cwiseMax(0.0) / b.cwiseMax(0.0).sum();
        return At(f, bc);
      }
    }
  }
  // Outside (or in a gap): nearest triangle by expanding rings of cells.
  double best = std::numeric_limits<double>::infinity();
  int best_f = -1;
  Vec2 best_q = q;
  auto test_face = [&](int f) {
    const auto& t = mesh_.faces[f];
    const Vec3 b = Barycentric(q, uv_[t[0]], uv_[t[1]], uv_[t[2]]);
    if (b.minCoeff() >= tol) {
      best = 0;
      best_f = f;
      best_q = q;
      return;
    }
    for (int k = 0; k < 3; ++k) {
      const Vec2 c = ClosestOnSeg(uv_[t[k]], uv_[t[(k + 1) % 3]], q);
      const double d = (c - q).norm();
      if (d < best) {
        best = d;
        best_f = f;
        best_q = c;
      }
    }
  };
  const int ccx = std::clamp(cx, 0, nx_ - 1), ccy = std::clamp(cy, 0, ny_ - 1);
  const double offset = std::max({0.0, grid_min_.x() - q.x(), q.x() - (grid_min_.x() + nx_ * cell_),
                                  grid_min_.y() - q.y(), q.y() - (grid_min_.y() + ny_ * cell_)});
  const int rmax = std::max(nx_, ny_);
  for (int r = 0; r <= rmax; ++r) {
    for (int y = ccy - r; y <= ccy + r; ++y) {
      if (y < 0 || y >= ny_) continue;
      for (int x = ccx - r; x <= ccx + r; ++x) {
        if (x < 0 || x >= nx_) continue;
        if (std::max(std::abs(x - ccx), std::abs(y - ccy)) != r) continue;
        for (int f : cells_[static_cast<std::size_t>(y) * nx_ + x]) test_face(f);
      }
    }
    if (best_f >= 0 && best <= offset + (r)*cell_) break;
  }
  SWEEP_CHECK(best_f >= 0);
  const auto& t = mesh_.faces[best_f];
  Vec3 b = Barycentric(best_q, uv_[t[0]], uv_[t[1]], uv_[t[2]]).cwiseMax(0.0);
  b /= std::max(b.sum(), 1e-300);
  SurfacePoint s = At(best_f, b);
  s.inside = best <= 1e-9 * std::max(cell_, 1e-12);
  return s;
}

}  // namespace sweep::geometry
