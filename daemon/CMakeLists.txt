# sweepd and sweep-bridge: thin mains and request handlers over the modules.
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

file(GLOB _common CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cc)
add_library(sweep_daemon_common STATIC ${_common})
target_include_directories(sweep_daemon_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(sweep_daemon_common PUBLIC sweep::core yaml-cpp PkgConfig::SYSTEMD)
sweep_set_warnings(sweep_daemon_common)

file(GLOB _sweepd CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sweepd/*.cc)
add_executable(sweepd ${_sweepd})
target_link_libraries(sweepd PRIVATE sweep_daemon_common sweep::transport sweep::store sweep::planner)
sweep_set_warnings(sweepd)

file(GLOB _bridge CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bridge/*.cc)
add_executable(sweep-bridge ${_bridge})
target_link_libraries(sweep-bridge PRIVATE sweep_daemon_common sweep::transport sweep::bridge sweep::contracts)
sweep_set_warnings(sweep-bridge)

install(TARGETS sweepd sweep-bridge RUNTIME DESTINATION bin)
