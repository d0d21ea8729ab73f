# DDS handles, QoS, request/reply, actions, chunked upload, idl <-> domain conversions.
# Cyclone DDS and the generated IDL types are private: no DDS type in a public header.
sweep_add_module(NAME transport
  DEPS core geometry
  PRIVATE_LIBS sweep::idl)
