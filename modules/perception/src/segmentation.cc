#include "sweep/perception/segmentation.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "grid.h"
#include "sweep/core/check.h"
#include "sweep/core/graph.h"
#include "sweep/core/log.h"
#include "sweep/perception/filters.h"

namespace sweep::perception {
using geometry::PointCloud;
using geometry::Vec3;
using internal::PointGrid;

namespace {

// Least-squares plane through points (smallest eigenvector of the covariance).
bool FitPlane(const std::vector<Vec3>& pts, const std::vector<int>& idx, Vec3* n, double* offset) {
  if (idx.size() < 3) return false;
  Vec3 c = Vec3::Zero();
  for (int i : idx) c += pts[i];
  c /= static_cast<double>(idx.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    const Vec3 d = pts[i] - c;
    S += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  *n = es.eigenvectors().col(0).normalized();
  *offset = -n->dot(c);
  return true;
}

}  // namespace

std::vector<int> EuclideanClusters(const std::vector<Vec3>& points, const std::vector<int>& indices,
                                   double tolerance_m, int min_size, int* num_clusters) {
  SWEEP_THROW_UNLESS(std::isfinite(tolerance_m) && tolerance_m > 0, "cluster tolerance must be > 0, got {}",
                     tolerance_m);
  const std::size_t n = indices.size();
  std::vector<int> labels(n, -1);
  if (num_clusters) *num_clusters = 0;
  if (n == 0) return labels;
  // Cells of edge tolerance / sqrt(3): any two points of one cell are within the tolerance, so a
  // cell is one set at once, and two cells need one close pair (cells up to 2 apart per axis),
  // looked for only while they are still apart.
  const double cell = tolerance_m / std::sqrt(3.0) * (1 - 1e-12);
  const PointGrid grid(points, &indices, cell);
  const double t2 = tolerance_m * tolerance_m;
  graph::UnionFind uf(n);
  const int cells = static_cast<int>(grid.num_cells());
  for (int c = 0; c < cells; ++c) {
    const int cb = grid.start[c], ce = grid.start[c + 1];
    for (int a = cb + 1; a < ce; ++a) uf.Unite(grid.items[cb], grid.items[a]);
  }
  for (int c = 0; c < cells; ++c) {
    const internal::CellCoord& k = grid.coords[c];
    const int cb = grid.start[c], ce = grid.start[c + 1];
    // Each unordered pair of cells once: from the one whose offset to the other is
    // lexicographically positive (62 of the 124 neighbours).
    for (int dz = 0; dz <= 2; ++dz)
      for (int dy = dz == 0 ? 0 : -2; dy <= 2; ++dy)
        for (int dx = dz == 0 && dy == 0 ? 1 : -2; dx <= 2; ++dx) {
          const int cn = grid.index.Find(internal::CellKey(k.x + dx, k.y + dy, k.z + dz));
          if (cn < 0) continue;
          if (uf.Find(grid.items[cb]) == uf.Find(grid.items[grid.start[cn]])) continue;
          const int nbg = grid.start[cn], ne = grid.start[cn + 1];
          bool joined = false;
          for (int a = cb; a < ce && !joined; ++a) {
            const Vec3& p = points[indices[grid.items[a]]];
            for (int b = nbg; b < ne; ++b) {
              if ((points[indices[grid.items[b]]] - p).squaredNorm() <= t2) {
                uf.Unite(grid.items[a], grid.items[b]);
                joined = true;
                break;
              }
            }
          }
        }
  }
  // Components by decreasing size, ties by first position.
  std::vector<int> root_first(n, -1);
  std::vector<int> roots;
  for (std::size_t i = 0; i < n; ++i) {
    const int r = uf.Find(static_cast<int>(i));
    if (root_first[r] < 0) {
      root_first[r] = static_cast<int>(i);
      roots.push_back(r);
    }
  }
  std::stable_sort(roots.begin(), roots.end(), [&](int a, int b) { return uf.Size(a) > uf.Size(b); });
  std::vector<int> label_of_root(n, -1);
  int k = 0;
  for (int r : roots) {
    if (uf.Size(r) < min_size) break;
    label_of_root[r] = k++;
  }
  for (std::size_t i = 0; i < n; ++i) labels[i] = label_of_root[uf.Find(static_cast<int>(i))];
  if (num_clusters) *num_clusters = k;
  return labels;
}

geometry::Rgb SegmentColor(int id) {
  const double h = std::fmod(0.13 + 0.6180339887498949 * id, 1.0) * 6.0, s = 0.7, v = 0.95;
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  return {static_cast<std::uint8_t>(std::lround(r * 255)), static_cast<std::uint8_t>(std::lround(g * 255)),
          static_cast<std::uint8_t>(std::lround(b * 255))};
}

std::string ToString(SegmentKind kind) { return kind == SegmentKind::kPlane ? "plane" : "object"; }

namespace {

// Plane fringes (config.h, fringe_distance_m): per plane its segments' points in cells (edge
// twice the clustering distance) that remember their segment; an object point within the
// fringe distance of a plane and in or next to one of its cells is over that plane. An object
// at least 90 % over one plane is a piece of it RANSAC's inlier test missed (noise, a slight
// bend): its points join the plane's segment they are over most. Otherwise the points over a
// plane facing like it (within 45 degrees) leave their object, unassigned, and an object left
// with fewer than min_cluster_size points is unassigned whole.
void RemovePlaneFringes(const std::vector<Vec3>& P, const std::vector<Vec3>& N, const std::vector<Plane>& planes,
                        const std::vector<int>& segment_plane, const PerceptionConfig& config, int first_object,
                        std::vector<std::vector<int>>* segment_points, Segmentation* out) {
  if (!(config.fringe_distance_m > 0) || planes.empty()) return;
  const double cell = 2 * config.cluster_tolerance_m, inv = 1 / cell;
  const double cos_facing = std::cos(45 * M_PI / 180);
  std::vector<internal::HashIndex> owner;  // per plane: cell -> segment
  owner.reserve(planes.size());
  for (std::size_t k = 0; k < planes.size(); ++k) {
    owner.emplace_back(1024);
    for (int s = 0; s < first_object; ++s) {
      if (segment_plane[s] != planes[k].id) continue;
      for (int i : (*segment_points)[s]) {
        const internal::CellCoord c = internal::CellOf(P[i], inv);
        owner[k].FindOrInsert(internal::CellKey(c.x, c.y, c.z), s);
      }
    }
  }
  auto segment_under = [&](std::size_t k, const Vec3& p) {  // -1: not over plane k
    const internal::CellCoord c = internal::CellOf(p, inv);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int s = owner[k].Find(internal::CellKey(c.x + dx, c.y + dy, c.z + dz));
          if (s >= 0) return s;
        }
    return -1;
  };
  for (std::size_t s = static_cast<std::size_t>(first_object); s < segment_points->size(); ++s) {
    std::vector<int>& pts = (*segment_points)[s];
    std::vector<int> keep;
    keep.reserve(pts.size());
    std::vector<std::map<int, int>> votes(planes.size());  // per plane: segment -> points over it
    for (int i : pts) {
      bool facing = false;
      for (std::size_t k = 0; k < planes.size(); ++k) {
        const Plane& pl = planes[k];
        if (std::abs(pl.normal.dot(P[i]) + pl.offset) > config.fringe_distance_m) continue;
        const int under = segment_under(k, P[i]);
        if (under < 0) continue;
        ++votes[k][under];
        facing |= std::abs(pl.normal.dot(N[i])) >= cos_facing;
      }
      if (!facing) keep.push_back(i);
    }
    int best_seg = -1, best_n = 0;
    for (std::size_t k = 0; k < planes.size(); ++k) {
      int total = 0, top = 0, top_seg = -1;
      for (const auto& [seg, n] : votes[k]) {
        total += n;
        if (n > top) {
          top = n;
          top_seg = seg;
        }
      }
      if (total > best_n) {
        best_n = total;
        best_seg = top_seg;
      }
    }
    if (best_seg >= 0 && best_n >= 0.9 * static_cast<double>(pts.size())) {
      auto& into = (*segment_points)[best_seg];
      into.insert(into.end(), pts.begin(), pts.end());
      std::sort(into.begin(), into.end());
      ++out->merged_objects;
      pts.clear();
    } else if (static_cast<int>(keep.size()) < config.min_cluster_size) {
      out->fringe_points += static_cast<int>(pts.size());
      pts.clear();
    } else {
      out->fringe_points += static_cast<int>(pts.size() - keep.size());
      pts = std::move(keep);
    }
  }
}

}  // namespace

Segmentation SegmentScene(const PointCloud& cloud, const PerceptionConfig& config) {
  config.Validate();
  SWEEP_THROW_UNLESS(cloud.normals.size() == cloud.points.size(),
                     "segmentation needs one normal per point ({} normals for {} points)", cloud.normals.size(),
                     cloud.points.size());
  const std::vector<Vec3>& P = cloud.points;
  const std::vector<Vec3>& N = cloud.normals;
  Segmentation out;
  out.labels.assign(P.size(), -1);
  const double thr = config.plane_distance_m;
  const double cos_max = std::cos(config.plane_normal_deg * M_PI / 180.0);
  const double area_cell = config.downsample_leaf_m > 0 ? config.downsample_leaf_m : config.voxel_size_m;

  std::vector<int> pool(P.size());  // candidates for further planes
  std::iota(pool.begin(), pool.end(), 0);
  std::vector<int> rest;  // points left for object clustering (besides the final pool)
  std::vector<std::vector<int>> segment_points;
  std::vector<int> segment_plane;

  auto is_inlier = [&](int i, const Vec3& n, double d) {
    return std::abs(n.dot(P[i]) + d) <= thr && std::abs(n.dot(N[i])) >= cos_max;
  };

  for (int plane_try = 0; plane_try < config.max_planes; ++plane_try) {
    if (static_cast<int>(pool.size()) < config.min_plane_inliers) break;
    // Hypotheses scored on a fixed random subset (preemptive scoring), the best refined on all.
    std::mt19937_64 rng(config.seed * 1000003ull + static_cast<std::uint64_t>(plane_try));
    const std::size_t m = pool.size();
    const std::size_t sub_n = std::min<std::size_t>(m, 20000);
    std::vector<int> sub(sub_n);
    for (std::size_t k = 0; k < sub_n; ++k) sub[k] = pool[sub_n == m ? k : rng() % m];
    int best_score = -1;
    Vec3 best_n = Vec3::UnitZ();
    double best_d = 0;
    // Every other hypothesis is local: b and c are drawn near a in the pool's order, which keeps
    // the spatial locality of the clouds we get (TSDF blocks, voxel cells, organized scans), so a
    // minor plane still gets good triplets when it holds a small fraction of all points
    // (uniform triplets succeed with probability fraction^3).
    const std::size_t window = std::min<std::size_t>(m, 400);
    for (int it = 0; it < config.ransac_iterations; ++it) {
      const std::size_t ia = rng() % m;
      int a = pool[ia], b, c;
      if (it % 2 == 1 && window > 2) {
        const std::size_t lo = ia >= window / 2 ? std::min(ia - window / 2, m - window) : 0;
        b = pool[lo + rng() % window];
        c = pool[lo + rng() % window];
      } else {
        b = pool[rng() % m];
        c = pool[rng() % m];
      }
      Vec3 n = (P[b] - P[a]).cross(P[c] - P[a]);
      const double len = n.norm();
      if (len < 1e-9) continue;
      n /= len;
      if (std::abs(n.dot(N[a])) < cos_max || std::abs(n.dot(N[b])) < cos_max || std::abs(n.dot(N[c])) < cos_max)
        continue;
      const double d = -n.dot(P[a]);
      int score = 0;
      for (int i : sub) score += is_inlier(i, n, d);
      if (score > best_score) {
        best_score = score;
        best_n = n;
        best_d = d;
      }
    }
    if (best_score < 3) break;
    std::vector<int> inl;
    for (int refine = 0; refine < 2; ++refine) {
      inl.clear();
      for (int i : pool)
        if (is_inlier(i, best_n, best_d)) inl.push_back(i);
      Vec3 n;
      double d;
      if (!FitPlane(P, inl, &n, &d)) break;
      if (n.dot(best_n) < 0) {
        n = -n;
        d = -d;
      }
      best_n = n;
      best_d = d;
    }
    inl.clear();
    for (int i : pool)
      if (is_inlier(i, best_n, best_d)) inl.push_back(i);
    if (static_cast<int>(inl.size()) < config.min_plane_inliers) break;
    // Orient the normal towards the side the points' normals face (free space, the sensor).
    Vec3 nsum = Vec3::Zero();
    for (int i : inl) nsum += N[i];
    if (nsum.dot(best_n) < 0) {
      best_n = -best_n;
      best_d = -best_d;
    }
    // Connected pieces of the plane: each large one is a selectable segment.
    int pieces = 0;
    const std::vector<int> lab = EuclideanClusters(P, inl, config.cluster_tolerance_m, config.min_cluster_size, &pieces);
    const int plane_id = static_cast<int>(out.planes.size());
    std::vector<char> in_plane(P.size(), 0);
    int assigned = 0;
    if (pieces > 0) {
      const int first_segment = static_cast<int>(segment_points.size());
      segment_points.resize(first_segment + pieces);
      segment_plane.resize(first_segment + pieces, plane_id);
      for (std::size_t k = 0; k < inl.size(); ++k) {
        if (lab[k] < 0) continue;
        segment_points[first_segment + lab[k]].push_back(inl[k]);
        in_plane[inl[k]] = 1;
        ++assigned;
      }
    }
    // Points of the plane's small pieces go to the objects; the plane's own are done.
    std::vector<int> next_pool;
    next_pool.reserve(pool.size());
    std::vector<char> is_inl(P.size(), 0);
    for (int i : inl) is_inl[i] = 1;
    for (int i : pool) {
      if (in_plane[i]) continue;
      if (is_inl[i]) rest.push_back(i);
      else next_pool.push_back(i);
    }
    pool.swap(next_pool);
    if (assigned > 0) {
      Plane pl;
      pl.id = plane_id;
      pl.normal = best_n;
      pl.offset = best_d;
      pl.inliers = assigned;
      out.planes.push_back(pl);
    }
  }
  rest.insert(rest.end(), pool.begin(), pool.end());
  std::sort(rest.begin(), rest.end());
  int objects = 0;
  const std::vector<int> lab = EuclideanClusters(P, rest, config.cluster_tolerance_m, config.min_cluster_size, &objects);
  const int first_object = static_cast<int>(segment_points.size());
  segment_points.resize(first_object + objects);
  segment_plane.resize(first_object + objects, -1);
  for (std::size_t k = 0; k < rest.size(); ++k)
    if (lab[k] >= 0) segment_points[first_object + lab[k]].push_back(rest[k]);

  RemovePlaneFringes(P, N, out.planes, segment_plane, config, first_object, &segment_points, &out);
  // Dropped objects leave no gap in the ids.
  for (std::size_t s = segment_points.size(); s-- > static_cast<std::size_t>(first_object);) {
    if (!segment_points[s].empty()) continue;
    segment_points.erase(segment_points.begin() + static_cast<std::ptrdiff_t>(s));
    segment_plane.erase(segment_plane.begin() + static_cast<std::ptrdiff_t>(s));
  }

  for (std::size_t s = 0; s < segment_points.size(); ++s) {
    const std::vector<int>& idx = segment_points[s];
    Segment seg;
    seg.id = static_cast<int>(s);
    seg.plane = segment_plane[s];
    seg.kind = seg.plane >= 0 ? SegmentKind::kPlane : SegmentKind::kObject;
    seg.points = static_cast<int>(idx.size());
    seg.bbox_min = Vec3::Constant(std::numeric_limits<double>::infinity());
    seg.bbox_max = -seg.bbox_min;
    std::vector<Vec3> pts, nrm;
    pts.reserve(idx.size());
    nrm.reserve(idx.size());
    for (int i : idx) {
      seg.centroid += P[i];
      seg.bbox_min = seg.bbox_min.cwiseMin(P[i]);
      seg.bbox_max = seg.bbox_max.cwiseMax(P[i]);
      pts.push_back(P[i]);
      nrm.push_back(N[i]);
      out.labels[i] = seg.id;
    }
    seg.centroid /= static_cast<double>(idx.size());
    seg.color = SegmentColor(seg.id);
    seg.area_m2 = SurfaceAreaEstimate(pts, nrm, area_cell);
    if (seg.points > config.max_cluster_size)
      log::Warn("segment {} has {} points, more than max_cluster_size {}", seg.id, seg.points, config.max_cluster_size);
    out.segments.push_back(seg);
  }
  return out;
}

}  // namespace sweep::perception
