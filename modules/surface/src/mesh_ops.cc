// Mesh clean-up, orientation, topology and cutting into disks.

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <queue>
#include <set>
#include <unordered_map>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/core/graph.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/surface/surface.h"
#include "surface_internal.h"

namespace sweep::surface {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Diagonal(const TriangleMesh& m) {
  Eigen::AlignedBox3d box;
  for (const auto& v : m.vertices) box.extend(v);
  return box.isEmpty() ? 0.0 : box.diagonal().norm();
}

using graph::UnionFind;

double FaceArea(const TriangleMesh& m, const std::array<int, 3>& f) {
  return 0.5 * (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).norm();
}

// Removes unused vertices (keeps normals aligned); returns the count removed.
int CompactVertices(TriangleMesh& m, std::vector<int>* old_of_new = nullptr) {
  std::vector<int> map(m.vertices.size(), -1);
  TriangleMesh out;
  for (auto& f : m.faces) {
    for (int& v : f) {
      if (map[v] < 0) {
        map[v] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(m.vertices[v]);
        if (m.vertex_normals.size() == m.vertices.size()) out.vertex_normals.push_back(m.vertex_normals[v]);
        if (old_of_new) old_of_new->push_back(v);
      }
      v = map[v];
    }
  }
  const int removed = static_cast<int>(m.vertices.size() - out.vertices.size());
  m.vertices = std::move(out.vertices);
  m.vertex_normals = std::move(out.vertex_normals);
  return removed;
}

// Meshes of face subsets of one mesh, each with its own compacted vertices and vertex normals
// recomputed within the subset (one index map reused: O(faces) per subset).
class SubMeshBuilder {
 public:
  explicit SubMeshBuilder(const TriangleMesh& m) : m_(m), map_(m.vertices.size(), -1) {}
  TriangleMesh Build(const std::vector<int>& faces) {
    TriangleMesh out;
    out.faces.reserve(faces.size());
    for (int f : faces) {
      std::array<int, 3> t = m_.faces[f];
      for (int& v : t) {
        if (map_[v] < 0) {
          map_[v] = static_cast<int>(out.vertices.size());
          out.vertices.push_back(m_.vertices[v]);
          touched_.push_back(v);
        }
        v = map_[v];
      }
      out.faces.push_back(t);
    }
    for (int v : touched_) map_[v] = -1;
    touched_.clear();
    out.vertex_normals = geometry::ComputeVertexNormals(out);
    return out;
  }

 private:
  const TriangleMesh& m_;
  std::vector<int> map_, touched_;
};

// The face sets of `uf` (over m's faces) as meshes of their own, largest area first (ties in
// the order their first faces come). Each with its own compacted vertices: a noisy scan makes
// thousands of sets, never a copy of all vertices per set.
std::vector<TriangleMesh> FaceSetsByArea(const TriangleMesh& m, UnionFind& uf) {
  std::unordered_map<int, int> set_of_root;
  std::vector<std::vector<int>> faces;
  std::vector<double> area;
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    const auto [it, fresh] = set_of_root.emplace(uf.Find(f), static_cast<int>(faces.size()));
    if (fresh) {
      faces.emplace_back();
      area.push_back(0);
    }
    faces[it->second].push_back(f);
    area[it->second] += FaceArea(m, m.faces[f]);
  }
  std::vector<int> order(faces.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[a] > area[b]; });
  SubMeshBuilder sub(m);
  std::vector<TriangleMesh> out;
  out.reserve(faces.size());
  for (const int i : order) out.push_back(sub.Build(faces[i]));
  return out;
}

}  // namespace

// ------------------------------------------------------------------------------------------
EdgeFaces::EdgeFaces(const TriangleMesh& m) {
  map.reserve(m.faces.size() * 2);
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    for (int k = 0; k < 3; ++k) map[EdgeKey(m.faces[f][k], m.faces[f][(k + 1) % 3])].push_back(f);
  }
}
const std::vector<int>& EdgeFaces::Of(int a, int b) const {
  static const std::vector<int> kEmpty;
  auto it = map.find(EdgeKey(a, b));
  return it == map.end() ? kEmpty : it->second;
}

std::vector<std::string> CleanOptions::Validate() const {
  std::vector<std::string> e;
  if (!(min_component_area_fraction >= 0 && min_component_area_fraction <= 1)) {
    e.push_back(fmt::format("clean.min_component_area_fraction must be in [0, 1], got {}", min_component_area_fraction));
  }
  if (!(min_altitude_fraction >= 0 && min_altitude_fraction < 0.1)) {
    e.push_back(fmt::format("clean.min_altitude_fraction must be in [0, 0.1), got {}", min_altitude_fraction));
  }
  if (!std::isfinite(merge_tolerance_m)) e.push_back("clean.merge_tolerance_m must be finite");
  return e;
}

TriangleMesh CleanMesh(const TriangleMesh& input, const CleanOptions& options, CleanReport* report) {
  const auto problems = options.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "clean options: {}", fmt::join(problems, "; "));
  geometry::ValidateMesh(input, "mesh");
  CleanReport rep;
  TriangleMesh m = input;
  const double diag = Diagonal(m);
  SWEEP_THROW_UNLESS(diag > 0, "mesh: all {} vertices coincide", m.vertices.size());
  const double tol = options.merge_tolerance_m > 0 ? options.merge_tolerance_m : 1e-6 * diag;

  // 1. Merge vertices within tol (grid hashing, 27 neighbour cells).
  {
    std::unordered_map<std::uint64_t, std::vector<int>> grid;
    auto key = [&](long x, long y, long z) {
      return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) | (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
             static_cast<std::uint64_t>(z & 0x1fffff);
    };
    std::vector<int> rep_of(m.vertices.size());
    std::vector<Vec3> kept;
    std::vector<Vec3> kept_n;
    const bool has_n = m.vertex_normals.size() == m.vertices.size();
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      const Vec3& p = m.vertices[i];
      const long cx = static_cast<long>(std::floor(p.x() / tol));
      const long cy = static_cast<long>(std::floor(p.y() / tol));
      const long cz = static_cast<long>(std::floor(p.z() / tol));
      int found = -1;
      for (long dx = -1; dx <= 1 && found < 0; ++dx) {
        for (long dy = -1; dy <= 1 && found < 0; ++dy) {
          for (long dz = -1; dz <= 1 && found < 0; ++dz) {
            auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (int k : it->second) {
              if ((kept[k] - p).norm() <= tol) {
                found = k;
                break;
              }
            }
          }
        }
      }
      if (found < 0) {
        found = static_cast<int>(kept.size());
        kept.push_back(p);
        if (has_n) kept_n.push_back(m.vertex_normals[i]);
        grid[key(cx, cy, cz)].push_back(found);
      } else {
        ++rep.merged_vertices;
      }
      rep_of[i] = found;
    }
    for (auto& f : m.faces) {
      for (int& v : f) v = rep_of[v];
    }
    m.vertices = std::move(kept);
    m.vertex_normals = std::move(kept_n);
  }

  // 2. Degenerate (repeated index, sliver) and duplicate faces.
  {
    std::vector<std::array<int, 3>> faces;
    std::set<std::array<int, 3>> seen;
    const double min_alt = options.min_altitude_fraction * diag;
    for (const auto& f : m.faces) {
      if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
        ++rep.degenerate_faces;
        continue;
      }
      double longest = 0;
      for (int k = 0; k < 3; ++k) longest = std::max(longest, (m.vertices[f[k]] - m.vertices[f[(k + 1) % 3]]).norm());
      const double area = FaceArea(m, f);
      if (!(longest > 0) || 2 * area / longest < min_alt) {
        ++rep.degenerate_faces;
        continue;
      }
      std::array<int, 3> s = f;
      std::sort(s.begin(), s.end());
      if (!seen.insert(s).second) {
        ++rep.duplicate_faces;
        continue;
      }
      faces.push_back(f);
    }
    m.faces = std::move(faces);
  }
  SWEEP_THROW_UNLESS(!m.faces.empty(), "mesh: no non-degenerate faces remain after clean-up ({} degenerate)",
                     rep.degenerate_faces);

  // 3. Connected components (through shared edges), by area.
  {
    UnionFind uf(static_cast<int>(m.faces.size()));
    EdgeFaces ef(m);
    for (const auto& [k, fs] : ef.map) {
      for (std::size_t i = 1; i < fs.size(); ++i) uf.Unite(fs[0], fs[i]);
    }
    std::unordered_map<int, double> area;
    std::unordered_map<int, int> first_face;  // ties of area go to the component met first
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      area[uf.Find(f)] += FaceArea(m, m.faces[f]);
      first_face.emplace(uf.Find(f), f);
    }
    double largest = 0;
    int largest_root = -1;
    for (const auto& [r, a] : area) {
      if (a > largest || (a == largest && largest_root >= 0 && first_face[r] < first_face[largest_root])) {
        largest = a;
        largest_root = r;
      }
    }
    std::set<int> keep;
    for (const auto& [r, a] : area) {
      if (options.keep_largest_only ? r == largest_root : a >= options.min_component_area_fraction * largest) {
        keep.insert(r);
      }
    }
    rep.kept_components = static_cast<int>(keep.size());
    rep.dropped_components = static_cast<int>(area.size() - keep.size());
    std::vector<std::array<int, 3>> faces;
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      if (keep.count(uf.Find(f))) faces.push_back(m.faces[f]);
    }
    m.faces = std::move(faces);
  }
  rep.unused_vertices = CompactVertices(m);
  if (report) *report = rep;
  return m;
}

