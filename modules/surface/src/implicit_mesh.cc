// Meshing an oriented point set through the zero level set of a signed distance estimate.
//
// The distance of a grid node x to the sampled surface is estimated as the Gaussian-weighted
// mean of its distances to the points' tangent planes, f(x) = sum w_i n_i.(x - p_i) / sum w_i
// (the signed distance of Hoppe et al., "Surface reconstruction from unorganized points",
// SIGGRAPH 1992, in the weighted form of Kolluri's implicit moving least squares, "Provably good
// moving least squares", ACM TALG 2008). Nodes farther than 2.5 grid steps from every point are
// undefined, so the surface ends where the points end. The zero level set is extracted by
// marching tetrahedra on the Kuhn (Freudenthal) split of every cube into six tetrahedra around
// its main diagonal, which neighbouring cubes share face for face, so the result has no crack
// and no edge with more than two faces. Two noisy sheets of one surface (frames that did not
// register exactly) are averaged into one, which a reconstruction through the points cannot do.

#include <algorithm>
#include <iterator>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <vector>

#include "sweep/core/check.h"
#include "sweep/core/graph.h"
#include "sweep/surface/surface.h"
#include "surface_internal.h"

namespace sweep::surface {
namespace {

using geometry::Vec3;
using Cell = std::array<int, 3>;

std::uint64_t Key(int i, int j, int k) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i) & 0x1fffff) << 42) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(j) & 0x1fffff) << 21) |
         static_cast<std::uint64_t>(static_cast<std::uint32_t>(k) & 0x1fffff);
}

/// Splits every vertex whose incident faces form more than one fan (faces joined across edges
/// that contain the vertex) into one vertex per fan, so no two sheets share a vertex.
void SplitNonManifoldVertices(geometry::TriangleMesh& m) {
  const int nv = static_cast<int>(m.vertices.size());
  std::vector<std::vector<int>> vf(nv);
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f)
    for (int k = 0; k < 3; ++k) vf[m.faces[f][k]].push_back(f);
  for (int v = 0; v < nv; ++v) {
    const auto& fs = vf[v];
    if (fs.size() < 2) continue;
    // Union-find over the faces around v: two faces are joined when they share an edge (v, w).
    graph::UnionFind fans(fs.size());
    for (std::size_t a = 0; a < fs.size(); ++a)
      for (std::size_t b = a + 1; b < fs.size(); ++b) {
        int shared = 0;
        for (int ka = 0; ka < 3; ++ka)
          for (int kb = 0; kb < 3; ++kb) shared += m.faces[fs[a]][ka] == m.faces[fs[b]][kb];
        if (shared >= 2) fans.Unite(static_cast<int>(a), static_cast<int>(b));
      }
    std::unordered_map<int, int> fan_vertex;  // fan root -> vertex index
    for (std::size_t a = 0; a < fs.size(); ++a) {
      const int root = fans.Find(static_cast<int>(a));
      auto it = fan_vertex.find(root);
      if (it == fan_vertex.end()) {
        const int id = fan_vertex.empty() ? v : static_cast<int>(m.vertices.size());
        if (id != v) m.vertices.push_back(m.vertices[v]);
        it = fan_vertex.emplace(root, id).first;
      }
      for (auto& c : m.faces[fs[a]])
        if (c == v) c = it->second;
    }
  }
}

