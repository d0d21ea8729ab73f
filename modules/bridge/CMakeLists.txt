# The hardware bridge's algorithmic core: the RobotBackend interface, the kinematic simulator
# backend and the fixed-rate streaming loop. No DDS here: daemon/bridge wires it to transport.
sweep_add_module(NAME bridge
  DEPS core geometry robot motion)
