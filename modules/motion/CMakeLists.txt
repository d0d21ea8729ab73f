# Whole-body motion: one-step IK (paper eq. 10-11), trajectory optimisation (eq. 12-14),
# transits between surfaces, the scene's distance field and clearance, collision checks.
# Ipopt (src/ipopt_ik.cc) and OMPL (src/ompl_transit.cc) are private to this module.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Debian's ompl.pc is broken (-L_link_dirs-NOTFOUND, -std=c++14): use the CMake config's
# variables through a target of our own, its headers as system headers.
find_package(ompl CONFIG REQUIRED)
if(NOT TARGET sweep_ompl)
  add_library(sweep_ompl INTERFACE)
  target_include_directories(sweep_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIR})
  target_link_libraries(sweep_ompl INTERFACE ${OMPL_LIBRARIES})
endif()
sweep_add_module(NAME motion
  DEPS core geometry robot
  PRIVATE_LIBS PkgConfig::IPOPT sweep_ompl)
