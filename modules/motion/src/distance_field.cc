#include "sweep/motion/distance_field.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "sweep/core/check.h"

namespace sweep::motion {

using geometry::Vec3;

std::vector<std::string> DistanceFieldConfig::Validate() const {
  std::vector<std::string> p;
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) p.push_back(fmt::format("voxel_m must be > 0, got {}", voxel_m));
  if (!(max_distance_m > 0) || !std::isfinite(max_distance_m))
    p.push_back(fmt::format("max_distance_m must be > 0, got {}", max_distance_m));
  if (max_nodes < 1000) p.push_back(fmt::format("max_nodes must be >= 1000, got {}", max_nodes));
  return p;
}

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Felzenszwalb & Huttenlocher's 1D squared distance transform of f (length n) into d, with
// scratch v (n ints) and z (n + 1 floats).
void Edt1d(const float* f, float* d, long n, long* v, float* z) {
  long k = 0;
  long first = -1;
  for (long q = 0; q < n; ++q)
    if (f[q] < kInf) {
      first = q;
      break;
    }
  if (first < 0) {
    for (long q = 0; q < n; ++q) d[q] = kInf;
    return;
  }
  v[0] = first;
  z[0] = -kInf;
  z[1] = kInf;
  for (long q = first + 1; q < n; ++q) {
    if (!(f[q] < kInf)) continue;
    float s;
    for (;;) {
      const long p = v[k];
      s = ((f[q] + static_cast<float>(q * q)) - (f[p] + static_cast<float>(p * p))) /
          (2.0f * static_cast<float>(q - p));
      if (s <= z[k] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  k = 0;
  for (long q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

DistanceField DistanceField::FromPoints(const std::vector<Vec3>& points,
                                        const DistanceFieldConfig& config) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad distance field config: {}", fmt::join(problems, "; "));
  DistanceField f;
  f.max_d_ = config.max_distance_m;
  f.points_.reserve(points.size());
  for (const Vec3& p : points) {
    if (p.allFinite()) f.points_.push_back(p);
    else ++f.invalid_;
  }
  if (f.points_.empty()) return f;

  Vec3 lo = f.points_[0], hi = f.points_[0];
  for (const Vec3& p : f.points_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double pad = config.max_distance_m;
  f.origin_ = lo - Vec3::Constant(pad);
  const Vec3 ext = hi - lo + Vec3::Constant(2 * pad);
  double h = config.voxel_m;
  for (;;) {
    f.nx_ = static_cast<long>(std::ceil(ext.x() / h)) + 1;
    f.ny_ = static_cast<long>(std::ceil(ext.y() / h)) + 1;
    f.nz_ = static_cast<long>(std::ceil(ext.z() / h)) + 1;
    const double nodes = static_cast<double>(f.nx_) * static_cast<double>(f.ny_) * static_cast<double>(f.nz_);
    if (nodes <= static_cast<double>(config.max_nodes)) break;
    h *= std::max(1.01, std::cbrt(nodes / static_cast<double>(config.max_nodes)));
  }
  f.h_ = h;
  const long nx = f.nx_, ny = f.ny_, nz = f.nz_;
  const std::size_t n_nodes = static_cast<std::size_t>(nx * ny * nz);
  auto index = [&](long x, long y, long z) { return static_cast<std::size_t>((z * ny + y) * nx + x); };

  // 1. Each point to its nearest node (the seeds of the transform), sorted by node so that the
  //    splatting below walks memory in order.
  std::vector<float> sq(n_nodes, kInf);  // squared EDT in node units (seeds: 0)
  std::vector<std::pair<std::size_t, int>> binned;
  binned.reserve(f.points_.size());
  for (std::size_t i = 0; i < f.points_.size(); ++i) {
    const Vec3 u = (f.points_[i] - f.origin_) / h;
    const std::size_t node = index(std::lround(u.x()), std::lround(u.y()), std::lround(u.z()));
    sq[node] = 0;
    binned.emplace_back(node, static_cast<int>(i));
  }
  std::sort(binned.begin(), binned.end());

  // 2. Squared Euclidean distance transform of the seed nodes, one axis at a time.
  {
    const long nmax = std::max({nx, ny, nz});
    std::vector<float> line(static_cast<std::size_t>(nmax)), out(static_cast<std::size_t>(nmax));
    std::vector<float> zb(static_cast<std::size_t>(nmax + 1));
    std::vector<long> vb(static_cast<std::size_t>(nmax));
    for (long z = 0; z < nz; ++z)
      for (long y = 0; y < ny; ++y) {
        float* row = &sq[index(0, y, z)];
        Edt1d(row, out.data(), nx, vb.data(), zb.data());
        std::copy(out.begin(), out.begin() + nx, row);
      }
    for (long z = 0; z < nz; ++z)
      for (long x = 0; x < nx; ++x) {
        for (long y = 0; y < ny; ++y) line[static_cast<std::size_t>(y)] = sq[index(x, y, z)];
        Edt1d(line.data(), out.data(), ny, vb.data(), zb.data());
        for (long y = 0; y < ny; ++y) sq[index(x, y, z)] = out[static_cast<std::size_t>(y)];
      }
    for (long y = 0; y < ny; ++y)
      for (long x = 0; x < nx; ++x) {
        for (long z = 0; z < nz; ++z) line[static_cast<std::size_t>(z)] = sq[index(x, y, z)];
        Edt1d(line.data(), out.data(), nz, vb.data(), zb.data());
        for (long z = 0; z < nz; ++z) sq[index(x, y, z)] = out[static_cast<std::size_t>(z)];
      }
  }

  // 3. Exact distances near the scene: every point is splatted into the nodes within two
  //    of its own. A node whose splatted distance is at most 2.5 h has it exact (a nearer point
  //    would lie in the splat box); elsewhere the value is a lower bound: at least 2.5 h, and the
  //    transform's distance to the nearest seed node less half a node diagonal.
  std::vector<float> exact(n_nodes, kInf);
  for (const auto& [node, point] : binned) {
    const Vec3& p = f.points_[static_cast<std::size_t>(point)];
    const long z0 = static_cast<long>(node / static_cast<std::size_t>(nx * ny));
    const long rem = static_cast<long>(node % static_cast<std::size_t>(nx * ny));
    const long y0 = rem / nx, x0 = rem % nx;
    for (long z = std::max(0L, z0 - 2); z <= std::min(nz - 1, z0 + 2); ++z)
      for (long y = std::max(0L, y0 - 2); y <= std::min(ny - 1, y0 + 2); ++y)
        for (long x = std::max(0L, x0 - 2); x <= std::min(nx - 1, x0 + 2); ++x) {
          const Vec3 c = f.origin_ + h * Vec3(static_cast<double>(x), static_cast<double>(y), static_cast<double>(z));
          const float d = static_cast<float>((c - p).norm());
          float& e = exact[index(x, y, z)];
          if (d < e) e = d;
        }
  }
  const float band = static_cast<float>(2.5 * h);
  const float half_diag = static_cast<float>(0.5 * std::sqrt(3.0) * h);
  const float cap = static_cast<float>(config.max_distance_m);
  f.values_.resize(n_nodes);
  for (std::size_t i = 0; i < n_nodes; ++i) {
    float v;
    if (exact[i] <= band) {
      v = exact[i];
    } else {
      v = std::max(band, std::sqrt(sq[i]) * static_cast<float>(h) - half_diag);
      v = std::min(v, exact[i]);
    }
    f.values_[i] = std::min(v, cap);
  }
  return f;
}

double DistanceField::Distance(const Vec3& p) const { return Distance(p, nullptr); }

double DistanceField::Distance(const Vec3& p, Vec3* gradient) const {
  if (gradient) gradient->setZero();
  if (values_.empty()) return max_d_;
  const Vec3 u = (p - origin_) / h_;
  if (!(u.x() >= 0 && u.y() >= 0 && u.z() >= 0 && u.x() <= static_cast<double>(nx_ - 1) &&
        u.y() <= static_cast<double>(ny_ - 1) && u.z() <= static_cast<double>(nz_ - 1)))
    return max_d_;
  const long x = std::min(static_cast<long>(u.x()), nx_ - 2);
  const long y = std::min(static_cast<long>(u.y()), ny_ - 2);
  const long z = std::min(static_cast<long>(u.z()), nz_ - 2);
  const double fx = u.x() - static_cast<double>(x), fy = u.y() - static_cast<double>(y),
               fz = u.z() - static_cast<double>(z);
  const double c000 = At(x, y, z), c100 = At(x + 1, y, z), c010 = At(x, y + 1, z),
               c110 = At(x + 1, y + 1, z), c001 = At(x, y, z + 1), c101 = At(x + 1, y, z + 1),
               c011 = At(x, y + 1, z + 1), c111 = At(x + 1, y + 1, z + 1);
  const double c00 = c000 + fx * (c100 - c000), c10 = c010 + fx * (c110 - c010);
  const double c01 = c001 + fx * (c101 - c001), c11 = c011 + fx * (c111 - c011);
  const double c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  if (gradient) {
    const double dx0 = (1 - fy) * (c100 - c000) + fy * (c110 - c010);
    const double dx1 = (1 - fy) * (c101 - c001) + fy * (c111 - c011);
    const double dy0 = c10 - c00, dy1 = c11 - c01;
    *gradient = Vec3((1 - fz) * dx0 + fz * dx1, (1 - fz) * dy0 + fz * dy1, c1 - c0) / h_;
  }
  return c0 + fz * (c1 - c0);
}

int DistanceField::NearestPoint(const Vec3& p) const {
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const double d = (points_[i] - p).squaredNorm();
    if (d < bd) {
      bd = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace sweep::motion