// ------------------------------------------------------------------------------------------
Topology AnalyseTopology(const TriangleMesh& m) {
  Topology t;
  t.vertices = static_cast<int>(m.vertices.size());
  t.faces = static_cast<int>(m.faces.size());
  EdgeFaces ef(m);
  t.edges = static_cast<int>(ef.map.size());
  UnionFind uf(static_cast<int>(m.faces.size()));
  for (const auto& [k, fs] : ef.map) {
    if (fs.size() > 2) ++t.non_manifold_edges;
    for (std::size_t i = 1; i < fs.size(); ++i) uf.Unite(fs[0], fs[i]);
  }
  std::set<int> roots;
  for (int f = 0; f < t.faces; ++f) roots.insert(uf.Find(f));
  t.components = static_cast<int>(roots.size());
  const auto loops = geometry::BoundaryLoops(m);
  t.boundary_loops = static_cast<int>(loops.size());
  t.euler = t.vertices - t.edges + t.faces;
  t.genus = (2 * t.components - t.euler - t.boundary_loops) / 2;
  // Discrete geodesic turning: sum over a loop's vertices of (pi - interior angle sum).
  const std::vector<double> angle_sum = geometry::VertexAngleSums(m);
  int end_loops = 0;
  for (const auto& l : loops) {
    double turning = 0, length = 0;
    for (std::size_t i = 0; i < l.size(); ++i) {
      turning += kPi - angle_sum[l[i]];
      length += (m.vertices[l[i]] - m.vertices[l[(i + 1) % l.size()]]).norm();
    }
    t.loop_turning_rad.push_back(turning);
    t.loop_length_m.push_back(length);
    if (std::abs(turning) < kPi) ++end_loops;
  }
  if (t.components != 1 || t.non_manifold_edges > 0 || t.genus != 0) {
    t.kind = "other";
  } else if (t.boundary_loops == 0) {
    t.kind = "closed";
  } else if (end_loops >= 2) {
    t.kind = "tube";
  } else {
    t.kind = "disk";
  }
  return t;
}

// ------------------------------------------------------------------------------------------
std::string OrientMesh(TriangleMesh& m, const OrientOptions& options) {
  EdgeFaces ef(m);
  const std::vector<std::array<int, 3>> original = m.faces;
  std::vector<char> done(m.faces.size(), 0);
  std::vector<int> component(m.faces.size(), -1);
  int ncomp = 0;
  auto has_directed = [](const std::array<int, 3>& f, int a, int b) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] == a && f[(k + 1) % 3] == b) return true;
    }
    return false;
  };
  for (int seed = 0; seed < static_cast<int>(m.faces.size()); ++seed) {
    if (done[seed]) continue;
    std::queue<int> q;
    q.push(seed);
    done[seed] = 1;
    component[seed] = ncomp;
    while (!q.empty()) {
      const int f = q.front();
      q.pop();
      for (int k = 0; k < 3; ++k) {
        const int a = m.faces[f][k], b = m.faces[f][(k + 1) % 3];
        const auto& fs = ef.Of(a, b);
        if (fs.size() != 2) continue;  // boundary or non-manifold: no propagation
        const int g = fs[0] == f ? fs[1] : fs[0];
        if (done[g]) continue;
        // consistent: g traverses the shared edge as b -> a
        if (has_directed(m.faces[g], a, b)) std::swap(m.faces[g][1], m.faces[g][2]);
        done[g] = 1;
        component[g] = ncomp;
        q.push(g);
      }
    }
    ++ncomp;
  }
  // Global sign per component.
  const Topology topo = AnalyseTopology(m);
  const auto loops = geometry::BoundaryLoops(m);
  std::string rule;
  std::vector<double> score(ncomp, 0.0);
  auto face_normal = [&](int f) {
    const auto& t = m.faces[f];
    return Vec3((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]));  // 2 x area
  };
  auto centroid = [&](int f) {
    const auto& t = m.faces[f];
    return Vec3((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0);
  };
  // Tube axis through the centres of the two longest end loops.
  std::vector<int> end_loops;
  for (std::size_t i = 0; i < loops.size(); ++i) {
    if (i < topo.loop_turning_rad.size() && std::abs(topo.loop_turning_rad[i]) < kPi) end_loops.push_back(static_cast<int>(i));
  }
  std::sort(end_loops.begin(), end_loops.end(),
            [&](int a, int b) { return topo.loop_length_m[a] > topo.loop_length_m[b]; });
  if (options.viewpoint) {
    rule = "viewpoint";
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      score[component[f]] += face_normal(f).dot(*options.viewpoint - centroid(f));
    }
  } else if (options.hint) {
    rule = "hint";
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) score[component[f]] += face_normal(f).dot(*options.hint);
  } else if (topo.boundary_loops == 0) {
    rule = "closed: positive volume";
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      score[component[f]] += m.vertices[m.faces[f][0]].dot(face_normal(f));  // 6 x signed volume
    }
  } else if (end_loops.size() >= 2) {
    rule = "tube: away from the axis";
    auto centre = [&](const std::vector<int>& l) {
      Vec3 c = Vec3::Zero();
      for (int v : l) c += m.vertices[v];
      return Vec3(c / static_cast<double>(l.size()));
    };
    const Vec3 c0 = centre(loops[end_loops[0]]), c1 = centre(loops[end_loops[1]]);
    const Vec3 axis = (c1 - c0).normalized();
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      const Vec3 c = centroid(f);
      const Vec3 radial = (c - c0) - (c - c0).dot(axis) * axis;
      score[component[f]] += face_normal(f).dot(radial);
    }
  } else {
    rule = "majority of the input orientation";
    for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
      const auto& o = original[f];
      const bool same = has_directed(m.faces[f], o[0], o[1]);
      score[component[f]] += (same ? 1.0 : -1.0) * face_normal(f).norm();
    }
  }
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    if (score[component[f]] < 0) std::swap(m.faces[f][1], m.faces[f][2]);
  }
  m.vertex_normals = geometry::ComputeVertexNormals(m);
  return rule;
}

