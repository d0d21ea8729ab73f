// Meshing of a selected point cloud through a fitted 2D parameterisation.

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <unordered_map>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/geometry/distance.h"
#include "sweep/core/graph.h"
#include "sweep/surface/surface.h"
#include "surface_internal.h"

namespace sweep::surface {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Uniform grid over 3D points for k-nearest-neighbour queries.
class PointGrid {
 public:
  PointGrid(const std::vector<Vec3>& pts, double cell) : pts_(pts), cell_(cell) {
    for (std::size_t i = 0; i < pts.size(); ++i) grid_[Key(Cell(pts[i]))].push_back(static_cast<int>(i));
  }
  // Up to k nearest neighbours (excluding i itself) within 2 rings of cells.
  std::vector<int> Knn(int i, int k) const {
    const Eigen::Vector3i c = Cell(pts_[i]);
    std::vector<std::pair<double, int>> cand;
    for (int r = 1; r <= 3; ++r) {
      cand.clear();
      for (int dx = -r; dx <= r; ++dx) {
        for (int dy = -r; dy <= r; ++dy) {
          for (int dz = -r; dz <= r; ++dz) {
            auto it = grid_.find(Key(c + Eigen::Vector3i(dx, dy, dz)));
            if (it == grid_.end()) continue;
            for (int j : it->second) {
              if (j != i) cand.push_back({(pts_[j] - pts_[i]).squaredNorm(), j});
            }
          }
        }
      }
      if (static_cast<int>(cand.size()) >= k) break;
    }
    const int n = std::min<int>(k, static_cast<int>(cand.size()));
    std::partial_sort(cand.begin(), cand.begin() + n, cand.end());
    std::vector<int> out;
    for (int j = 0; j < n; ++j) out.push_back(cand[j].second);
    return out;
  }

 private:
  Eigen::Vector3i Cell(const Vec3& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell_)), static_cast<int>(std::floor(p.y() / cell_)),
                           static_cast<int>(std::floor(p.z() / cell_)));
  }
  static std::uint64_t Key(const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() & 0x1fffff) << 42) | (static_cast<std::uint64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(c.z() & 0x1fffff);
  }
  const std::vector<Vec3>& pts_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<int>> grid_;
};

// The face-connected piece of each vertex of `m` (a representative vertex; -1 when no face
// uses it).
std::vector<int> PieceOfVertex(const TriangleMesh& m) {
  graph::UnionFind uf(m.vertices.size());
  std::vector<char> used(m.vertices.size(), 0);
  for (const auto& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      used[f[k]] = 1;
      uf.Unite(f[k], f[(k + 1) % 3]);
    }
  }
  std::vector<int> piece(m.vertices.size(), -1);
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (used[v]) piece[v] = uf.Find(static_cast<int>(v));
  return piece;
}

// The faces of `m` that the coverage planner keeps: those of every face-connected piece of at
// least CleanOptions' min_component_area_fraction of the largest piece's area.
// Pieces are joined through shared edges, as CleanMesh joins them (not through a bow-tie vertex).
std::vector<char> PlannedFaces(const TriangleMesh& m) {
  graph::UnionFind uf(m.faces.size());
  const EdgeFaces ef(m);
  for (const auto& [k, fs] : ef.map)
    for (std::size_t i = 1; i < fs.size(); ++i) uf.Unite(fs[0], fs[i]);
  std::unordered_map<int, double> area;
  double largest = 0;
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    const auto& f = m.faces[i];
    const double a = 0.5 * (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).norm();
    largest = std::max(largest, area[uf.Find(static_cast<int>(i))] += a);
  }
  const double min_area = CleanOptions{}.min_component_area_fraction * largest;
  std::vector<char> kept(m.faces.size(), 0);
  for (std::size_t i = 0; i < m.faces.size(); ++i) kept[i] = area[uf.Find(static_cast<int>(i))] >= min_area;
  return kept;
}

