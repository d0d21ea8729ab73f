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

# The ROS 2 messages of the ros2 backend (docs/interfaces.md#ros2): private to transport and to
# the test robot (tests/fake_robot), which speak them over plain Cyclone DDS.
idlc_generate(TARGET sweep_ros2_idl_gen FILES ${CMAKE_CURRENT_SOURCE_DIR}/ros2/ros2_interfaces.idl
  BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}
  DEFAULT_EXTENSIBILITY final)
add_library(sweep_ros2_idl INTERFACE)
target_link_libraries(sweep_ros2_idl INTERFACE sweep_ros2_idl_gen CycloneDDS::ddsc)
add_library(sweep::ros2_idl ALIAS sweep_ros2_idl)