// ------------------------------------------------------------------------------------------
namespace {

// Splits every vertex touched by a cut edge into one copy per wedge of its face fan.
CutResult CutAlongEdges(const TriangleMesh& m, const std::set<std::uint64_t>& cut) {
  CutResult r;
  r.mesh = m;
  r.original_vertex.resize(m.vertices.size());
  std::iota(r.original_vertex.begin(), r.original_vertex.end(), 0);
  EdgeFaces ef(m);
  std::vector<std::vector<int>> vf(m.vertices.size());
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f) {
    for (int v : m.faces[f]) vf[v].push_back(f);
  }
  std::set<int> touched;
  for (auto k : cut) {
    touched.insert(static_cast<int>(k >> 32));
    touched.insert(static_cast<int>(k & 0xffffffffu));
  }
  for (int v : touched) {
    const auto& fan = vf[v];
    std::unordered_map<int, int> local;
    for (std::size_t i = 0; i < fan.size(); ++i) local[fan[i]] = static_cast<int>(i);
    UnionFind uf(static_cast<int>(fan.size()));
    for (int f : fan) {
      for (int w : m.faces[f]) {
        if (w == v || cut.count(EdgeKey(v, w))) continue;
        const auto& fs = ef.Of(v, w);
        if (fs.size() != 2) continue;
        uf.Unite(local[fs[0]], local[fs[1]]);
      }
    }
    std::unordered_map<int, int> copy_of_root;
    for (std::size_t i = 0; i < fan.size(); ++i) {
      const int root = uf.Find(static_cast<int>(i));
      int id;
      auto it = copy_of_root.find(root);
      if (it != copy_of_root.end()) {
        id = it->second;
      } else if (copy_of_root.empty()) {
        id = v;
        copy_of_root[root] = v;
      } else {
        id = static_cast<int>(r.mesh.vertices.size());
        r.mesh.vertices.push_back(m.vertices[v]);
        if (!m.vertex_normals.empty()) r.mesh.vertex_normals.push_back(m.vertex_normals[v]);
        r.original_vertex.push_back(v);
        copy_of_root[root] = id;
      }
      for (int& x : r.mesh.faces[fan[i]]) {
        if (x == v) x = id;
      }
    }
  }
  return r;
}

// Dijkstra over mesh edges from `sources` to the first vertex in `targets`; vertices in
// `blocked` are not entered (targets may be). Returns the vertex path, empty if none.
std::vector<int> ShortestPath(const TriangleMesh& m, const std::vector<std::vector<int>>& adj,
                              const std::vector<int>& sources, const std::vector<char>& is_target,
                              const std::vector<char>& blocked) {
  const auto sp = graph::Dijkstra(
      m.vertices.size(), sources,
      [&](int v, auto&& relax) {
        for (int w : adj[v])
          if (!blocked[w] || is_target[w]) relax(w, (m.vertices[v] - m.vertices[w]).norm());
      },
      [&](int v, double d) { return is_target[v] && d > 0; });
  return sp.PathTo(sp.reached);
}

std::vector<double> DistancesFrom(const TriangleMesh& m, const std::vector<std::vector<int>>& adj, int s) {
  return graph::Dijkstra(m.vertices.size(), {s}, [&](int v, auto&& relax) {
           for (int w : adj[v]) relax(w, (m.vertices[v] - m.vertices[w]).norm());
         }).dist;
}

