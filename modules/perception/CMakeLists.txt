# TSDF reconstruction, filters, segmentation and selection (paper section II-A).
# PCL is private and only used by src/pcl_reference.cc (the side-by-side reference for bench/).
find_package(MPI COMPONENTS C QUIET)  # some PCL/VTK setups need it before PCL (docs/design.md#facts)
find_package(PCL 1.13 QUIET COMPONENTS common kdtree search segmentation)
set(_pcl_libs "")
if(PCL_FOUND)
  set(_pcl_libs ${PCL_LIBRARIES})
endif()
sweep_add_module(NAME perception
  DEPS core geometry
  PRIVATE_LIBS ${_pcl_libs})
if(PCL_FOUND)
  target_include_directories(sweep_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(sweep_perception PRIVATE SWEEP_HAVE_PCL=1)
endif()
