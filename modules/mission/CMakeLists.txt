# Mission sequencing over abstract sites and variants (solver-neutral, no geometry types).
# CBC (coinor-libcbc-dev) is private: it never appears in the public headers.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SWEEP_CBC REQUIRED IMPORTED_TARGET cbc osi-clp)
sweep_add_module(NAME mission
  DEPS core
  PRIVATE_LIBS PkgConfig::SWEEP_CBC)
