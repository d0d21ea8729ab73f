// The coverage measures: area-uniform samples on the true surface, and the paper's.

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <unordered_map>

#include "sweep/core/check.h"
#include "sweep/coverage/coverage.h"

namespace sweep::coverage {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3i CellOf(const Vec3& p, const Vec3& origin, double cell) {
  return ((p - origin) / cell).array().floor().cast<int>();
}
std::uint64_t Key(const Eigen::Vector3i& c) {
  // 21 bits per axis (cells are >= 0 from the box's corner; the ring search may step to -1).
  auto u = [](int v) { return static_cast<std::uint64_t>(v + 1) & 0x1fffffu; };
  return u(c.x()) | (u(c.y()) << 21) | (u(c.z()) << 42);
}
std::uint64_t CellKey(const Vec3& p, const Vec3& origin, double cell) { return Key(CellOf(p, origin, cell)); }
// Calls fn for every cell within Chebyshev distance `ring` of c (the whole cube).
template <typename Fn>
void ForCells(const Eigen::Vector3i& c, int ring, Fn&& fn) {
  for (int z = -ring; z <= ring; ++z)
    for (int y = -ring; y <= ring; ++y)
      for (int x = -ring; x <= ring; ++x) fn(Eigen::Vector3i(c.x() + x, c.y() + y, c.z() + z));
}

double SegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Uniform grid of path segments (CSR layout).
class SegmentGrid {
 public:
  // `lifts`: the steps into these points leave no footprint; each is kept as the point itself
  // (a zero-length segment), so that a piece of one point still counts.
  SegmentGrid(const std::vector<Vec3>& path, const Eigen::AlignedBox3d& box, double cell,
              const std::vector<std::size_t>& lifts = {})
      : path_(path), from_(path.size() > 0 ? path.size() - 1 : 0) {
    std::iota(from_.begin(), from_.end(), 0);
    for (const std::size_t i : lifts) {
      SWEEP_THROW_UNLESS(i >= 1 && i < path.size(), "coverage measure: lift at point {} of a {}-point path", i,
                         path.size());
      from_[i - 1] = static_cast<int>(i);
    }
    cell_ = cell;
    const Vec3 ext = box.diagonal();
    auto dims = [&](double c) {
      return Eigen::Vector3i(static_cast<int>(ext.x() / c) + 1, static_cast<int>(ext.y() / c) + 1,
                             static_cast<int>(ext.z() / c) + 1);
    };
    while (static_cast<double>(dims(cell_).cast<double>().prod()) > 1.6e7) cell_ *= 1.5;
    n_ = dims(cell_);
    min_ = box.min();
    const std::size_t ncell = static_cast<std::size_t>(n_.x()) * n_.y() * n_.z();
    std::vector<int> count(ncell + 1, 0);
    auto for_cells = [&](int s, auto&& fn) {
      Eigen::AlignedBox3d sb;
      sb.extend(path_[from_[s]]);
      sb.extend(path_[s + 1]);
      const Eigen::Vector3i lo = Cell(sb.min()), hi = Cell(sb.max());
      for (int z = lo.z(); z <= hi.z(); ++z) {
        for (int y = lo.y(); y <= hi.y(); ++y) {
          for (int x = lo.x(); x <= hi.x(); ++x) fn(Index(x, y, z));
        }
      }
    };
    const int ns = static_cast<int>(path_.size()) - 1;
    for (int s = 0; s < ns; ++s) for_cells(s, [&](std::size_t c) { ++count[c + 1]; });
    for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
    start_ = count;
    items_.resize(count[ncell]);
    std::vector<int> fill(count.begin(), count.end() - 1);
    for (int s = 0; s < ns; ++s) for_cells(s, [&](std::size_t c) { items_[fill[c]++] = s; });
    arc_.assign(path_.size(), 0.0);
    for (std::size_t i = 1; i < path_.size(); ++i) arc_[i] = arc_[i - 1] + (path_[i] - path_[i - 1]).norm();
  }
  Eigen::Vector3i Cell(const Vec3& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<int>(std::floor((p[k] - min_[k]) / cell_)), 0, n_[k] - 1);
    return c;
  }
  std::size_t Index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * n_.y() + y) * n_.x() + x;
  }
  // Visits segments in cells at Chebyshev ring r around cell c.
  template <typename Fn>
  void Ring(const Eigen::Vector3i& c, int r, Fn&& fn) const {
    for (int z = c.z() - r; z <= c.z() + r; ++z) {
      if (z < 0 || z >= n_.z()) continue;
      for (int y = c.y() - r; y <= c.y() + r; ++y) {
        if (y < 0 || y >= n_.y()) continue;
        for (int x = c.x() - r; x <= c.x() + r; ++x) {
          if (x < 0 || x >= n_.x()) continue;
          if (std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())}) != r) continue;
          const std::size_t i = Index(x, y, z);
          for (int k = start_[i]; k < start_[i + 1]; ++k) fn(items_[k]);
        }
      }
    }
  }
  int MaxRing() const { return std::max({n_.x(), n_.y(), n_.z()}); }
  double cell() const { return cell_; }
  double Arc(int s) const { return arc_[from_[s]]; }
  // The first point of segment s (s + 1 itself where the tool lifts into s + 1).
  int From(int s) const { return from_[s]; }

 private:
  const std::vector<Vec3>& path_;
  std::vector<int> from_;
  double cell_ = 1;
  Eigen::Vector3i n_;
  Vec3 min_;
  std::vector<int> start_, items_;
  std::vector<double> arc_;
};

