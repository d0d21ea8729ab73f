# The wire contract: IDL -> C types with idlc (package cyclonedds-tools), one static library.
find_package(CycloneDDS REQUIRED)
file(GLOB _idl CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sweep/v1/*.idl)
idlc_generate(TARGET sweep_idl_gen FILES ${_idl}
  BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}
  DEFAULT_EXTENSIBILITY final)
add_library(sweep_idl INTERFACE)
target_link_libraries(sweep_idl INTERFACE sweep_idl_gen CycloneDDS::ddsc)
add_library(sweep::idl ALIAS sweep_idl)