// The edges to cut so that a connected manifold mesh of genus g > 0 is left with genus 0: a
// system of 2g loops through one root vertex, each as short as the greedy homotopy basis makes
// it (Erickson and Whittlesey, "Greedy optimal homotopy and homology generators", SODA 2005):
// T is the shortest-path tree from the root, C a maximum spanning tree of the dual graph over
// the edges not in T, each weighted by the length of its loop (root to one end, the edge, the
// other end back to the root); the 2g edges in neither close the loops. Boundary loops are
// first filled with a fan around a far-away virtual vertex, so that the fill is a leaf of T,
// its spokes all fall in C, and no loop goes round a hole: the loops only cut handles. The
// union of the loops is pruned of its dangling paths (they would be slits) and of boundary
// edges (cutting them changes nothing). `seams` gets each loop as a vertex path.
std::set<std::uint64_t> HandleCuts(const TriangleMesh& m, std::vector<std::vector<int>>* seams) {
  const int nv = static_cast<int>(m.vertices.size());
  std::vector<std::array<int, 3>> faces = m.faces;
  const auto loops = geometry::BoundaryLoops(m);
  int n = nv;
  for (const auto& l : loops) {  // virtual vertex n, fan faces (l[i], l[i+1], n)
    for (std::size_t i = 0; i < l.size(); ++i) faces.push_back({l[(i + 1) % l.size()], l[i], n});
    ++n;
  }
  std::vector<std::vector<int>> adj(n);
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = faces[f][k], b = faces[f][(k + 1) % 3];
      auto& fs = edge_faces[EdgeKey(a, b)];
      if (fs.empty()) {
        adj[a].push_back(b);
        adj[b].push_back(a);
      }
      fs.push_back(f);
    }
  }
  const double far = 1e6 * (Diagonal(m) + 1);
  auto length = [&](int a, int b) { return a >= nv || b >= nv ? far : (m.vertices[a] - m.vertices[b]).norm(); };
  struct Dual {
    double weight;
    std::uint64_t key;
  };
  // The greedy system of loops through `root`: its total length; its loops and cut edges.
  auto system = [&](int root, std::vector<std::vector<int>>* loops_out, std::map<std::uint64_t, int>* count) {
    const auto tree = graph::Dijkstra(n, {root}, [&](int v, auto&& relax) {
      for (int w : adj[v]) relax(w, length(v, w));
    });
    auto in_tree = [&](int a, int b) { return tree.prev[a] == b || tree.prev[b] == a; };
    std::vector<Dual> duals;
    for (const auto& [key, fs] : edge_faces) {
      const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
      if (fs.size() == 2 && !in_tree(a, b)) duals.push_back({tree.dist[a] + tree.dist[b] + length(a, b), key});
    }
    // Heaviest first (the longest loops are not cuts); ties by edge, so the cut is reproducible.
    std::sort(duals.begin(), duals.end(), [](const Dual& x, const Dual& y) {
      return x.weight != y.weight ? x.weight > y.weight : x.key < y.key;
    });
    UnionFind cotree(faces.size());
    double total = 0;
    for (const Dual& d : duals) {
      const auto& fs = edge_faces[d.key];
      if (cotree.Unite(fs[0], fs[1])) continue;
      total += d.weight;
      if (!count) continue;
      const int a = static_cast<int>(d.key >> 32), b = static_cast<int>(d.key & 0xffffffffu);
      auto up = tree.PathTo(a), down = tree.PathTo(b);  // root ... a, root ... b
      SWEEP_THROW_UNLESS(!up.empty() && !down.empty(), "handle cut: edge ({}, {}) not reached from the root", a, b);
      // The cut takes the whole loop through the root (the loops of different handles meet
      // there, so the cut is one graph and what it leaves one disk); the seam reported is the
      // loop from where its two tree paths part.
      for (std::size_t i = 0; i + 1 < up.size(); ++i) ++(*count)[EdgeKey(up[i], up[i + 1])];
      for (std::size_t i = 0; i + 1 < down.size(); ++i) ++(*count)[EdgeKey(down[i], down[i + 1])];
      ++(*count)[d.key];
      std::size_t common = 0;
      while (common < up.size() && common < down.size() && up[common] == down[common]) ++common;
      std::vector<int> loop(up.begin() + static_cast<std::ptrdiff_t>(common - 1), up.end());
      loop.insert(loop.end(), down.rbegin(), down.rend() - static_cast<std::ptrdiff_t>(common - 1));
      if (loops_out) loops_out->push_back(std::move(loop));
    }
    return total;
  };
  // The root: of 8 far-apart vertices (farthest-point sampling from vertex 0), the one with the
  // shortest system. Through some roots the shortest loops share long stretches, and the disk
  // they cut flattens badly (a torus cut through a vertex of its outer equator: 23 % of the
  // area stretched more than 3x, through one of its inner side: none).
  int root = 0;
  {
    std::vector<double> near(nv, kInf);
    double best = kInf;
    int sample = m.faces.front()[0];  // a vertex some face uses
    root = sample;
    for (int k = 0; k < 8; ++k) {
      const double total = system(sample, nullptr, nullptr);
      if (total < best - 1e-12) {
        best = total;
        root = sample;
      }
      const auto d = graph::Dijkstra(nv, {sample}, [&](int v, auto&& relax) {
        for (int w : adj[v])
          if (w < nv) relax(w, length(v, w));
      }).dist;
      if (k == 7) break;
      for (int v = 0; v < nv; ++v) near[v] = std::min(near[v], d[v]);
      // The farthest used vertex (unused ones are never reached: infinite, skipped).
      double far_d = -1;
      for (int v = 0; v < nv; ++v) {
        if (std::isfinite(near[v]) && near[v] > far_d) {
          far_d = near[v];
          sample = v;
        }
      }
      if (!(far_d > 0)) break;
    }
  }
  std::map<std::uint64_t, int> count;  // cut edge -> the loops through it
  system(root, seams, &count);
  // Keep interior edges of the original mesh, then prune interior vertices of degree 1: the
  // stems from the root to where a loop's tree paths part, when no other loop needs them (a
  // stem would be a slit). A cut that ends on the boundary is no slit (the vertex is split
  // there, which opens the handle when the loop ran along a hole's rim) and stays.
  std::vector<char> on_boundary(nv, 0);
  for (const auto& l : loops)
    for (int v : l) on_boundary[v] = 1;
  std::set<std::uint64_t> cut;
  std::vector<int> degree(nv, 0);
  for (const auto& [key, c] : count) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    if (a >= nv || b >= nv || edge_faces[key].size() != 2) continue;
    bool boundary = false;
    for (int f : edge_faces[key]) boundary |= f >= static_cast<int>(m.faces.size());
    if (boundary) continue;
    cut.insert(key);
    ++degree[a];
    ++degree[b];
  }
  std::vector<std::vector<int>> cut_adj(nv);
  for (auto key : cut) {
    cut_adj[key >> 32].push_back(static_cast<int>(key & 0xffffffffu));
    cut_adj[key & 0xffffffffu].push_back(static_cast<int>(key >> 32));
  }
  std::vector<int> stack;
  for (int v = 0; v < nv; ++v)
    if (degree[v] == 1 && !on_boundary[v]) stack.push_back(v);
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    if (degree[v] != 1) continue;
    for (int w : cut_adj[v]) {
      if (!cut.erase(EdgeKey(v, w))) continue;
      --degree[v];
      if (--degree[w] == 1 && !on_boundary[w]) stack.push_back(w);
    }
  }
  return cut;
}

}  // namespace

namespace {

CutResult CutToDiskImpl(const TriangleMesh& m, const std::optional<std::pair<int, int>>& ends);

}  // namespace

CutResult CutToDisk(const TriangleMesh& m) { return CutToDiskImpl(m, std::nullopt); }

namespace {

// CutToDisk; a closed genus-0 surface is cut between `ends` when given.
CutResult CutToDiskImpl(const TriangleMesh& m, const std::optional<std::pair<int, int>>& ends) {
  const Topology t = AnalyseTopology(m);
  SWEEP_THROW_UNLESS(t.non_manifold_edges == 0, "mesh has {} non-manifold edges (used by more than two faces)",
                     t.non_manifold_edges);
  SWEEP_THROW_UNLESS(t.components == 1, "mesh has {} connected components; cut needs one", t.components);
  if (t.genus > 0) {
    // Handles first: cut along the loop system, then what is left is genus 0 (a disk, a disk
    // with holes or a tube) and is cut as such.
    std::vector<std::vector<int>> loops;
    CutResult handles = CutAlongEdges(m, HandleCuts(m, &loops));
    const Topology after = AnalyseTopology(handles.mesh);
    SWEEP_THROW_UNLESS(after.genus == 0 && after.components == 1 && after.non_manifold_edges == 0,
                       "surface has genus {}: cutting its handles left genus {} in {} component(s)", t.genus,
                       after.genus, after.components);
    CutResult rest = CutToDisk(handles.mesh);
    for (int& v : rest.original_vertex) v = handles.original_vertex[v];
    for (auto& seam : rest.seams)
      for (int& v : seam) v = handles.original_vertex[v];
    rest.seams.insert(rest.seams.begin(), loops.begin(), loops.end());
    return rest;
  }
  if (t.kind == "disk") {
    CutResult r;
    r.mesh = m;
    r.original_vertex.resize(m.vertices.size());
    std::iota(r.original_vertex.begin(), r.original_vertex.end(), 0);
    return r;
  }
  std::vector<std::vector<int>> adj(m.vertices.size());
  {
    EdgeFaces ef(m);
    for (const auto& [k, fs] : ef.map) {
      const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
      adj[a].push_back(b);
      adj[b].push_back(a);
    }
  }
  const auto loops = geometry::BoundaryLoops(m);
  std::set<std::uint64_t> cut;
  std::vector<std::vector<int>> seams;
  auto add_path = [&](const std::vector<int>& path) {
    for (std::size_t i = 0; i + 1 < path.size(); ++i) cut.insert(EdgeKey(path[i], path[i + 1]));
    seams.push_back(path);
  };
  if (t.kind == "closed") {
    int a = ends ? ends->first : -1, b = ends ? ends->second : -1;
    if (!ends) {  // approximate geodesic diameter: farthest from vertex 0, then farthest from that
      auto d0 = DistancesFrom(m, adj, 0);
      a = static_cast<int>(std::max_element(d0.begin(), d0.end()) - d0.begin());
      auto da = DistancesFrom(m, adj, a);
      b = static_cast<int>(std::max_element(da.begin(), da.end()) - da.begin());
    }
    std::vector<char> target(m.vertices.size(), 0), blocked(m.vertices.size(), 0);
    target[b] = 1;
    const auto path = ShortestPath(m, adj, {a}, target, blocked);
    SWEEP_THROW_UNLESS(path.size() >= 2, "closed surface: no seam path found");
    add_path(path);
  } else {  // tube: chain the end loops
    std::vector<int> ends;
    for (std::size_t i = 0; i < loops.size(); ++i) {
      if (std::abs(t.loop_turning_rad[i]) < 3.14159265358979) ends.push_back(static_cast<int>(i));
    }
    std::vector<char> on_boundary(m.vertices.size(), 0);
    for (const auto& l : loops) {
      for (int v : l) on_boundary[v] = 1;
    }
    for (std::size_t k = 0; k + 1 < ends.size(); ++k) {
      std::vector<char> target(m.vertices.size(), 0);
      for (int v : loops[ends[k + 1]]) target[v] = 1;
      std::vector<char> blocked = on_boundary;
      for (auto key : cut) {  // do not cross earlier seams
        blocked[static_cast<int>(key >> 32)] = 1;
        blocked[static_cast<int>(key & 0xffffffffu)] = 1;
      }
      const auto path = ShortestPath(m, adj, loops[ends[k]], target, blocked);
      SWEEP_THROW_UNLESS(path.size() >= 2, "tube: no seam path between boundary loops {} and {}", ends[k], ends[k + 1]);
      add_path(path);
    }
  }
  CutResult r = CutAlongEdges(m, cut);
  r.seams = seams;
  const Topology after = AnalyseTopology(r.mesh);
  // Reached on real scans (a tube whose seams leave a handle): an error for this surface, never
  // an abort of the daemon that plans it.
  SWEEP_THROW_UNLESS(after.genus == 0 && after.boundary_loops >= 1 && after.components == 1,
                     "surface could not be cut into a disk: the cut left genus {} with {} boundary loops in {} "
                     "component(s)",
                     after.genus, after.boundary_loops, after.components);
  return r;
}

}  // namespace

