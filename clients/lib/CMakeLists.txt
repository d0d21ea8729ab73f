# sweep::client is built once the transport module exists (see clients/lib/src).
if(TARGET sweep::transport)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
  add_library(sweep_client STATIC ${_srcs})
  add_library(sweep::client ALIAS sweep_client)
  target_include_directories(sweep_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(sweep_client PUBLIC sweep::transport)
  sweep_set_warnings(sweep_client)
endif()
