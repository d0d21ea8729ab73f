# The hardware bridge's algorithmic core: the RobotBackend interface, the kinematic simulator
# backend and the fixed-rate streaming loop. No DDS here: daemon/bridge wires it to transport.
sweep_add_module(NAME bridge
  DEPS core geometry robot motion)

# bench/CMakeLists.txt links its benchmarks against sweep::planner only (bridge sits above the
# planner layer); bench/bridge_bench.cc needs sweep::bridge too. Deferred to the end of the top
# directory, when the bench target exists.
if(SWEEP_BUILD_BENCH)
  cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL sweep_bridge_link_bench)
  function(sweep_bridge_link_bench)
    if(TARGET bridge_bench)
      target_link_libraries(bridge_bench PRIVATE sweep::bridge)
    endif()
  endfunction()
endif()
