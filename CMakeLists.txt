cmake_minimum_required(VERSION 3.22)
project(sweep VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Multi-surface coverage planning for mobile manipulators over DDS")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SWEEP_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SWEEP_BUILD_TESTS "Build the tests" ON)
option(SWEEP_BUILD_BENCH "Build the benchmarks" ON)

# Sanitizer builds (scripts/sanitize, CI): e.g. -DSWEEP_SANITIZE=address,undefined. Every
# finding aborts (-fno-sanitize-recover), so a test that trips one fails.
set(SWEEP_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list (empty: none)")
# Fuzzing builds (scripts/fuzz, clang only): the libFuzzer targets of tests/fuzz link with
# -fsanitize=fuzzer; everything else is instrumented with fuzzer-no-link.
option(SWEEP_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(SWEEP_SANITIZE)
  add_compile_options(-fsanitize=${SWEEP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SWEEP_SANITIZE})
endif()
if(SWEEP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SWEEP_FUZZ needs clang (CXX=clang++-14); scripts/fuzz sets it up")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SweepModule)

if(SWEEP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Where tests find the real, external data (never copied into the project).
set(SWEEP_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "External test data")

# The wire contract (generated C types), used by transport only.
add_subdirectory(idl)

# Modules in layer order (docs/design.md#layers). A module folder that does not exist yet is skipped.
set(SWEEP_MODULES core geometry robot perception surface coverage mission motion contracts planner
                  store transport bridge)
foreach(m IN LISTS SWEEP_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/modules/${m}/CMakeLists.txt)
    add_subdirectory(modules/${m})
  endif()
endforeach()

foreach(d daemon clients tests bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    if(d STREQUAL "bench" AND NOT SWEEP_BUILD_BENCH)
      continue()
    endif()
    if(d STREQUAL "tests" AND NOT SWEEP_BUILD_TESTS)
      continue()
    endif()
    add_subdirectory(${d})
  endif()
endforeach()

# The layer check: fails the build when an include breaks the layering of docs/design.md#layers.
add_custom_target(layer_check ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/LayerCheck.cmake
  COMMENT "Checking module layering"
  VERBATIM)

install(DIRECTORY config/ DESTINATION share/sweep/config)
install(DIRECTORY systemd/ DESTINATION share/sweep/systemd)