// Distance of p to the polyline through the grid: exact within ring 0..1 (w/2 cells), then
// rings grow until the nearest segment is certain. `arcs` (optional) collects the arc
// positions of the segments within r.
double PathDistance(const SegmentGrid& grid, const std::vector<Vec3>& poly, const Vec3& p, double r,
                    std::vector<double>* arcs, int max_ring = std::numeric_limits<int>::max()) {
  const Eigen::Vector3i c = grid.Cell(p);
  double dmin = std::numeric_limits<double>::infinity();
  if (arcs) arcs->clear();
  auto visit = [&](int s) {
    const double d = SegmentDistance(p, poly[grid.From(s)], poly[s + 1]);
    dmin = std::min(dmin, d);
    if (arcs && d <= r) arcs->push_back(grid.Arc(s));
  };
  for (int ring = 0; ring <= 1; ++ring) grid.Ring(c, ring, visit);
  if (dmin > r) {
    for (int ring = 2; ring <= std::min(grid.MaxRing(), max_ring); ++ring) {
      if (dmin <= (ring - 1) * grid.cell()) break;
      grid.Ring(c, ring, visit);
    }
  }
  return dmin;
}

}  // namespace

std::vector<std::string> MeasureOptions::Validate() const {
  std::vector<std::string> e;
  if (!(width_m > 0 && std::isfinite(width_m))) e.push_back(fmt::format("sensor width must be > 0, got {}", width_m));
  if (!(samples_per_m2 > 0)) e.push_back(fmt::format("samples_per_m2 must be > 0, got {}", samples_per_m2));
  if (min_samples < 1 || max_samples < min_samples) {
    e.push_back(fmt::format("need 1 <= min_samples <= max_samples, got {} and {}", min_samples, max_samples));
  }
  return e;
}