// ------------------------------------------------------------------------------------------
std::vector<TriangleMesh> SplitAtFeatureEdges(const TriangleMesh& m, double feature_angle_rad) {
  SWEEP_THROW_UNLESS(feature_angle_rad > 0 && feature_angle_rad <= kPi, "feature angle must be in (0, pi], got {}",
                     feature_angle_rad);
  const int nf = static_cast<int>(m.faces.size());
  std::vector<Vec3> fn(nf);
  for (int f = 0; f < nf; ++f) {
    const auto& t = m.faces[f];
    const Vec3 n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    fn[f] = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
  }
  const double cos_max = std::cos(feature_angle_rad);
  UnionFind uf(nf);
  EdgeFaces ef(m);
  for (const auto& [k, fs] : ef.map) {
    if (fs.size() != 2) continue;
    if (fn[fs[0]].dot(fn[fs[1]]) >= cos_max) uf.Unite(fs[0], fs[1]);
  }
  return FaceSetsByArea(m, uf);
}

namespace {

// Cut (if needed: a tube, a closed surface, handles) and flatten one chart.
Chart MakeChart(const TriangleMesh& mesh, const FlattenOptions& options) {
  Chart c;
  c.topology = AnalyseTopology(mesh);
  const CutResult cut = CutToDisk(mesh);
  c.seams = static_cast<int>(cut.seams.size());
  c.map = Flatten(cut.mesh, options, &c.flatten);
  return c;
}

// Face adjacency across manifold edges (non-manifold and boundary edges separate).
std::vector<std::vector<int>> FaceNeighbours(const TriangleMesh& m) {
  std::vector<std::vector<int>> nb(m.faces.size());
  EdgeFaces ef(m);
  for (const auto& [k, fs] : ef.map) {
    if (fs.size() != 2) continue;
    nb[fs[0]].push_back(fs[1]);
    nb[fs[1]].push_back(fs[0]);
  }
  return nb;
}

// Hop distances over `faces` (a subset, marked in `in`) from `seed`.
std::vector<int> FaceHops(const std::vector<std::vector<int>>& nb, const std::vector<char>& in, int seed,
                          std::vector<int>& dist) {
  std::vector<int> order{seed};
  dist[seed] = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    for (int g : nb[order[i]]) {
      if (in[g] && dist[g] < 0) {
        dist[g] = dist[order[i]] + 1;
        order.push_back(g);
      }
    }
  }
  return order;  // the reached faces, nearest first
}

// A chart that is a topological disk (or disk with holes), or a surface with handles cut into
// one, with a working flattening, or nothing. Errors of the cut or the flattening mean "split
// further".
std::optional<Chart> TryChart(const TriangleMesh& mesh, const FlattenOptions& options) {
  const Topology t = AnalyseTopology(mesh);
  if (t.non_manifold_edges != 0 || t.components != 1 || (t.genus == 0 && t.boundary_loops < 1)) return std::nullopt;
  try {
    Chart c = MakeChart(mesh, options);
    // Bounded distortion: a chart whose flattening stretches more than 3x on over 5 % of its
    // area (LSCM of a folded scan piece) would space its lanes badly; split it further.
    double bad = 0, total = 0;
    const auto& cm = c.map.mesh();
    for (std::size_t f = 0; f < cm.faces.size(); ++f) {
      const auto& t = cm.faces[f];
      const double a = 0.5 * (cm.vertices[t[1]] - cm.vertices[t[0]]).cross(cm.vertices[t[2]] - cm.vertices[t[0]]).norm();
      const auto& st = c.map.stretch()[f];
      total += a;
      if (!(st.sigma_max <= 3 && st.sigma_min >= 1.0 / 3)) bad += a;
    }
    // (Small charts are kept however stretched: halving them again only adds transitions.)
    if (mesh.faces.size() > 256 && bad > 0.05 * total) {
      log::Debug("chart of {} faces stretched [{:.3g}, {:.3g}] by its flattening; splitting it", mesh.faces.size(),
                 c.flatten.sigma_min, c.flatten.sigma_max);
      return std::nullopt;
    }
    return c;
  } catch (const Error& e) {
    log::Debug("chart of {} faces not flattened ({}); splitting it", mesh.faces.size(), e.what());
    return std::nullopt;
  }
}

