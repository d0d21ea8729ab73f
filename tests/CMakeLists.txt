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
    LABELS integration TIMEOUT 600)
  add_dependencies(pipeline_integration_test sweepd sweepctl sweep-plan sweep-bridge)
endif()