/// Collapses edges shorter than `min_edge` (marching tetrahedra put several vertices within a
/// few per cent of a grid step of one node: slivers whose flattening degenerates). An edge is
/// collapsed only when the topology stays that of a manifold (the link condition: the two ends
/// share no neighbour but the opposite corners of the edge's faces; two boundary vertices only
/// along a boundary edge; no closed tetrahedron) and no face turns over; an end on the boundary
/// keeps its place (an edge along the boundary collapses to its midpoint). Unused
/// vertices and collapsed faces are removed.
void CollapseShortEdges(geometry::TriangleMesh& m, double min_edge) {
  const int nv = static_cast<int>(m.vertices.size());
  std::vector<std::vector<int>> vf(nv);
  std::vector<char> face_alive(m.faces.size(), 1), vertex_alive(nv, 1);
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f)
    for (int k = 0; k < 3; ++k) vf[m.faces[f][k]].push_back(f);
  auto has = [&](int f, int v) { return m.faces[f][0] == v || m.faces[f][1] == v || m.faces[f][2] == v; };
  auto compact = [&](int v) {  // drop dead faces from v's list
    auto& l = vf[v];
    l.erase(std::remove_if(l.begin(), l.end(), [&](int f) { return !face_alive[f]; }), l.end());
  };
  auto neighbours = [&](int v) {
    std::vector<int> out;
    for (int f : vf[v])
      for (int c : m.faces[f])
        if (c != v) out.push_back(c);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  };
  auto faces_with = [&](int a, int b) {
    int n = 0;
    for (int f : vf[a]) n += has(f, b);
    return n;
  };
  auto on_boundary = [&](int v) {
    for (int w : neighbours(v))
      if (faces_with(v, w) == 1) return true;
    return false;
  };
  for (int pass = 0; pass < 3; ++pass) {
    // The edges of the faces left, each pass (a collapse makes new ones).
    std::vector<std::pair<int, int>> edges;
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      if (!face_alive[f]) continue;
      const auto& fc = m.faces[f];
      for (int k = 0; k < 3; ++k)
        edges.push_back(std::minmax(fc[k], fc[(k + 1) % 3]));
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (auto [a, b] : edges) {
      if (!vertex_alive[a] || !vertex_alive[b]) continue;
      if ((m.vertices[a] - m.vertices[b]).norm() >= min_edge) continue;
      compact(a);
      compact(b);
      std::vector<int> shared_faces, opposite;
      for (int f : vf[a])
        if (has(f, b)) {
          shared_faces.push_back(f);
          for (int c : m.faces[f])
            if (c != a && c != b) opposite.push_back(c);
        }
      if (shared_faces.empty()) continue;
      const bool boundary_edge = shared_faces.size() == 1;
      const bool ba = on_boundary(a), bb = on_boundary(b);
      if (ba && bb && !boundary_edge) continue;
      const auto na = neighbours(a), nb = neighbours(b);
      if (!boundary_edge && na.size() == 3 && nb.size() == 3) continue;  // a closed tetrahedron: no pillow
      std::vector<int> common;
      std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
      std::sort(opposite.begin(), opposite.end());
      if (common != opposite) continue;
      const Vec3 target = ba == bb ? Vec3(0.5 * (m.vertices[a] + m.vertices[b])) : ba ? m.vertices[a] : m.vertices[b];
      bool flips = false;
      for (int v : {a, b}) {
        for (int f : vf[v]) {
          if (has(f, a) && has(f, b)) continue;
          std::array<Vec3, 3> before, after;
          for (int k = 0; k < 3; ++k) {
            before[k] = m.vertices[m.faces[f][k]];
            after[k] = m.faces[f][k] == v ? target : before[k];
          }
          const Vec3 n0 = (before[1] - before[0]).cross(before[2] - before[0]);
          const Vec3 n1 = (after[1] - after[0]).cross(after[2] - after[0]);
          if (n0.dot(n1) <= 0) flips = true;
        }
      }
      if (flips) continue;
      for (int f : shared_faces) face_alive[f] = 0;
      for (int f : vf[b]) {
        if (!face_alive[f]) continue;
        for (auto& c : m.faces[f])
          if (c == b) c = a;
        vf[a].push_back(f);
      }
      vf[b].clear();
      vertex_alive[b] = 0;
      m.vertices[a] = target;
    }
  }
  std::vector<int> remap(nv, -1);
  geometry::TriangleMesh out;
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    if (!face_alive[f]) continue;
    std::array<int, 3> g{};
    for (int k = 0; k < 3; ++k) {
      int& r = remap[m.faces[f][k]];
      if (r < 0) {
        r = static_cast<int>(out.vertices.size());
        out.vertices.push_back(m.vertices[m.faces[f][k]]);
      }
      g[k] = r;
    }
    out.faces.push_back(g);
  }
  m = std::move(out);
}