CoverageReport MeasureCoverage(const geometry::TriangleMesh& surface, const std::vector<Vec3>& path,
                               const MeasureOptions& o) {
  const auto problems = o.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "coverage measure options: {}", fmt::join(problems, "; "));
  SWEEP_THROW_UNLESS(!surface.faces.empty(), "coverage measure: surface has no faces");
  SWEEP_THROW_UNLESS(!path.empty(), "coverage measure: path is empty");
  CoverageReport rep;
  std::vector<double> cdf(surface.faces.size() + 1, 0.0);
  for (std::size_t f = 0; f < surface.faces.size(); ++f) {
    const auto& t = surface.faces[f];
    cdf[f + 1] = cdf[f] + 0.5 * (surface.vertices[t[1]] - surface.vertices[t[0]])
                                    .cross(surface.vertices[t[2]] - surface.vertices[t[0]])
                                    .norm();
  }
  rep.area_m2 = cdf.back();
  SWEEP_THROW_UNLESS(rep.area_m2 > 0, "coverage measure: surface has zero area");
  for (std::size_t i = 1; i < path.size(); ++i) rep.length_m += (path[i] - path[i - 1]).norm();
  rep.length_ratio = rep.length_m / (rep.area_m2 / o.width_m);
  rep.samples = static_cast<int>(std::clamp(rep.area_m2 * o.samples_per_m2, static_cast<double>(o.min_samples),
                                            static_cast<double>(o.max_samples)));
  // A one-point path is a degenerate segment.
  std::vector<Vec3> poly = path;
  if (poly.size() == 1) poly.push_back(poly[0]);
  Eigen::AlignedBox3d box;
  for (const auto& v : surface.vertices) box.extend(v);
  for (const auto& p : poly) box.extend(p);
  const double r = 0.5 * o.width_m;
  SegmentGrid grid(poly, box, r, o.lifts);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int covered = 0;
  double passes_sum = 0;
  int multi = 0;
  std::vector<double> arcs;
  for (int i = 0; i < rep.samples; ++i) {
    const double a = U(rng) * rep.area_m2;
    const std::size_t f = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(cdf.begin(), cdf.end(), a) - cdf.begin()) - 1, surface.faces.size() - 1);
    double u = U(rng), v = U(rng);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    const auto& t = surface.faces[f];
    const Vec3 p = surface.vertices[t[0]] + u * (surface.vertices[t[1]] - surface.vertices[t[0]]) +
                   v * (surface.vertices[t[2]] - surface.vertices[t[0]]);
    const double dmin = PathDistance(grid, poly, p, r, &arcs);
    if (dmin <= r) {
      ++covered;
      std::sort(arcs.begin(), arcs.end());
      int passes = 1;
      for (std::size_t k = 1; k < arcs.size(); ++k) {
        if (arcs[k] - arcs[k - 1] > 2 * o.width_m) ++passes;
      }
      passes_sum += passes;
      if (passes >= 2) ++multi;
    } else if (static_cast<int>(rep.uncovered.size()) < o.keep_uncovered) {
      rep.uncovered.push_back(p);
    }
    if (dmin > rep.max_gap_m) {
      rep.max_gap_m = dmin;
      rep.worst_point = p;
    }
  }
  rep.coverage = static_cast<double>(covered) / rep.samples;
  rep.mean_passes = covered > 0 ? passes_sum / covered : 0;
  rep.multi_pass_fraction = covered > 0 ? static_cast<double>(multi) / covered : 0;
  return rep;
}

std::vector<double> PointAreaWeights(const std::vector<Vec3>& points, double* spacing_m) {
  const int n = static_cast<int>(points.size());
  SWEEP_THROW_UNLESS(n >= 3, "point area weights: need at least 3 points, got {}", n);
  Eigen::AlignedBox3d box;
  for (int i = 0; i < n; ++i) {
    SWEEP_THROW_UNLESS(points[i].allFinite(), "point area weights: point {} is not finite", i);
    box.extend(points[i]);
  }
  // Hash grid of point indices; cell size chosen for ~4 points per occupied cell on a surface.
  auto build = [&](double cell, std::unordered_map<std::uint64_t, std::vector<int>>& g) {
    g.clear();
    for (int i = 0; i < n; ++i) g[CellKey(points[i], box.min(), cell)].push_back(i);
  };
  const double diag = std::max(box.diagonal().norm(), 1e-9);
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  double cell = diag / std::sqrt(static_cast<double>(n)) * 2;
  build(cell, grid);
  auto nearest = [&](int i, double cell_size, const auto& g) {
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3i c = CellOf(points[i], box.min(), cell_size);
    for (int ring = 1; ring <= 64; ++ring) {
      ForCells(c, ring, [&](const Eigen::Vector3i& k) {
        auto it = g.find(Key(k));
        if (it == g.end()) return;
        for (int j : it->second) {
          if (j != i) best = std::min(best, (points[j] - points[i]).squaredNorm());
        }
      });
      if (best <= std::pow(ring * cell_size, 2)) break;
    }
    return std::sqrt(best);
  };
  std::vector<double> nn;
  const int step = std::max(1, n / 2000);
  for (int i = 0; i < n; i += step) nn.push_back(nearest(i, cell, grid));
  std::nth_element(nn.begin(), nn.begin() + static_cast<long>(nn.size() / 2), nn.end());
  const double spacing = std::max(nn[nn.size() / 2], 1e-6);
  if (spacing_m) *spacing_m = spacing;
  const double R = 2 * spacing;
  build(R, grid);
  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) {
    int count = 0;
    ForCells(CellOf(points[i], box.min(), R), 1, [&](const Eigen::Vector3i& k) {
      auto it = grid.find(Key(k));
      if (it == grid.end()) return;
      for (int j : it->second) count += (points[j] - points[i]).squaredNorm() <= R * R;
    });
    w[i] = kPi * R * R / std::max(count, 1);
  }
  return w;
}

