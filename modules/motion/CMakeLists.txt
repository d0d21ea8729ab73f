# Whole-body motion: one-step IK (paper eq. 10-11), trajectory optimisation (eq. 12-14),
# transits between surfaces, collision checks. Ipopt is private to this module (src/ipopt_ik.cc).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
sweep_add_module(NAME motion
  DEPS core geometry robot
  PRIVATE_LIBS PkgConfig::IPOPT)