/// Marching tetrahedra leave slivers and vertices crowded near the grid nodes, whose faces'
/// normals scatter (a feature-edge split then makes speckle of a smooth surface). A few rounds
/// of umbrella smoothing (each vertex to the mean of its neighbours; boundary vertices along
/// the boundary only), each vertex then projected back onto the level set along the local
/// normal (one Newton step, taken only where the normals around agree and the step is at most
/// `step_limit`), give even faces on the same surface.
template <typename Estimate>
void SmoothOnLevelSet(geometry::TriangleMesh& m, const Estimate& estimate, double step_limit, int rounds = 4) {
  const int nv = static_cast<int>(m.vertices.size());
  std::unordered_map<std::uint64_t, int> edge_count;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) ++edge_count[EdgeKey(f[k], f[(k + 1) % 3])];
  std::vector<std::vector<int>> nbr(nv), boundary_nbr(nv);
  for (const auto& [k, count] : edge_count) {
    const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
    nbr[a].push_back(b);
    nbr[b].push_back(a);
    if (count == 1) {
      boundary_nbr[a].push_back(b);
      boundary_nbr[b].push_back(a);
    }
  }
  std::vector<Vec3> next(nv);
  for (int round = 0; round < rounds; ++round) {
    for (int v = 0; v < nv; ++v) {
      const auto& use = boundary_nbr[v].empty() ? nbr[v] : boundary_nbr[v];
      if (use.empty()) {
        next[v] = m.vertices[v];
        continue;
      }
      Vec3 mean = Vec3::Zero();
      for (int w : use) mean += m.vertices[w];
      next[v] = 0.5 * m.vertices[v] + 0.5 * mean / static_cast<double>(use.size());
      double value = 0;
      Vec3 normal;
      // Only where the normals around agree (their weighted mean is long) and the step is short:
      // where opposite normals mix (both sides of a thin part) the step would throw it away.
      if (estimate(next[v], &value, &normal) && normal.norm() > 0.5 &&
          std::abs(value) / normal.norm() <= step_limit) {
        next[v] -= value * normal / normal.squaredNorm();
      } else {
        next[v] = m.vertices[v];  // outside the defined band: where it was
      }
    }
    m.vertices.swap(next);
  }
}

}  // namespace

