# Surface model: clean-up, orientation, cutting into disks, point-cloud meshing, flattening.
# CGAL (Surface_mesh_parameterization, Delaunay_triangulation_2) is private and confined to
# src/cgal_backend.cc because its headers are slow to compile.
find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
sweep_add_module(NAME surface
  DEPS core geometry
  PRIVATE_LIBS CGAL::CGAL)
target_compile_definitions(sweep_surface PRIVATE CGAL_EIGEN3_ENABLED)