// Decomposes a part that is no disk (handles, tunnels, non-manifold vertices, a failed
// flattening) into disk charts that always exist: region growing on smoothed face normals
// within a normal cone (each region near a height field over its mean plane), then every
// region that is still no disk split in two by graph-Voronoi cells of two far-apart faces,
// recursively; a single triangle is always a disk. Appends the charts and returns the area of
// faces that could not be charted (only degenerate triangles).
double DecomposeIntoDisks(const TriangleMesh& part, const FlattenOptions& options, double cone_rad,
                          std::vector<Chart>* out) {
  const int nf = static_cast<int>(part.faces.size());
  const auto nb = FaceNeighbours(part);
  std::vector<Vec3> n(nf);
  std::vector<double> area(nf);
  for (int f = 0; f < nf; ++f) {
    const auto& t = part.faces[f];
    const Vec3 c = (part.vertices[t[1]] - part.vertices[t[0]]).cross(part.vertices[t[2]] - part.vertices[t[0]]);
    area[f] = 0.5 * c.norm();
    n[f] = c;  // area-weighted
  }
  // Four rounds of averaging over edge neighbours: scan noise below a few triangles is ignored.
  for (int round = 0; round < 4; ++round) {
    std::vector<Vec3> next = n;
    for (int f = 0; f < nf; ++f) {
      for (int g : nb[f]) next[f] += n[g];
    }
    n.swap(next);
  }
  for (auto& v : n) v = v.norm() > 0 ? Vec3(v.normalized()) : Vec3::UnitZ();
  const double cos_cone = std::cos(cone_rad);
  // Region growing that keeps every region a topological disk: a face joins when its smoothed
  // normal is within the cone of the region's mean and it shares one edge with the region
  // (its third vertex new to the region) or two (filling a notch); a face whose third vertex
  // is already in the region would close a handle or a hole and waits for another region.
  std::vector<int> region(nf, -1);
  std::vector<int> vertex_region(part.vertices.size(), -1);
  std::vector<int> by_area(nf);
  std::iota(by_area.begin(), by_area.end(), 0);
  std::stable_sort(by_area.begin(), by_area.end(), [&](int a, int b) { return area[a] > area[b]; });
  std::vector<std::vector<int>> regions;
  auto shared_edges = [&](int g, int id) {
    int k = 0;
    for (int h : nb[g]) k += region[h] == id;
    return k;
  };
  for (int seed : by_area) {
    if (region[seed] >= 0) continue;
    const int id = static_cast<int>(regions.size());
    regions.emplace_back();
    Vec3 sum = Vec3::Zero();
    auto add = [&](int f) {
      region[f] = id;
      regions[id].push_back(f);
      sum += area[f] * n[f];
      for (int v : part.faces[f]) vertex_region[v] = id;
    };
    add(seed);
    std::vector<int> queue(nb[seed].begin(), nb[seed].end());
    for (std::size_t i = 0; i < queue.size(); ++i) {
      const int g = queue[i];
      if (region[g] >= 0 || n[g].dot(sum.normalized()) < cos_cone) continue;
      const int k = shared_edges(g, id);
      if (k == 0) continue;
      if (k == 1) {
        int outside = 0;
        for (int v : part.faces[g]) outside += vertex_region[v] != id;
        if (outside != 1) continue;  // would pinch the boundary: a handle or a hole
      }
      add(g);
      for (int h : nb[g]) {
        if (region[h] < 0) queue.push_back(h);
      }
    }
  }
  // Scan noise leaves many small regions: each region below 2 % of the part's area joins a
  // neighbour (most shared edges first) when the union is still a disk (one boundary loop,
  // genus 0), smallest first, so that charts stay few and compact.
  {
    const int nr = static_cast<int>(regions.size());
    double total = 0;
    std::vector<double> ra(nr, 0);
    for (int f = 0; f < nf; ++f) {
      ra[region[f]] += area[f];
      total += area[f];
    }
    std::vector<int> order(nr);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return ra[a] < ra[b]; });
    std::vector<std::vector<int>> vertex_faces(part.vertices.size());
    for (int f = 0; f < nf; ++f) {
      for (int v : part.faces[f]) vertex_faces[v].push_back(f);
    }
    const double min_area = 0.02 * total;
    int merges = 0;
    for (int r : order) {
      // region[] always names a live region: a merge relabels the merged faces.
      if (ra[r] >= min_area || regions[r].empty()) continue;
      std::unordered_map<int, int> shared;
      for (int f : regions[r]) {
        for (int g : nb[f]) {
          const int o = region[g];
          if (o != r) ++shared[o];
        }
      }
      std::vector<std::pair<int, int>> cands(shared.begin(), shared.end());
      std::sort(cands.begin(), cands.end(), [](const auto& a, const auto& b) {
        return a.second != b.second ? a.second > b.second : a.first < b.first;
      });
      // Two disks glued along their common boundary make a disk iff it is one path: then
      // (shared vertices) - (shared edges) = 1 (Euler characteristic 1 + 1 - 1).
      std::vector<int> verts;
      for (int f : regions[r]) verts.insert(verts.end(), part.faces[f].begin(), part.faces[f].end());
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      for (const auto& [o, k] : cands) {
        int shared_vertices = 0;
        for (int v : verts) {
          for (int f : vertex_faces[v]) {
            if (region[f] == o) {
              ++shared_vertices;
              break;
            }
          }
        }
        if (shared_vertices - k != 1) continue;
        for (int f : regions[r]) region[f] = o;
        regions[o].insert(regions[o].end(), regions[r].begin(), regions[r].end());
        regions[r].clear();
        ra[o] += ra[r];
        ++merges;
        break;
      }
    }
    std::vector<std::vector<int>> kept;
    for (auto& rg : regions) {
      if (!rg.empty()) kept.push_back(std::move(rg));
    }
    log::Debug("disk regions: {} grown, {} merges, {} kept", nr, merges, kept.size());
    regions = std::move(kept);
  }
  SubMeshBuilder sub(part);
  std::vector<char> in(nf, 0);
  std::vector<int> da(nf, -1), db(nf, -1);
  double dropped = 0;
  std::vector<std::vector<int>> stack(regions.rbegin(), regions.rend());
  int splits = 0;
  while (!stack.empty()) {
    std::vector<int> faces = std::move(stack.back());
    stack.pop_back();
    if (auto c = TryChart(sub.Build(faces), options)) {
      out->push_back(std::move(*c));
      continue;
    }
    if (faces.size() == 1) {
      dropped += area[faces[0]];
      continue;
    }
    // Two far-apart faces; every face goes to the nearer (hops), each side split into its
    // connected pieces.
    for (int f : faces) in[f] = 1;
    const auto from0 = FaceHops(nb, in, faces[0], da);
    const int a = from0.back();
    for (int f : faces) da[f] = -1;
    const auto froma = FaceHops(nb, in, a, da);
    const int b = froma.back();
    FaceHops(nb, in, b, db);
    std::vector<int> side[2];
    for (int f : faces) {
      const bool to_b = da[f] < 0 || (db[f] >= 0 && db[f] < da[f]);
      side[to_b ? 1 : 0].push_back(f);
    }
    if (side[0].empty() || side[1].empty()) {  // unreachable halves cannot happen; split by index
      side[0].assign(faces.begin(), faces.begin() + static_cast<long>(faces.size() / 2));
      side[1].assign(faces.begin() + static_cast<long>(faces.size() / 2), faces.end());
    }
    for (int f : faces) {
      in[f] = 0;
      da[f] = db[f] = -1;
    }
    for (auto& half : side) {
      // connected pieces of the half
      for (int f : half) in[f] = 1;
      for (int f : half) {
        if (!in[f]) continue;
        std::vector<int> piece{f};
        in[f] = 0;
        for (std::size_t i = 0; i < piece.size(); ++i) {
          for (int g : nb[piece[i]]) {
            if (in[g]) {
              in[g] = 0;
              piece.push_back(g);
            }
          }
        }
        stack.push_back(std::move(piece));
      }
    }
    ++splits;
  }
  log::Debug("decomposed a {}-face part into disks: {} normal-cone regions, {} splits, {:.2e} m^2 left out", nf,
             regions.size(), splits, dropped);
  return dropped;
}

bool LowDistortion(const Chart& c, double max_stretch) {
  return c.flatten.sigma_max <= max_stretch && c.flatten.sigma_min >= 1.0 / max_stretch;
}

}  // namespace

std::vector<std::string> SurfaceOptions::Validate() const {
  auto e = clean.Validate();
  for (auto& s : flatten.Validate()) e.push_back(s);
  if (orient.viewpoint && !orient.viewpoint->allFinite()) e.push_back("orient.viewpoint must be finite");
  if (orient.hint && !(orient.hint->allFinite() && orient.hint->norm() > 0)) e.push_back("orient.hint must be a finite non-zero vector");
  if (!(feature_angle_rad > 0 && feature_angle_rad <= kPi)) {
    e.push_back(fmt::format("feature_angle_rad must be in (0, pi], got {}", feature_angle_rad));
  }
  if (!(max_stretch >= 1)) e.push_back(fmt::format("max_stretch must be >= 1, got {}", max_stretch));
  if (!(cone_rad > 0 && cone_rad < kPi / 2)) e.push_back(fmt::format("cone_rad must be in (0, pi/2), got {}", cone_rad));
  if (!(fill_holes_m >= 0 && std::isfinite(fill_holes_m)))
    e.push_back(fmt::format("fill_holes_m must be finite and >= 0, got {}", fill_holes_m));
  return e;
}

