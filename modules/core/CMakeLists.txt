find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
sweep_add_module(NAME core
  PUBLIC_LIBS fmt::fmt
  PRIVATE_LIBS spdlog::spdlog)
