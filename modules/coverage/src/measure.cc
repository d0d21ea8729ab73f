// The coverage measures: area-uniform samples on the true surface, and the paper's.

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "sweep/core/check.h"
#include "sweep/coverage/coverage.h"

namespace sweep::coverage {
namespace {

double SegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Uniform grid of path segments (CSR layout).
class SegmentGrid {
 public:
  SegmentGrid(const std::vector<Vec3>& path, const Eigen::AlignedBox3d& box, double cell) : path_(path) {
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
      sb.extend(path_[s]);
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
  double Arc(int s) const { return arc_[s]; }

 private:
  const std::vector<Vec3>& path_;
  double cell_ = 1;
  Eigen::Vector3i n_;
  Vec3 min_;
  std::vector<int> start_, items_;
  std::vector<double> arc_;
};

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
  SegmentGrid grid(poly, box, r);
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
    const Eigen::Vector3i c = grid.Cell(p);
    double dmin = std::numeric_limits<double>::infinity();
    arcs.clear();
    auto visit = [&](int s) {
      const double d = SegmentDistance(p, poly[s], poly[s + 1]);
      dmin = std::min(dmin, d);
      if (d <= r) arcs.push_back(grid.Arc(s));
    };
    for (int ring = 0; ring <= 1; ++ring) grid.Ring(c, ring, visit);
    if (dmin <= r) {
      ++covered;
      std::sort(arcs.begin(), arcs.end());
      int passes = 1;
      for (std::size_t k = 1; k < arcs.size(); ++k) {
        if (arcs[k] - arcs[k - 1] > 2 * o.width_m) ++passes;
      }
      passes_sum += passes;
      if (passes >= 2) ++multi;
    } else {
      for (int ring = 2; ring <= grid.MaxRing(); ++ring) {
        if (dmin <= (ring - 1) * grid.cell()) break;
        grid.Ring(c, ring, visit);
      }
      if (static_cast<int>(rep.uncovered.size()) < o.keep_uncovered) rep.uncovered.push_back(p);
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
