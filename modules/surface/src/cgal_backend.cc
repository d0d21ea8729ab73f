// The only file of the project that includes CGAL (slow headers): LSCM parameterisation and
// the 2D Delaunay triangulation and the advancing-front surface reconstruction.

#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_parameterization/Error_code.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Two_vertices_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include "surface_internal.h"

namespace sweep::surface {
namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point2 = Kernel::Point_2;
using Point3 = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point3>;
using VertexD = boost::graph_traits<Mesh>::vertex_descriptor;
using HalfedgeD = boost::graph_traits<Mesh>::halfedge_descriptor;
namespace SMP = CGAL::Surface_mesh_parameterization;
}  // namespace

bool LscmParameterize(const geometry::TriangleMesh& disk, std::vector<geometry::Vec2>* uv, std::string* error) {
  Mesh sm;
  std::vector<VertexD> vd;
  vd.reserve(disk.vertices.size());
  for (const auto& v : disk.vertices) vd.push_back(sm.add_vertex(Point3(v.x(), v.y(), v.z())));
  for (std::size_t f = 0; f < disk.faces.size(); ++f) {
    const auto& t = disk.faces[f];
    if (sm.add_face(vd[t[0]], vd[t[1]], vd[t[2]]) == Mesh::null_face()) {
      *error = "CGAL Surface_mesh rejected face " + std::to_string(f) + " (non-manifold or inconsistent orientation)";
      return false;
    }
  }
  const HalfedgeD bhd = CGAL::Polygon_mesh_processing::longest_border(sm).first;
  if (bhd == Mesh::null_halfedge()) {
    *error = "mesh has no border (not a disk)";
    return false;
  }
  auto uv_map = sm.add_property_map<VertexD, Point2>("v:uv").first;
  using Border = SMP::Two_vertices_parameterizer_3<Mesh>;
  using Param = SMP::LSCM_parameterizer_3<Mesh, Border>;
  const SMP::Error_code err = SMP::parameterize(sm, Param(), bhd, uv_map);
  if (err != SMP::OK) {
    *error = std::string("CGAL LSCM failed: ") + SMP::get_error_message(err);
    return false;
  }
  uv->resize(disk.vertices.size());
  for (std::size_t i = 0; i < vd.size(); ++i) {
    const Point2& p = get(uv_map, vd[i]);
    (*uv)[i] = geometry::Vec2(p.x(), p.y());
  }
  return true;
}

std::vector<std::array<int, 3>> Delaunay2(const std::vector<geometry::Vec2>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
  using Tds = CGAL::Triangulation_data_structure_2<Vb>;
  using Dt = CGAL::Delaunay_triangulation_2<K, Tds>;
  std::vector<std::pair<K::Point_2, int>> pts;
  pts.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) pts.emplace_back(K::Point_2(points[i].x(), points[i].y()), static_cast<int>(i));
  Dt dt;
  dt.insert(pts.begin(), pts.end());
  std::vector<std::array<int, 3>> out;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    out.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  }
  return out;
}

std::vector<std::array<int, 3>> AdvancingFront(const std::vector<geometry::Vec3>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<K::Point_3> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  std::vector<std::array<std::size_t, 3>> facets;
  CGAL::advancing_front_surface_reconstruction(pts.begin(), pts.end(), std::back_inserter(facets));
  std::vector<std::array<int, 3>> out;
  out.reserve(facets.size());
  for (const auto& f : facets) out.push_back({static_cast<int>(f[0]), static_cast<int>(f[1]), static_cast<int>(f[2])});
  return out;
}

}  // namespace sweep::surface
