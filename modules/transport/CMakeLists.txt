# DDS handles, QoS, request/reply, actions, chunked upload, idl <-> domain conversions.
# Cyclone DDS and the generated IDL types are private: no DDS type in a public header.
sweep_add_module(NAME transport
  DEPS core geometry
  PRIVATE_LIBS sweep::idl sweep::ros2_idl)
if(TARGET transport_test)
  # The tests reach the private conversions and spool directly.
  target_include_directories(transport_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(transport_test PRIVATE sweep::idl sweep::ros2_idl)
endif()
# The security module reads the signed documents itself to say which one is wrong.
find_package(OpenSSL REQUIRED)
target_link_libraries(sweep_transport PRIVATE OpenSSL::Crypto)