std::vector<geometry::TriangleMesh> MeshOrientedPoints(const geometry::PointCloud& cloud, double h,
                                                       const std::vector<double>& trims) {
  const auto& P = cloud.points;
  SWEEP_THROW_UNLESS(cloud.normals.size() == P.size(), "implicit meshing needs one normal per point ({} of {})",
                     cloud.normals.size(), P.size());
  SWEEP_THROW_UNLESS(h > 0 && std::isfinite(h), "implicit meshing: grid step must be > 0, got {}", h);
  for (const double trim : trims)
    SWEEP_THROW_UNLESS(trim >= 0 && trim <= 3, "implicit meshing: trim must be in [0, 3] grid steps, got {}", trim);
  geometry::TriangleMesh mesh;
  // Points that take part: finite, with a finite non-zero normal.
  std::vector<Vec3> N(P.size(), Vec3::Zero());
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double len = cloud.normals[i].norm();
    if (!(len > 0) || !std::isfinite(len) || !P[i].allFinite()) continue;
    N[i] = cloud.normals[i] / len;
    lo = lo.cwiseMin(P[i]);
    hi = hi.cwiseMax(P[i]);
  }
  if (!lo.allFinite()) return std::vector<geometry::TriangleMesh>(trims.size());  // no usable point
  // Grid cells are keyed by 21 bits per axis: the cloud must span fewer than 2^20 steps.
  const double span = (hi - lo).maxCoeff() / h;
  SWEEP_THROW_UNLESS(span < 1048576.0, "implicit meshing: the points span {:.3g} grid steps of {:.3g} m; at most 2^20",
                     span, h);
  const double support = 3.0 * h, defined = 2.5 * h, sigma2 = h * h;
  lo -= Vec3::Constant(4 * h);
  auto cell_of = [&](const Vec3& p, double s) {
    const Vec3 q = (p - lo) / s;
    return Cell{static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                static_cast<int>(std::floor(q.z()))};
  };
  // Points bucketed in cells of the support radius.
  std::unordered_map<std::uint64_t, std::vector<int>> buckets;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (N[i].isZero()) continue;
    const Cell c = cell_of(P[i], support);
    buckets[Key(c[0], c[1], c[2])].push_back(static_cast<int>(i));
  }
  // Nodes near the points, and the distance estimate at each (NaN: undefined).
  std::unordered_map<std::uint64_t, int> node_index;
  std::vector<Cell> nodes;
  std::unordered_map<std::uint64_t, Cell> occupied;  // grid cells that hold a point
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (N[i].isZero()) continue;
    const Cell c = cell_of(P[i], h);
    occupied.emplace(Key(c[0], c[1], c[2]), c);
  }
  for (const auto& [key, c] : occupied) {
    for (int dx = -2; dx <= 3; ++dx)
      for (int dy = -2; dy <= 3; ++dy)
        for (int dz = -2; dz <= 3; ++dz) {
          const Cell n{c[0] + dx, c[1] + dy, c[2] + dz};
          if (node_index.emplace(Key(n[0], n[1], n[2]), static_cast<int>(nodes.size())).second) nodes.push_back(n);
        }
  }
  auto node_pos = [&](const Cell& n) { return Vec3(lo + h * Vec3(n[0], n[1], n[2])); };
  // The distance estimate at x, and the weighted mean normal there (the direction of its
  // gradient, up to the weights' own variation); false when x is farther than `defined` from
  // every point.
  // Calls visit(i) for the points in the buckets around x (all within `support` of x among
  // them) until it returns false.
  auto visit_near = [&](const Vec3& x, const auto& visit) {
    const Cell c = cell_of(x, support);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = buckets.find(Key(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == buckets.end()) continue;
          for (int i : it->second)
            if (!visit(i)) return;
        }
  };
  auto estimate = [&](const Vec3& x, double* value, Vec3* normal) {
    double sw = 0, swd = 0, nearest2 = 1e300;
    Vec3 swn = Vec3::Zero();
    visit_near(x, [&](int i) {
      const Vec3 d = x - P[i];
      const double d2 = d.squaredNorm();
      nearest2 = std::min(nearest2, d2);
      if (d2 <= support * support) {
        const double w = std::exp(-d2 / sigma2);
        sw += w;
        swd += w * N[i].dot(d);
        swn += w * N[i];
      }
      return true;
    });
    if (!(nearest2 <= defined * defined && sw > 0)) return false;
    *value = swd / sw;
    if (normal) *normal = swn / sw;
    return true;
  };
  std::vector<double> f(nodes.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    double value = 0;
    if (estimate(node_pos(nodes[a]), &value, nullptr)) f[a] = value;
  }
  // Marching tetrahedra. Corner c of a cube is the bit pattern (x, y, z); the six tetrahedra are
  // 0 - e_a - e_a + e_b - 7 for every order (a, b) of two axes.
  static constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                      {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  std::unordered_map<std::uint64_t, int> edge_vertex;  // (node a, node b) -> mesh vertex
  auto vertex_on = [&](int a, int b) {
    const std::uint64_t k = EdgeKey(a, b);
    const auto it = edge_vertex.find(k);
    if (it != edge_vertex.end()) return it->second;
    // Zero crossing, kept off the nodes so that no face degenerates to a point.
    const double t = std::clamp(f[a] / (f[a] - f[b]), 0.02, 0.98);
    mesh.vertices.push_back(node_pos(nodes[a]) + t * (node_pos(nodes[b]) - node_pos(nodes[a])));
    return edge_vertex[k] = static_cast<int>(mesh.vertices.size()) - 1;
  };
  auto add_face = [&](int u, int v, int w, const Vec3& outward) {
    const Vec3& A = mesh.vertices[u];
    if ((mesh.vertices[v] - A).cross(mesh.vertices[w] - A).dot(outward) < 0) std::swap(v, w);
    mesh.faces.push_back({u, v, w});
  };
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    const Cell& base = nodes[a];
    std::array<int, 8> corner{};
    bool complete = true;
    for (int c = 0; c < 8 && complete; ++c) {
      const auto it = node_index.find(Key(base[0] + (c & 1), base[1] + ((c >> 1) & 1), base[2] + ((c >> 2) & 1)));
      complete = it != node_index.end() && !std::isnan(f[it->second]);
      if (complete) corner[c] = it->second;
    }
    if (!complete) continue;
    for (const auto& tet : kTets) {
      std::array<int, 4> in{}, out{};  // node ids inside (f < 0) and outside
      int ni = 0, no = 0;
      for (int c : tet) {
        const int id = corner[c];
        if (f[id] < 0) in[ni++] = id;
        else out[no++] = id;
      }
      if (ni == 0 || no == 0) continue;
      Vec3 c_in = Vec3::Zero(), c_out = Vec3::Zero();
      for (int k = 0; k < ni; ++k) c_in += node_pos(nodes[in[k]]) / ni;
      for (int k = 0; k < no; ++k) c_out += node_pos(nodes[out[k]]) / no;
      const Vec3 outward = c_out - c_in;
      if (ni == 1 || no == 1) {
        const int lone = ni == 1 ? in[0] : out[0];
        const auto& others = ni == 1 ? out : in;
        add_face(vertex_on(lone, others[0]), vertex_on(lone, others[1]), vertex_on(lone, others[2]), outward);
      } else {  // two and two: the quad (i0 o0) (i0 o1) (i1 o1) (i1 o0)
        const int q0 = vertex_on(in[0], out[0]), q1 = vertex_on(in[0], out[1]), q2 = vertex_on(in[1], out[1]),
                  q3 = vertex_on(in[1], out[0]);
        add_face(q0, q1, q2, outward);
        add_face(q0, q2, q3, outward);
      }
    }
  }
  // The level set also runs on where the band of defined nodes does (up to 2.5 h beyond the
  // points' edge, and round gaps): faces farther than trim x h from every point are cut off.
  // One extraction serves every trim.
  std::vector<geometry::TriangleMesh> out;
  for (const double trim : trims) {
    geometry::TriangleMesh m = mesh;
    if (trim > 0) {
      std::vector<std::array<int, 3>> kept;
      for (const auto& fc : m.faces) {
        const Vec3 x = (m.vertices[fc[0]] + m.vertices[fc[1]] + m.vertices[fc[2]]) / 3.0;
        bool near = false;
        visit_near(x, [&](int i) {
          near = (x - P[i]).squaredNorm() <= trim * trim * h * h;
          return !near;
        });
        if (near) kept.push_back(fc);
      }
      m.faces.swap(kept);
    }
    SplitNonManifoldVertices(m);
    CollapseShortEdges(m, 0.3 * h);
    SmoothOnLevelSet(
        m, [&](const Vec3& x, double* value, Vec3* normal) { return estimate(x, value, normal); }, h);
    out.push_back(std::move(m));
  }
  return out;
}

geometry::TriangleMesh MeshOrientedPoints(const geometry::PointCloud& cloud, double h, double trim) {
  return MeshOrientedPoints(cloud, h, std::vector<double>{trim}).front();
}

}  // namespace sweep::surface
