# Fuzz targets (README.md here), each registered as `fuzz_replay_<name>`: every input of
# corpus/<name>/ once (labels unit, fuzz). The gcc build links them with replay_main.cc; the
# clang sanitizer build of scripts/sanitize and scripts/fuzz (SWEEP_FUZZ=ON) with libFuzzer.
function(sweep_add_fuzz NAME SOURCE)
  cmake_parse_arguments(F "" "" "LIBS;DEFS;INCLUDES;EXTRA_SOURCES" ${ARGN})
  set(t fuzz_${NAME})
  if(SWEEP_FUZZ)
    add_executable(${t} ${SOURCE} ${F_EXTRA_SOURCES})
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${t} ${SOURCE} ${F_EXTRA_SOURCES} replay_main.cc)
  endif()
  target_link_libraries(${t} PRIVATE ${F_LIBS})
  target_compile_definitions(${t} PRIVATE ${F_DEFS})
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${F_INCLUDES})
  sweep_set_warnings(${t})
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  if(SWEEP_FUZZ)  # libFuzzer's main: -runs=0 runs every corpus input once and exits
    add_test(NAME fuzz_replay_${NAME}
             COMMAND ${t} -runs=0 -rss_limit_mb=4096 -timeout=60 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${NAME})
  else()
    add_test(NAME fuzz_replay_${NAME} COMMAND ${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${NAME})
  endif()
  set_tests_properties(fuzz_replay_${NAME} PROPERTIES LABELS "unit;fuzz" TIMEOUT 600)
endfunction()

sweep_add_fuzz(pcd fuzz_cloud.cc LIBS sweep::geometry DEFS SWEEP_FUZZ_EXT="pcd")
sweep_add_fuzz(ply fuzz_cloud.cc LIBS sweep::geometry DEFS SWEEP_FUZZ_EXT="ply")
sweep_add_fuzz(obj fuzz_mesh.cc LIBS sweep::geometry DEFS SWEEP_FUZZ_EXT="obj")
sweep_add_fuzz(stl fuzz_mesh.cc LIBS sweep::geometry DEFS SWEEP_FUZZ_EXT="stl")
sweep_add_fuzz(png fuzz_png.cc LIBS sweep::geometry)
sweep_add_fuzz(bundle fuzz_bundle.cc LIBS sweep::planner sweep::transport)
sweep_add_fuzz(upload fuzz_upload.cc LIBS sweep::transport
               INCLUDES ${PROJECT_SOURCE_DIR}/modules/transport/src)
foreach(kind scene mission mission_result path trajectory perception)
  sweep_add_fuzz(json_${kind} fuzz_json.cc LIBS sweep::planner DEFS SWEEP_FUZZ_JSON="${kind}")
endforeach()
sweep_add_fuzz(urdf fuzz_urdf.cc LIBS sweep::planner sweep::robot)
if(TARGET sweep_daemon_common)
  sweep_add_fuzz(sweepd_config fuzz_sweepd_config.cc LIBS sweep_daemon_common
                 EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/daemon/sweepd/config.cc
                 INCLUDES ${PROJECT_SOURCE_DIR}/daemon/sweepd)
  sweep_add_fuzz(bridge_config fuzz_bridge_config.cc
                 LIBS sweep_daemon_common sweep::transport sweep::bridge sweep::planner
                 EXTRA_SOURCES ${PROJECT_SOURCE_DIR}/daemon/bridge/config.cc
                               ${PROJECT_SOURCE_DIR}/daemon/bridge/ros2_backend.cc
                 INCLUDES ${PROJECT_SOURCE_DIR}/daemon/bridge
                 DEFS SWEEP_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
