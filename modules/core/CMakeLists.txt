find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
sweep_add_module(NAME core
  PUBLIC_LIBS fmt::fmt
  PRIVATE_LIBS spdlog::spdlog)
# The one version number (the top-level project's): --version, the status reply, the packages.
set_source_files_properties(src/version.cc PROPERTIES COMPILE_DEFINITIONS "SWEEP_VERSION=\"${PROJECT_VERSION}\"")
