find_package(CLI11 REQUIRED)

# Shared CLI plumbing (registry, exit codes, JSON printing).
file(GLOB _common CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cc)
add_library(sweep_cli_common STATIC ${_common})
target_include_directories(sweep_cli_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(sweep_cli_common PUBLIC CLI11::CLI11 sweep::core)
sweep_set_warnings(sweep_cli_common)

# sweep-plan: the algorithms offline, one file per subcommand under plan/.
file(GLOB _plan CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plan/*.cc)
add_executable(sweep-plan ${_plan})
target_link_libraries(sweep-plan PRIVATE sweep_cli_common)
foreach(m planner)
  if(TARGET sweep::${m})
    target_link_libraries(sweep-plan PRIVATE sweep::${m})
  endif()
endforeach()
sweep_set_warnings(sweep-plan)

# sweepctl: every request goes to sweepd over DDS, one file per subcommand under ctl/.
if(TARGET sweep::client)
  file(GLOB _ctl CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ctl/*.cc)
  add_executable(sweepctl ${_ctl})
  target_link_libraries(sweepctl PRIVATE sweep_cli_common sweep::client sweep::planner)
  sweep_set_warnings(sweepctl)
  install(TARGETS sweepctl RUNTIME DESTINATION bin)
endif()
install(TARGETS sweep-plan RUNTIME DESTINATION bin)