int FillSmallHoles(TriangleMesh& mesh, double max_diameter_m) {
  if (!(max_diameter_m > 0)) return 0;
  const auto loops = geometry::BoundaryLoops(mesh);
  if (loops.size() < 2) return 0;
  std::vector<double> perimeter(loops.size(), 0);
  for (std::size_t li = 0; li < loops.size(); ++li)
    for (std::size_t i = 0; i < loops[li].size(); ++i)
      perimeter[li] += (mesh.vertices[loops[li][(i + 1) % loops[li].size()]] - mesh.vertices[loops[li][i]]).norm();
  const auto longest = static_cast<std::size_t>(std::max_element(perimeter.begin(), perimeter.end()) - perimeter.begin());
  // The face on each directed edge, to orient a fan triangle against its boundary face.
  std::map<std::pair<int, int>, int> face_of;
  for (int f = 0; f < static_cast<int>(mesh.faces.size()); ++f)
    for (int k = 0; k < 3; ++k) face_of[{mesh.faces[f][k], mesh.faces[f][(k + 1) % 3]}] = f;
  auto normal = [&](const Vec3& a, const Vec3& b, const Vec3& c) { return Vec3((b - a).cross(c - a)); };
  const bool has_n = mesh.vertex_normals.size() == mesh.vertices.size();
  int filled = 0;
  for (std::size_t li = 0; li < loops.size(); ++li) {
    const auto& l = loops[li];
    if (li == longest || l.size() < 3) continue;
    if (std::set<int>(l.begin(), l.end()).size() != l.size()) continue;  // pinched: a fan would not be manifold
    double diameter = 0;
    for (std::size_t i = 0; i < l.size() && diameter <= max_diameter_m; ++i)
      for (std::size_t j = i + 1; j < l.size(); ++j)
        diameter = std::max(diameter, (mesh.vertices[l[i]] - mesh.vertices[l[j]]).norm());
    if (diameter > max_diameter_m) continue;
    Vec3 c = Vec3::Zero();
    for (int v : l) c += mesh.vertices[v];
    c /= static_cast<double>(l.size());
    std::vector<std::array<int, 3>> fan;
    bool ok = true;
    const int centre = static_cast<int>(mesh.vertices.size());
    int along = 0;  // +1: the loop's faces run with the loop, -1: against it; mixed is refused
    for (std::size_t i = 0; i < l.size() && ok; ++i) {
      int a = l[i], b = l[(i + 1) % l.size()];
      // Each edge of the loop (the closing one too) must be a boundary edge, with its one face
      // on the same side as the others': else the loop is open, or its faces are not
      // consistently oriented, and a fan would add a third face or a flipped one.
      const auto fwd = face_of.find({a, b}), bwd = face_of.find({b, a});
      if ((fwd == face_of.end()) == (bwd == face_of.end())) {
        ok = false;
        break;
      }
      const int dir = fwd != face_of.end() ? 1 : -1;
      if (along != 0 && dir != along) {
        ok = false;
        break;
      }
      along = dir;
      // The fan triangle runs the boundary edge against its face: (b, a) where the face runs a -> b.
      const auto it = dir > 0 ? fwd : bwd;
      if (dir > 0) std::swap(a, b);
      const auto& F = mesh.faces[it->second];
      const Vec3 nf = normal(mesh.vertices[F[0]], mesh.vertices[F[1]], mesh.vertices[F[2]]);
      const Vec3 nt = normal(mesh.vertices[a], mesh.vertices[b], c);
      // a sliver, or a triangle folded back over its neighbour (more than 90 degrees off)
      if (nt.norm() <= 1e-6 * (mesh.vertices[a] - mesh.vertices[b]).squaredNorm() || nt.dot(nf) <= 0) ok = false;
      fan.push_back({a, b, centre});
    }
    if (!ok) continue;
    mesh.vertices.push_back(c);
    if (has_n) {
      Vec3 n = Vec3::Zero();
      for (int v : l) n += mesh.vertex_normals[v];
      mesh.vertex_normals.push_back(n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ());
    }
    for (const auto& t : fan) mesh.faces.push_back(t);
    ++filled;
  }
  return filled;
}

namespace {

// The disk charts of one connected, oriented piece of a surface, appended to s.charts.
void ChartPiece(const TriangleMesh& piece, const Topology& topology, int index, const SurfaceOptions& options,
                PreparedSurface& s) {
  const std::size_t first_chart = s.charts.size();
  bool speckled = false;  // this piece's feature split is speckle
  const bool open = topology.kind == "disk" || topology.kind == "tube";
  if (open) {
    try {
      Chart whole = MakeChart(piece, options.flatten);
      // The paper's flattening is kept as it is (for comparison), however distorted.
      if (options.flatten.method == "paper" || LowDistortion(whole, options.max_stretch)) {
        s.charts.push_back(std::move(whole));
        s.charts.back().piece = index;
      }
    } catch (const Error& e) {  // e.g. a scanned tube whose seams leave a handle
      log::Debug("surface not flattened whole ({}); splitting it", e.what());
    }
  }
  if (s.charts.size() == first_chart) {
    auto parts = SplitAtFeatureEdges(piece, options.feature_angle_rad);
    // Scan noise makes speckle of the feature-edge split (thousands of charts of a few
    // triangles, each its own little path): then the whole surface is decomposed on smoothed
    // normals instead. So it is when the split gives more than 50 parts, however much of the
    // area the largest 20 hold: the rest are hundreds of separate little sweeps.
    if (parts.size() > 20) {
      double total = 0, top = 0;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const double a = geometry::MeshArea(parts[i]);
        total += a;
        if (i < 20) top += a;  // parts are sorted by decreasing area
      }
      if (parts.size() > 50 || top < 0.9 * total) {
        log::Info("feature-edge split gives {} charts, the largest 20 hold {:.0f} % of the area: decomposing the "
                  "surface on smoothed normals instead",
                  parts.size(), 100 * top / total);
        parts.assign(1, piece);
        parts[0].vertex_normals = geometry::ComputeVertexNormals(parts[0]);
        speckled = true;
      }
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Topology t = AnalyseTopology(parts[i]);
      // A part is cut and flattened whole (a closed genus-0 one along a seam, one with handles
      // along its loop system); one whose cut or flattening fails is decomposed into disk charts.
      std::optional<Chart> whole;
      if (t.non_manifold_edges == 0 && !speckled) whole = TryChart(parts[i], options.flatten);
      if (!whole && t.genus == 0 && t.non_manifold_edges == 0 && t.boundary_loops == 0 && !speckled) {
        try {  // a closed genus-0 part: cut along a seam (TryChart takes open parts only)
          whole = MakeChart(parts[i], options.flatten);
        } catch (const Error& e) {
          log::Debug("chart {} of {} not flattened whole ({}); decomposing it", i, parts.size(), e.what());
        }
      }
      if (whole) {
        s.charts.push_back(std::move(*whole));
        s.charts.back().piece = index;
        continue;
      }
      const std::size_t before = s.charts.size();
      s.dropped_area += DecomposeIntoDisks(parts[i], options.flatten, options.cone_rad, &s.charts);
      for (std::size_t k = before; k < s.charts.size(); ++k) s.charts[k].piece = index;
      ++s.decomposed_parts;
      log::Info("surface part {} of {} (genus {}, {} faces) decomposed into {} disk charts", i, parts.size(), t.genus,
                parts[i].faces.size(), s.charts.size() - before);
    }
    SWEEP_THROW_UNLESS(s.charts.size() > first_chart, "surface could not be charted: every face is degenerate");
    // Split unless it stayed one chart (a part with handles cut along its loops is whole).
    s.split |= s.charts.size() - first_chart > 1 || parts.size() > 1 || speckled;
  }
  s.speckled |= speckled;
}

