# Tests that cross modules: the real daemon and client over DDS on a private loopback domain.
if(TARGET sweep::client AND TARGET sweepd)
  sweep_add_test(NAME daemon_integration_test
    SOURCES daemon_integration_test.cc
    LIBS sweep::client sweep::transport sweep::core
    LABELS integration TIMEOUT 300)
  add_dependencies(daemon_integration_test sweepd sweepctl sweep-bridge)
endif()
