#pragma once
// Internals shared by the coverage module's path planners (not installed): routing inside the
// flattened boundary and the final mapping of a 2D station list to the 3D path.

#include <limits>
#include <utility>
#include <vector>

#include "sweep/coverage/coverage.h"
#include "sweep/core/graph.h"
#include "sweep/geometry/polygon.h"
#include "sweep/geometry/surface_map.h"

namespace sweep::coverage::internal {

using geometry::Polygon2;
using geometry::SurfaceMap;

/// Douglas-Peucker on a closed ring (rings of at most 8 points are returned as they are).
std::vector<Vec2> Simplify(const std::vector<Vec2>& ring, double tol);

// Shortest paths inside a polygon through a (lazily evaluated) visibility graph of its
// vertices, nudged slightly inwards.
class Router {
 public:
  Router(const Polygon2& poly, double simplify_tol, double nudge) : poly_(poly) {
    auto add_ring = [&](const std::vector<Vec2>& ring) {
      const auto r = Simplify(ring, simplify_tol);
      for (std::size_t i = 0; i < r.size(); ++i) {
        const Vec2& a = r[(i + r.size() - 1) % r.size()];
        const Vec2& v = r[i];
        const Vec2& b = r[(i + 1) % r.size()];
        const Vec2 e1 = (v - a).normalized(), e2 = (b - v).normalized();
        const Vec2 n1(-e1.y(), e1.x()), n2(-e2.y(), e2.x());  // left normals: the polygon's interior
        Vec2 d = n1 + n2;
        if (d.norm() < 1e-9) d = n1;
        const Vec2 q = v + nudge * d.normalized();
        if (geometry::Inside(poly_, q)) nodes_.push_back(q);
      }
    };
    add_ring(poly.outer);
    for (const auto& h : poly.holes) add_ring(h);
  }

  std::vector<Vec2> Route(const Vec2& a, const Vec2& b) const {
    if (geometry::SegmentInside(poly_, a, b)) return {a, b};
    // Dijkstra over {a, nodes, b} with visibility computed on demand.
    std::vector<Vec2> pts = nodes_;
    pts.push_back(a);
    pts.push_back(b);
    const int n = static_cast<int>(pts.size());
    const int src = n - 2, dst = n - 1;
    const graph::ShortestPaths sp = graph::Dijkstra(
        pts.size(), {src},
        [&](int v, auto&& relax) {
          for (int w = 0; w < n; ++w) relax(w, (pts[v] - pts[w]).norm(), [&] { return Visible(pts, v, w, src); });
        },
        [&](int v, double) { return v == dst; });
    if (sp.reached != dst) return {a, b};  // no route found (numerical corner case): go straight, clamped later
    std::vector<Vec2> path;
    for (const int v : sp.PathTo(dst)) path.push_back(pts[v]);
    return path;
  }

 private:
  // Node-node visibility is the same for every route: memoised (0 unknown, 1 yes, 2 no) when
  // the node count allows an n x n table; a or b (index >= src) are checked every time.
  bool Visible(const std::vector<Vec2>& pts, int v, int w, int src) const {
    if (v >= src || w >= src || nodes_.size() > 6000) return geometry::SegmentInside(poly_, pts[v], pts[w]);
    const std::size_t n = nodes_.size();
    if (visible_.empty()) visible_.assign(n * n, 0);
    // Ordered (v, w): SegmentInside is not exactly symmetric at its tolerances.
    signed char& c = visible_[static_cast<std::size_t>(v) * n + static_cast<std::size_t>(w)];
    if (c == 0) c = geometry::SegmentInside(poly_, pts[v], pts[w]) ? 1 : 2;
    return c == 1;
  }
  const Polygon2& poly_;
  std::vector<Vec2> nodes_;
  mutable std::vector<signed char> visible_;
};

/// One station of a path in the plane: `lane` >= 0 on a lane, -1 on a connection; corners are
/// kept by the 3D resampling.
struct PathStation {
  Vec2 uv;
  int lane;
  bool corner;
};

/// A path variant with the paper measure's lanes (2D and 3D) and neighbouring lane pairs.
struct Built {
  SweepVariant variant;
  std::vector<std::vector<Vec3>> lanes3d;
  std::vector<std::vector<Vec2>> lanes2d;
  std::vector<std::pair<int, int>> adjacent;
};

/// Densifies the stations in the plane (<= w/8 in 3D), maps them to the surface and resamples
/// in 3D to at most max_step_fraction x w between waypoints (corners and lane changes kept).
/// The variant's points and length are set; its name and direction are the caller's.
Built FinishPath(const SurfaceMap& map, const std::vector<PathStation>& pts, std::vector<std::vector<Vec2>> lanes2d,
                 std::vector<std::pair<int, int>> adjacent, const SweepOptions& o, double sigma_max);

}  // namespace sweep::coverage::internal