// Fraction of the n points that are vertices of the largest face-connected piece of `m`.
double LargestPieceFraction(const TriangleMesh& m, int n) {
  if (m.faces.empty() || n <= 0) return 0;
  const std::vector<int> piece = PieceOfVertex(m);
  std::unordered_map<int, int> size;
  int best = 0;
  for (const int r : piece)
    if (r >= 0) best = std::max(best, ++size[r]);
  return static_cast<double>(best) / n;
}

// Fraction of the n points that are vertices of the pieces the planner keeps.
double PlannedPiecesFraction(const TriangleMesh& m, int n) {
  if (m.faces.empty() || n <= 0) return 0;
  const std::vector<char> kept = PlannedFaces(m);
  std::vector<char> used(m.vertices.size(), 0);
  for (std::size_t i = 0; i < m.faces.size(); ++i)
    if (kept[i])
      for (const int v : m.faces[i]) used[v] = 1;
  return static_cast<double>(std::count(used.begin(), used.end(), 1)) / n;
}

// Fraction of `points` within `tol` of the pieces of `m` the planner keeps.
double FractionNearPlannedPieces(const TriangleMesh& m, const std::vector<Vec3>& points, double tol) {
  if (m.faces.empty() || points.empty()) return 0;
  const std::vector<char> keep = PlannedFaces(m);
  TriangleMesh kept;
  kept.vertices = m.vertices;
  for (std::size_t i = 0; i < m.faces.size(); ++i)
    if (keep[i]) kept.faces.push_back(m.faces[i]);
  const geometry::MeshDistanceTree tree(kept);
  std::size_t near = 0;
  for (const auto& p : points) near += tree.Distance(p).distance <= tol;
  return static_cast<double>(near) / static_cast<double>(points.size());
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// A planar selection as the region its points cover, meshed on a grid in the plane (no
/// Delaunay of the raw points: on real scans that leaves bow-ties, slivers and handles that no
/// chart cutter accepts). Grid nodes `h` = 1.5 x the median spacing apart are occupied when a
/// point lies within h/2; a cell is in the region when its four nodes are; pinholes (a node
/// missing among >= 6 occupied neighbours) are filled, cells that touch only at a corner get
/// one of the two cells between them (no non-manifold vertex), and the largest edge-connected
/// piece is kept. The result is a manifold disk, with a hole wherever the scan has a gap wider
/// than about 2 h (an object standing on a table), on the fitted plane; faces face `hint` (or
/// the mean of the cloud's normals when `hint` is zero).
///
/// With `height` (a selection that is neither a plane nor a cylinder, seen as a height field
/// over its best plane), each node sits at the mean height of its points above the plane, and
/// cells whose corners differ in height by more than 3 h (a step, e.g. an object's silhouette
/// against what is behind it) are left out, as the long-edge rule of the Delaunay route did.
TriangleMesh MeshPlanarOutline(const PointCloud& cloud, const Vec3& c, const Vec3& u, const Vec3& v, Vec3 hint,
                               double spacing, bool height = false) {
  const auto& P = cloud.points;
  const double h = 1.5 * spacing;
  double umin = 1e300, vmin = 1e300, umax = -1e300, vmax = -1e300;
  for (const auto& p : P) {
    const double a = (p - c).dot(u), b = (p - c).dot(v);
    umin = std::min(umin, a);
    umax = std::max(umax, a);
    vmin = std::min(vmin, b);
    vmax = std::max(vmax, b);
  }
  // Per axis, the spacing nearest to h that divides the extent: the outline reaches the extreme
  // points exactly (a plate's grid of points gives the plate's area).
  const long long cu = std::max(1LL, std::llround((umax - umin) / h)), cv = std::max(1LL, std::llround((vmax - vmin) / h));
  const double hu = (umax - umin) / static_cast<double>(cu), hv = (vmax - vmin) / static_cast<double>(cv);
  const long long nu = cu + 1, nv = cv + 1;
  SWEEP_THROW_UNLESS(hu > 0 && hv > 0, "planar selection is a line ({:.3g} x {:.3g} m): nothing to cover",
                     umax - umin, vmax - vmin);
  SWEEP_THROW_UNLESS(nu * nv <= 50'000'000,
                     "planar selection of {:.3g} x {:.3g} m at a point spacing of {:.3g} m needs {} grid cells "
                     "(at most 5e7): down-sample it",
                     umax - umin, vmax - vmin, spacing, nu * nv);
  const int NU = static_cast<int>(nu), NV = static_cast<int>(nv);
  auto idx = [NU](int i, int j) { return static_cast<std::size_t>(j) * NU + i; };
  std::vector<char> node(static_cast<std::size_t>(NU) * NV, 0);
  const Vec3 w = u.cross(v);
  std::vector<double> hsum(height ? node.size() : 0, 0.0);
  std::vector<int> hcount(height ? node.size() : 0, 0);
  for (const auto& p : P) {
    const int i = static_cast<int>(std::lround(((p - c).dot(u) - umin) / hu));
    const int j = static_cast<int>(std::lround(((p - c).dot(v) - vmin) / hv));
    if (i >= 0 && i < NU && j >= 0 && j < NV) {
      node[idx(i, j)] = 1;
      if (height) {
        hsum[idx(i, j)] += (p - c).dot(w);
        ++hcount[idx(i, j)];
      }
    }
  }
  for (int pass = 0; pass < 2; ++pass) {  // pinholes
    std::vector<char> next = node;
    for (int j = 1; j + 1 < NV; ++j)
      for (int i = 1; i + 1 < NU; ++i) {
        if (node[idx(i, j)]) continue;
        int k = 0;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) k += (di || dj) && node[idx(i + di, j + dj)];
        if (k >= 6) {
          next[idx(i, j)] = 1;
          if (height) {  // a filled pinhole takes its neighbours' mean height
            double sh = 0;
            int nh = 0;
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                const std::size_t q2 = idx(i + di, j + dj);
                if (hcount[q2] > 0) {
                  sh += hsum[q2] / hcount[q2];
                  ++nh;
                }
              }
            if (nh > 0) {
              hsum[idx(i, j)] = sh / nh;
              hcount[idx(i, j)] = 1;
            } else {
              next[idx(i, j)] = 0;
            }
          }
        }
      }
    node.swap(next);
  }
  auto node_height = [&](int i, int j) {
    return height && hcount[idx(i, j)] > 0 ? hsum[idx(i, j)] / hcount[idx(i, j)] : 0.0;
  };
  const int CU = NU - 1, CV = NV - 1;
  SWEEP_THROW_UNLESS(CU >= 1 && CV >= 1, "planar selection too small to mesh: {:.3g} x {:.3g} m at a point "
                     "spacing of {:.3g} m", umax - umin, vmax - vmin, spacing);
  auto cid = [CU](int i, int j) { return static_cast<std::size_t>(j) * CU + i; };
  std::vector<char> cell(static_cast<std::size_t>(CU) * CV, 0);
  for (int j = 0; j < CV; ++j)
    for (int i = 0; i < CU; ++i)
      cell[cid(i, j)] = node[idx(i, j)] && node[idx(i + 1, j)] && node[idx(i, j + 1)] && node[idx(i + 1, j + 1)];
  if (height) {
    for (int j = 0; j < CV; ++j)
      for (int i = 0; i < CU; ++i) {
        if (!cell[cid(i, j)]) continue;
        const double z[4] = {node_height(i, j), node_height(i + 1, j), node_height(i, j + 1),
                             node_height(i + 1, j + 1)};
        if (*std::max_element(z, z + 4) - *std::min_element(z, z + 4) > 3 * h) cell[cid(i, j)] = 0;
      }
  }
  // Cells that meet at a corner only: add one between them (repeat until none is left); with
  // heights, drop one of them instead (the cell between may span a step).
  for (bool changed = true; changed;) {
    changed = false;
    for (int j = 0; j + 1 < CV; ++j)
      for (int i = 0; i + 1 < CU; ++i) {
        const bool a = cell[cid(i, j)], b = cell[cid(i + 1, j)], cc = cell[cid(i, j + 1)], d = cell[cid(i + 1, j + 1)];
        if ((a && d && !b && !cc) || (b && cc && !a && !d)) {
          if (height) cell[a ? cid(i, j) : cid(i + 1, j)] = 0;
          else cell[cid(a ? i + 1 : i, j)] = 1;
          changed = true;
        }
      }
  }
  // The largest edge-connected piece.
  std::vector<int> comp(cell.size(), -1);
  int best = -1, best_size = 0, ncomp = 0;
  for (std::size_t s0 = 0; s0 < cell.size(); ++s0) {
    if (!cell[s0] || comp[s0] >= 0) continue;
    std::vector<std::size_t> stack{s0};
    comp[s0] = ncomp;
    int size = 0;
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      ++size;
      const int i = static_cast<int>(k % CU), j = static_cast<int>(k / CU);
      const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
      for (int e = 0; e < 4; ++e) {
        const int a = i + di[e], b = j + dj[e];
        if (a < 0 || b < 0 || a >= CU || b >= CV) continue;
        const std::size_t q2 = cid(a, b);
        if (cell[q2] && comp[q2] < 0) {
          comp[q2] = ncomp;
          stack.push_back(q2);
        }
      }
    }
    if (size > best_size) {
      best_size = size;
      best = ncomp;
    }
    ++ncomp;
  }
  SWEEP_THROW_UNLESS(best >= 0, "point cloud too sparse to mesh: no grid cell of {:.3g} m is covered by points "
                     "at all four corners", h);
  if (ncomp > 1) log::Info("planar selection: kept the largest of {} separate pieces ({} of its cells)", ncomp, best_size);
  if (hint.squaredNorm() == 0) {
    for (const auto& nn : cloud.normals) hint += nn;
  }
  const bool flip = hint.dot(w) < 0;
  TriangleMesh mesh;
  std::vector<int> vid(node.size(), -1);
  auto vertex = [&](int i, int j) {
    int& id = vid[idx(i, j)];
    if (id < 0) {
      id = static_cast<int>(mesh.vertices.size());
      mesh.vertices.push_back(c + (umin + i * hu) * u + (vmin + j * hv) * v + node_height(i, j) * w);
    }
    return id;
  };
  for (int j = 0; j < CV; ++j)
    for (int i = 0; i < CU; ++i) {
      if (comp[cid(i, j)] != best) continue;
      const int a = vertex(i, j), b = vertex(i + 1, j), d = vertex(i + 1, j + 1), e = vertex(i, j + 1);
      if (!flip) {
        mesh.faces.push_back({a, b, d});
        mesh.faces.push_back({a, d, e});
      } else {
        mesh.faces.push_back({a, d, b});
        mesh.faces.push_back({a, e, d});
      }
    }
  return mesh;
}

}  // namespace

