# Tests that cross modules: the real daemon and client over DDS on a private loopback domain.
find_package(nlohmann_json 3 REQUIRED)
if(TARGET sweep::client AND TARGET sweepd)
  sweep_add_test(NAME daemon_integration_test
    SOURCES daemon_integration_test.cc
    LIBS sweep::client sweep::transport sweep::core
    LABELS integration TIMEOUT 300)
  add_dependencies(daemon_integration_test sweepd sweepctl sweep-bridge)
endif()
if(TARGET sweepd AND TARGET sweep-plan AND TARGET sweepctl)
  sweep_add_test(NAME pipeline_integration_test
    SOURCES pipeline_integration_test.cc
    LIBS sweep::core nlohmann_json::nlohmann_json
    LABELS integration TIMEOUT 1200)
  add_dependencies(pipeline_integration_test sweepd sweepctl sweep-plan sweep-bridge)
  # The pipeline once more under DDS Security (every process in its enclave): scan to trajectory,
  # execution with the e-stop, and bad requests (the TUM run is left to the plain pass: 3 min).
  add_test(NAME PipelineTest.Secured
    COMMAND pipeline_integration_test
      "--gtest_filter=PipelineTest.ScanToTrajectoryThroughTheDaemon:PipelineTest.ExecuteThroughTheBridgeMeasuresPerformedCoverageAndObeysTheEstop:PipelineTest.BadRequestsGetClearErrorsAndTheDaemonKeepsServing:PipelineTest.SweepctlPrintsWhatSweepPlanPrints")
  set_tests_properties(PipelineTest.Secured PROPERTIES
    ENVIRONMENT "SWEEP_IT_SECURE=1" LABELS integration TIMEOUT 1200)
  # Random field values in every request through the real sweepd (the hardening issue).
  sweep_add_test(NAME request_fuzz_test
    SOURCES request_fuzz_test.cc
    LIBS sweep::client sweep::transport sweep::core nlohmann_json::nlohmann_json
    LABELS integration TIMEOUT 900)
  add_dependencies(request_fuzz_test sweepd sweepctl sweep-plan)
endif()

# sweep-fake-robot: a ROS 2 robot on DDS (plain Cyclone C API + the ROS 2 message types) for the
# ros2 backend's integration tests and bench; not installed.
find_package(CLI11 REQUIRED)
add_executable(sweep-fake-robot fake_robot/main.cc)
target_link_libraries(sweep-fake-robot PRIVATE sweep::ros2_idl CLI11::CLI11)
sweep_set_warnings(sweep-fake-robot)
if(TARGET sweepd AND TARGET sweepctl AND TARGET sweep-bridge)
  sweep_add_test(NAME execution_safety_test
    SOURCES execution_safety_test.cc
    LIBS sweep::core sweep::robot nlohmann_json::nlohmann_json
    LABELS integration TIMEOUT 300)
  add_dependencies(execution_safety_test sweepd sweepctl sweep-bridge sweep-fake-robot)
endif()
add_subdirectory(fuzz)

# DDS Security (docs/interfaces.md#security): a keystore from scripts/sweep-keys, secured daemons,
# sweepctl under each enclave and with broken identities; needs openssl (installed by install-deps).
if(TARGET sweepd AND TARGET sweepctl AND TARGET sweep-bridge)
  sweep_add_test(NAME security_test
    SOURCES security_test.cc
    LIBS sweep::core nlohmann_json::nlohmann_json
    LABELS integration TIMEOUT 300)
  add_dependencies(security_test sweepd sweepctl sweep-bridge)
endif()

# The hardened units as systemd-analyze judges them (security exposure and verify).
add_test(NAME systemd.units
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd/check_units.sh ${PROJECT_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(systemd.units PROPERTIES SKIP_RETURN_CODE 77 LABELS unit TIMEOUT 120)

# The Debian package: built by scripts/package (lintian clean), unpacked into a throwaway root,
# its installed sweepd serving its installed sweepctl (tests/packaging/check_package.sh).
if(TARGET sweepd AND TARGET sweepctl AND TARGET sweep-bridge AND TARGET sweep-plan)
  add_test(NAME packaging.deb
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/check_package.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(packaging.deb PROPERTIES SKIP_RETURN_CODE 77 LABELS integration TIMEOUT 300)
endif()