PointCoverageReport MeasurePointCoverage(const std::vector<Vec3>& points, const std::vector<Vec3>& path,
                                         const MeasureOptions& o) {
  SWEEP_THROW_UNLESS(o.width_m > 0 && std::isfinite(o.width_m), "sensor width must be > 0, got {}", o.width_m);
  SWEEP_THROW_UNLESS(!path.empty(), "coverage measure: path is empty");
  PointCoverageReport rep;
  const std::vector<double> w = PointAreaWeights(points, &rep.spacing_m);
  std::vector<Vec3> poly = path;
  if (poly.size() == 1) poly.push_back(poly[0]);
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  for (const auto& p : poly) box.extend(p);
  const double r = 0.5 * o.width_m;
  SegmentGrid grid(poly, box, r, o.lifts);
  // Points far from the path (a selection the path misses in part) are measured on a coarse
  // grid (cells 16 w): a ring search on the fine one would visit O(distance^3 / w^3) cells.
  SegmentGrid coarse(poly, box, 16 * o.width_m, o.lifts);
  double covered = 0;
  rep.points = static_cast<int>(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    rep.area_m2 += w[i];
    double d = PathDistance(grid, poly, points[i], r, nullptr, 4);
    if (d > 3 * grid.cell()) d = std::min(d, PathDistance(coarse, poly, points[i], r, nullptr));
    if (d <= r + 1e-9) {  // a point of a regular grid often lies exactly w/2 from a lane
      covered += w[i];
    } else {
      ++rep.uncovered_points;
      if (static_cast<int>(rep.uncovered.size()) < o.keep_uncovered) rep.uncovered.push_back(points[i]);
    }
    if (d > rep.max_gap_m) {
      rep.max_gap_m = d;
      rep.worst_point = points[i];
    }
  }
  rep.coverage = covered / rep.area_m2;
  return rep;
}

double PaperCoverage(const std::vector<std::vector<Vec3>>& lanes, const std::vector<std::pair<int, int>>& adjacent,
                     double width_m) {
  SWEEP_THROW_UNLESS(width_m > 0, "sensor width must be > 0, got {}", width_m);
  const double r = 0.5 * width_m;
  double total = 0, covered = 0;
  auto tri = [&](const Vec3& b0, const Vec3& b1, const Vec3& apex) {
    const double area = 0.5 * (b1 - b0).cross(apex - b0).norm();
    const double base = (b1 - b0).norm();
    if (area <= 0 || base <= 0) return;
    const double h = 2 * area / base;
    const double a = std::min(r, h);
    const double b = std::min(r, h - a);
    total += area;
    covered += std::min(area, area * (1 - std::pow(1 - a / h, 2)) + area * std::pow(b / h, 2));
  };
  for (const auto& [ia, ib] : adjacent) {
    const auto& A = lanes[ia];
    std::vector<Vec3> B = lanes[ib];
    if (A.size() < 2 || B.size() < 2) continue;
    if ((B.front() - A.front()).norm() > (B.back() - A.front()).norm()) std::reverse(B.begin(), B.end());
    std::size_t i = 0, j = 0;
    while (i + 1 < A.size() || j + 1 < B.size()) {
      const bool advance_a = j + 1 >= B.size() ||
                             (i + 1 < A.size() && (A[i + 1] - B[j]).norm() < (A[i] - B[j + 1]).norm());
      if (advance_a) {
        tri(A[i], A[i + 1], B[j]);
        ++i;
      } else {
        tri(B[j], B[j + 1], A[i]);
        ++j;
      }
    }
  }
  return total > 0 ? covered / total : 1.0;
}

}  // namespace sweep::coverage