std::vector<std::string> MeshingOptions::Validate() const {
  std::vector<std::string> e;
  if (!(max_edge_factor > 1)) e.push_back(fmt::format("meshing.max_edge_factor must be > 1, got {}", max_edge_factor));
  if (!(planar_rms_fraction > 0)) e.push_back(fmt::format("meshing.planar_rms_fraction must be > 0, got {}", planar_rms_fraction));
  if (!(cylinder_rms_fraction > 0)) {
    e.push_back(fmt::format("meshing.cylinder_rms_fraction must be > 0, got {}", cylinder_rms_fraction));
  }
  return e;
}

TriangleMesh MeshPointCloud(const PointCloud& cloud, const MeshingOptions& options, std::string* model_out) {
  const auto problems = options.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "meshing options: {}", fmt::join(problems, "; "));
  const auto& P = cloud.points;
  SWEEP_THROW_UNLESS(P.size() >= 3, "point cloud has {} points; at least 3 are needed to mesh", P.size());
  for (std::size_t i = 0; i < P.size(); ++i) SWEEP_THROW_UNLESS(P[i].allFinite(), "point cloud: point {} is not finite", i);
  const bool has_normals = cloud.normals.size() == P.size();
  const int n = static_cast<int>(P.size());

  // PCA.
  Vec3 c = Vec3::Zero();
  for (const auto& p : P) c += p;
  c /= n;
  geometry::Mat3 cov = geometry::Mat3::Zero();
  for (const auto& p : P) cov += (p - c) * (p - c).transpose();
  cov /= n;
  Eigen::SelfAdjointEigenSolver<geometry::Mat3> es(cov);
  const double extent = 2 * std::sqrt(std::max(es.eigenvalues()(2), 0.0));
  SWEEP_THROW_UNLESS(extent > 0, "point cloud: all {} points coincide", n);
  const double plane_rms = std::sqrt(std::max(es.eigenvalues()(0), 0.0));
  const Vec3 u = es.eigenvectors().col(2), v = es.eigenvectors().col(1), w = es.eigenvectors().col(0);

  // Median nearest-neighbour spacing (on a sample of points).
  double cell = extent / std::max(1.0, std::sqrt(static_cast<double>(n)));
  PointGrid grid(P, cell);
  std::vector<double> nn;
  const int stride = std::max(1, n / 2000);
  for (int i = 0; i < n; i += stride) {
    auto k = grid.Knn(i, 1);
    if (!k.empty()) nn.push_back((P[k[0]] - P[i]).norm());
  }
  const double spacing = Median(nn);
  SWEEP_THROW_UNLESS(spacing > 0, "point cloud too sparse to mesh: no neighbours found");

  std::vector<Vec2> q(n);
  std::string model;
  const Vec3 outward_hint = w;  // plane / height field without normals: the PCA normal
  Vec3 axis_point = c, axis_dir = w;  // cylinder fit
  if (plane_rms <= options.planar_rms_fraction * extent) {
    if (model_out) *model_out = "plane";
    return MeshPlanarOutline(cloud, c, u, v, has_normals ? Vec3::Zero() : Vec3(outward_hint), spacing);
  } else {
    // Cylinder: axis = direction most perpendicular to the normals.
    std::vector<Vec3> normals;
    if (has_normals) {
      normals = cloud.normals;
    } else {
      normals.resize(n);
      for (int i = 0; i < n; ++i) {
        auto k = grid.Knn(i, 12);
        geometry::Mat3 C = geometry::Mat3::Zero();
        Vec3 m = P[i];
        for (int j : k) m += P[j];
        m /= static_cast<double>(k.size() + 1);
        C += (P[i] - m) * (P[i] - m).transpose();
        for (int j : k) C += (P[j] - m) * (P[j] - m).transpose();
        Eigen::SelfAdjointEigenSolver<geometry::Mat3> le(C);
        normals[i] = le.eigenvectors().col(0);
      }
    }
    geometry::Mat3 N = geometry::Mat3::Zero();
    for (const auto& nm : normals) {
      if (nm.norm() > 0) N += nm.normalized() * nm.normalized().transpose();
    }
    Eigen::SelfAdjointEigenSolver<geometry::Mat3> ns(N);
    const Vec3 axis = ns.eigenvectors().col(0).normalized();
    Vec3 e1 = axis.unitOrthogonal();
    Vec3 e2 = axis.cross(e1);
    // Kasa circle fit in the plane perpendicular to the axis: x^2 + y^2 + D x + E y + F = 0.
    Eigen::MatrixXd A(n, 3);
    Eigen::VectorXd b(n);
    for (int i = 0; i < n; ++i) {
      const double x = (P[i] - c).dot(e1), y = (P[i] - c).dot(e2);
      A.row(i) << x, y, 1;
      b(i) = -(x * x + y * y);
    }
    const Eigen::Vector3d sol = A.colPivHouseholderQr().solve(b);
    const Vec2 center(-sol(0) / 2, -sol(1) / 2);
    const double r2 = center.squaredNorm() - sol(2);
    const double radius = r2 > 0 ? std::sqrt(r2) : 0;
    double res = 0;
    std::vector<double> theta(n);
    for (int i = 0; i < n; ++i) {
      const Vec2 xy((P[i] - c).dot(e1) - center.x(), (P[i] - c).dot(e2) - center.y());
      res += std::pow(xy.norm() - radius, 2);
      theta[i] = std::atan2(xy.y(), xy.x());
    }
    res = std::sqrt(res / n);
    if (radius > 0 && res <= options.cylinder_rms_fraction * radius && radius < 10 * extent) {
      model = "cylinder";
      // Cut at the largest angular gap so the unrolled strip is contiguous.
      std::vector<double> sorted = theta;
      std::sort(sorted.begin(), sorted.end());
      double gap = sorted.front() + 2 * kPi - sorted.back(), cut = sorted.back();
      for (std::size_t i = 1; i < sorted.size(); ++i) {
        if (sorted[i] - sorted[i - 1] > gap) {
          gap = sorted[i] - sorted[i - 1];
          cut = sorted[i - 1];
        }
      }
      for (int i = 0; i < n; ++i) {
        double t = theta[i] - cut;
        while (t <= 0) t += 2 * kPi;
        q[i] = Vec2(radius * t, (P[i] - c).dot(axis));
      }
      axis_dir = axis;
      axis_point = c + center.x() * e1 + center.y() * e2;
    } else {
      model = "height-field";
      log::Warn("point cloud fits neither a plane nor a cylinder (radial rms {:.3g} m); meshing it as a height field",
                res);
      for (int i = 0; i < n; ++i) q[i] = Vec2((P[i] - c).dot(u), (P[i] - c).dot(v));
    }
  }
  // Delaunay in the parameter plane, cull long edges (in the plane and in 3D).
  const auto tris = Delaunay2(q);
  const double max_edge = options.max_edge_factor * spacing;
  TriangleMesh mesh;
  mesh.vertices = P;
  for (const auto& t : tris) {
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if ((q[a] - q[b]).norm() > max_edge || (P[a] - P[b]).norm() > max_edge) ok = false;
    }
    if (!ok) continue;
    std::array<int, 3> f = t;
    const Vec3 fn = (P[f[1]] - P[f[0]]).cross(P[f[2]] - P[f[0]]);
    Vec3 want;
    if (has_normals) {
      want = cloud.normals[f[0]] + cloud.normals[f[1]] + cloud.normals[f[2]];
    } else if (model == "cylinder") {
      const Vec3 m = (P[f[0]] + P[f[1]] + P[f[2]]) / 3.0 - axis_point;
      want = m - m.dot(axis_dir) * axis_dir;  // away from the axis
    } else {
      want = outward_hint;
    }
    if (fn.dot(want) < 0) std::swap(f[1], f[2]);
    mesh.faces.push_back(f);
  }
  if (model == "height-field") {
    // An object that is no height field (seen from several sides) folds over its plane: the
    // culled Delaunay mesh falls apart, its largest piece holding less than 90 % of the points.
    // Then the points are reconstructed in 3D (advancing front, implicit) and the mesh whose
    // pieces that the planner keeps (those of at least 5 % of the largest's area) hold more of
    // them is kept.
    if (LargestPieceFraction(mesh, n) < 0.9) {
      const double held = PlannedPiecesFraction(mesh, n);
      TriangleMesh af;
      af.vertices = P;
      for (const auto& t : AdvancingFront(P)) {
        bool ok = true;
        for (int k = 0; k < 3 && ok; ++k) ok = (P[t[k]] - P[t[(k + 1) % 3]]).norm() <= max_edge;
        if (ok) af.faces.push_back(t);
      }
      const double af_held = PlannedPiecesFraction(af, n);
      // With oriented normals (every scan's), the zero level set of the points' signed distance:
      // one sheet where noisy frames left two, judged by the pieces the planner keeps.
      double im_held = 0;
      TriangleMesh im;
      if (has_normals) {
        // Trimmed to the points (faces farther than 1.6 grid steps from every point cut off),
        // unless that cuts pieces into crumbs the planner drops (below 5 % of the largest) and
        // the untrimmed surface holds 1 % more of the points; and trimmed tighter (0.7 steps:
        // no rim, fewer sheets bridging gaps) when that holds within 0.3 points as many (TUM
        // fr1_rpy: 5 of 11 objects, their paths 16-26 % shorter, the coverage of their points
        // -0.8 to +0.9 points).
        try {
          const std::vector<double> trims{0.7, 1.6, 0.0};
          auto meshes = MeshOrientedPoints(cloud, 2 * spacing, trims);
          std::vector<double> near(meshes.size());
          for (std::size_t i = 0; i < meshes.size(); ++i) near[i] = FractionNearPlannedPieces(meshes[i], P, 2 * spacing);
          std::size_t pick = near[2] > near[1] + 0.01 ? 2 : 1;
          if (pick == 1 && near[0] >= near[1] - 0.003) pick = 0;
          log::Info("implicit mesh: trims {} hold {:.4f} of the points in the pieces planned; trim {} kept",
                    fmt::join(trims, "/"), fmt::join(near, "/"), trims[pick]);
          im = std::move(meshes[pick]);
          im_held = near[pick];
        } catch (const Error& e) {  // e.g. near-duplicate points: a grid too fine for the cloud's extent
          log::Info("implicit meshing not used: {}", e.what());
          im_held = 0;
        }
      }
      log::Info("height field holds {:.1f} % of the {} points in the pieces planned; advancing front {:.1f} %, "
                "implicit {:.1f} %", 100 * held, n, 100 * af_held, 100 * im_held);
      if (im_held > held && im_held >= af_held - 0.05) {
        if (model_out) *model_out = "implicit";
        return im;
      }
      if (af_held > held) {
        // Orientation: consistent per piece; towards the normals (or the PCA hint) on the whole.
        double agree = 0;
        for (const auto& f : af.faces) {
          const Vec3 fn = (P[f[1]] - P[f[0]]).cross(P[f[2]] - P[f[0]]);
          agree += fn.dot(has_normals ? Vec3(cloud.normals[f[0]] + cloud.normals[f[1]] + cloud.normals[f[2]])
                                      : Vec3(outward_hint));
        }
        if (agree < 0) {
          for (auto& f : af.faces) std::swap(f[1], f[2]);
        }
        if (model_out) *model_out = "advancing-front";
        return af;
      }
    }
    // The Delaunay of real scan points often leaves handles, bow-ties or pieces that no chart
    // cutter takes: then the grid route, which gives one manifold disk (with holes).
    // Judged as the coverage planner will see it: prepared into disk charts (cleaned, split,
    // cut); a mesh it refuses is meshed on the grid instead.
    std::string refused = mesh.faces.empty() ? "no triangle" : "";
    if (refused.empty()) {
      try {
        (void)PrepareSurface(mesh, SurfaceOptions{});
      } catch (const Error& e) {
        refused = e.what();
      }
    }
    if (!refused.empty()) {
      log::Info("height field: the Delaunay mesh cannot be prepared for coverage ({}); meshing it on a grid instead",
                refused);
      if (model_out) *model_out = model;
      return MeshPlanarOutline(cloud, c, u, v, has_normals ? Vec3::Zero() : Vec3(outward_hint), spacing, true);
    }
  }
  SWEEP_THROW_UNLESS(mesh.faces.size() >= 1,
                     "point cloud too sparse to mesh: no triangle has all edges below {:.3g} m ({} x median spacing)",
                     max_edge, options.max_edge_factor);
  if (model_out) *model_out = model;
  return mesh;
}

}  // namespace sweep::surface
