# sweep_add_module(NAME <m> [DEPS <sweep modules>...] [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
#
# One library per folder under modules/: include/sweep/<m>/*.h, src/*.cc, test/*_test.cc.
# DEPS lists the sweep modules this one includes directly (the layer check reads it).
# PRIVATE_LIBS keeps heavy libraries out of the public interface (docs/design.md#layers).
function(sweep_add_module)
  cmake_parse_arguments(M "" "NAME" "DEPS;PUBLIC_LIBS;PRIVATE_LIBS;TEST_LIBS" ${ARGN})
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
  add_library(sweep_${M_NAME} STATIC ${_srcs})
  add_library(sweep::${M_NAME} ALIAS sweep_${M_NAME})
  target_include_directories(sweep_${M_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  set(_deps "")
  foreach(d IN LISTS M_DEPS)
    # While the project is being built up, a listed module whose folder does not exist yet is
    # skipped; once the folder exists its target must exist too (layer order guarantees it).
    if(EXISTS ${PROJECT_SOURCE_DIR}/modules/${d}/CMakeLists.txt)
      list(APPEND _deps sweep::${d})
    endif()
  endforeach()
  target_link_libraries(sweep_${M_NAME} PUBLIC ${_deps} ${M_PUBLIC_LIBS} PRIVATE ${M_PRIVATE_LIBS})
  sweep_set_warnings(sweep_${M_NAME})
  if(SWEEP_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test)
    file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cc)
    if(_tests)
      sweep_add_test(NAME ${M_NAME}_test SOURCES ${_tests}
                     LIBS sweep::${M_NAME} ${M_TEST_LIBS} LABELS unit)
    endif()
  endif()
endfunction()

function(sweep_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter -Wno-missing-field-initializers)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(SWEEP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# sweep_add_test(NAME <n> SOURCES ... [LIBS ...] [LABELS unit|integration|slow] [TIMEOUT s])
function(sweep_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  # Bounds that tests put on time (a time limit honoured, a refusal that must not hang) are
  # multiplied by SWEEP_TIME_SCALE: sanitizers slow the code 2-5x.
  # A test's ctest TIMEOUT is raised 3x for the same reason (a TIMEOUT property wins over
  # ctest --timeout, so it must be scaled here).
  if(SWEEP_SANITIZE)
    set(_scale 5)
    math(EXPR T_TIMEOUT "${T_TIMEOUT} * 3")
  else()
    set(_scale 1)
  endif()
  target_compile_definitions(${T_NAME} PRIVATE
    SWEEP_TIME_SCALE=${_scale}
    SWEEP_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
    SWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SWEEP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  sweep_set_warnings(${T_NAME})
  gtest_discover_tests(${T_NAME}
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
    DISCOVERY_TIMEOUT 60)
endfunction()
