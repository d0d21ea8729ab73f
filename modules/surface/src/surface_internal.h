#pragma once
// Internals shared by the surface module's .cc files (not installed).

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::surface {

/// Key of the undirected edge (a, b): the smaller index in the high 32 bits.
inline std::uint64_t EdgeKey(int a, int b) {
  const auto lo = static_cast<std::uint32_t>(a < b ? a : b);
  const auto hi = static_cast<std::uint32_t>(a < b ? b : a);
  return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

/// Undirected edge -> incident faces.
struct EdgeFaces {
  explicit EdgeFaces(const geometry::TriangleMesh& m);
  const std::vector<int>& Of(int a, int b) const;
  std::unordered_map<std::uint64_t, std::vector<int>> map;
};

/// CGAL LSCM (Levy et al., "Least Squares Conformal Maps", SIGGRAPH 2002) of a disk mesh
/// through CGAL::Surface_mesh_parameterization. Returns false with `error` set on failure.
bool LscmParameterize(const geometry::TriangleMesh& disk, std::vector<geometry::Vec2>* uv, std::string* error);

/// Delaunay triangulation of 2D points (CGAL::Delaunay_triangulation_2), counter-clockwise.
std::vector<std::array<int, 3>> Delaunay2(const std::vector<geometry::Vec2>& points);

/// Advancing-front surface reconstruction of 3D points (CGAL, Cohen-Steiner and Da, "A greedy
/// Delaunay-based surface reconstruction algorithm", 2004): an orientable manifold with
/// boundary through the points, faces consistently oriented. Indices into `points`.
std::vector<std::array<int, 3>> AdvancingFront(const std::vector<geometry::Vec3>& points);

}  // namespace sweep::surface