// The connected pieces of `m` (through shared edges), largest area first.
std::vector<TriangleMesh> Pieces(const TriangleMesh& m) {
  UnionFind uf(m.faces.size());
  EdgeFaces ef(m);
  for (const auto& [k, fs] : ef.map)
    for (std::size_t i = 1; i < fs.size(); ++i) uf.Unite(fs[0], fs[i]);
  return FaceSetsByArea(m, uf);
}

}  // namespace

PreparedSurface PrepareSurface(const TriangleMesh& mesh, const SurfaceOptions& options) {
  const auto problems = options.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "surface options: {}", fmt::join(problems, "; "));
  PreparedSurface s;
  CleanOptions clean = options.clean;
  clean.keep_largest_only = false;  // every piece of a selection (above the area fraction) is covered
  TriangleMesh cleaned = CleanMesh(mesh, clean, &s.clean);
  std::vector<TriangleMesh> pieces;
  if (s.clean.kept_components <= 1) {
    pieces.push_back(std::move(cleaned));
  } else {
    pieces = Pieces(cleaned);
  }
  std::vector<char> planned(pieces.size(), 0);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const std::size_t before = s.charts.size();
    try {
      const std::string rule = OrientMesh(pieces[i], options.orient);
      if (i == 0) s.orientation_rule = rule;
      const Topology truth = AnalyseTopology(pieces[i]);
      SWEEP_THROW_UNLESS(truth.non_manifold_edges == 0,
                         "mesh has {} non-manifold edges (used by more than two faces)", truth.non_manifold_edges);
      // Charted with its small holes closed; the true piece (pieces[i]) keeps them.
      TriangleMesh closed;
      int filled = options.fill_holes_m > 0 && truth.boundary_loops >= 2
                       ? FillSmallHoles(closed = pieces[i], options.fill_holes_m)
                       : 0;
      Topology topology = truth;
      if (filled > 0) {
        topology = AnalyseTopology(closed);
        if (topology.non_manifold_edges != 0 || topology.components != truth.components) {
          log::Warn("surface piece {}: closing {} small holes broke the mesh; charted with its holes", i + 1, filled);
          filled = 0;
          topology = truth;
        }
      }
      const std::size_t charts_before = s.charts.size();
      try {
        ChartPiece(filled > 0 ? closed : pieces[i], topology, s.pieces, options, s);
      } catch (const Error& e) {
        if (filled == 0) throw;
        // The closed copy is only a help for charting: the true piece is charted instead.
        log::Warn("surface piece {}: charting with {} small holes closed failed ({}); charted with its holes", i + 1,
                  filled, e.what());
        s.charts.erase(s.charts.begin() + static_cast<std::ptrdiff_t>(charts_before), s.charts.end());
        filled = 0;
        ChartPiece(pieces[i], truth, s.pieces, options, s);
      }
      s.filled_holes += filled;
      if (pieces.size() == 1) s.topology = truth;
    } catch (const Error& e) {
      if (i == 0) throw;  // the largest piece is the surface: its error is the surface's
      // A smaller piece that cannot be charted is left out (model_fraction shows what it held)
      // rather than failing the whole surface.
      log::Warn("surface piece {} of {} ({} faces) left out: {}", i + 1, pieces.size(), pieces[i].faces.size(),
                e.what());
      s.charts.erase(s.charts.begin() + static_cast<std::ptrdiff_t>(before), s.charts.end());
      continue;
    }
    planned[i] = 1;
    ++s.pieces;
  }
  if (pieces.size() == 1) {
    s.surface = std::move(pieces[0]);
  } else {
    for (std::size_t i = 0; i < pieces.size(); ++i) {  // the true surface: every piece planned, as oriented
      if (!planned[i]) continue;
      const TriangleMesh& p = pieces[i];
      const int off = static_cast<int>(s.surface.vertices.size());
      s.surface.vertices.insert(s.surface.vertices.end(), p.vertices.begin(), p.vertices.end());
      s.surface.vertex_normals.insert(s.surface.vertex_normals.end(), p.vertex_normals.begin(), p.vertex_normals.end());
      for (auto f : p.faces) s.surface.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
    }
    s.topology = AnalyseTopology(s.surface);
    log::Info("surface of {} pieces ({} smaller ones dropped): {} charts", s.pieces,
              s.clean.dropped_components + static_cast<int>(pieces.size()) - s.pieces, s.charts.size());
  }
  // (Up to 200000 faces: a speckled scan of millions is not flattened a second time.)
  const bool closed_with_handles = s.topology.genus > 0 && s.topology.boundary_loops == 0;
  if (s.split && s.pieces == 1 && pieces.size() == 1 && (s.topology.kind == "closed" || closed_with_handles) &&
      options.flatten.method != "paper" && s.surface.faces.size() <= 200000) {
    try {
      // Genus 0: cut between the surface's two ends along its principal axis (a capsule's cap
      // centres: rings round one end are then cut once, by the seam, and close round the other
      // end). With handles the ends are not used (the loop system is the cut).
      const auto& v = s.surface.vertices;
      Vec3 c = Vec3::Zero();
      for (const auto& p : v) c += p;
      c /= static_cast<double>(v.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& p : v) cov += (p - c) * (p - c).transpose();
      const Vec3 axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
      double lo = kInf, hi = -kInf;
      for (const auto& p : v) {
        lo = std::min(lo, (p - c).dot(axis));
        hi = std::max(hi, (p - c).dot(axis));
      }
      // The end: among the vertices within 1 % of the extent of the extreme, the nearest to the axis.
      auto end = [&](double extreme) {
        int best = 0;
        double bd = kInf;
        for (int i = 0; i < static_cast<int>(v.size()); ++i) {
          const double x = (v[i] - c).dot(axis);
          if (std::abs(x - extreme) > 0.01 * (hi - lo)) continue;
          const double d = ((v[i] - c) - x * axis).squaredNorm();
          if (d < bd) {
            bd = d;
            best = i;
          }
        }
        return best;
      };
      Chart whole;
      whole.topology = s.topology;
      // With handles: cut along its loop system (round and along each handle), then into one
      // disk; the ends are for a genus-0 surface's seam.
      const CutResult cut =
          closed_with_handles ? CutToDisk(s.surface) : CutToDiskImpl(s.surface, std::make_pair(end(lo), end(hi)));
      whole.seams = static_cast<int>(cut.seams.size());
      whole.map = Flatten(cut.mesh, options.flatten, &whole.flatten);
      s.whole = std::move(whole);
    } catch (const Error& e) {
      log::Debug("closed surface not flattened whole ({})", e.what());
    }
  }
  for (const auto& c : s.charts) {
    log::Debug("surface chart: {} faces, kind {}, {} seams, flattening {}, sigma [{:.4f}, {:.4f}]",
               c.map.mesh().faces.size(), c.topology.kind, c.seams, c.flatten.method, c.flatten.sigma_min,
               c.flatten.sigma_max);
  }
  return s;
}

}  // namespace sweep::surface
