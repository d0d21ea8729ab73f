# Benchmarks print one table (our figure beside the anchor's and the goal) and write JSON to
# argv[1] when given. They are not tests: run them with scripts/bench.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(b IN LISTS _benches)
  get_filename_component(_n ${b} NAME_WE)
  add_executable(${_n} ${b})
  target_link_libraries(${_n} PRIVATE sweep::planner)
  target_include_directories(${_n} PRIVATE ${PROJECT_SOURCE_DIR}/modules/planner/test)
  if(TARGET sweep::bridge AND _n MATCHES "^bridge_")
    target_link_libraries(${_n} PRIVATE sweep::bridge)
  endif()
  if(TARGET sweep::client AND _n MATCHES "^dds_")
    target_link_libraries(${_n} PRIVATE sweep::client sweep::transport)
  endif()
  target_compile_definitions(${_n} PRIVATE SWEEP_SHARED_DATA="${SWEEP_SHARED_DATA}"
                                           SWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                           SWEEP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  sweep_set_warnings(${_n})
endforeach()
