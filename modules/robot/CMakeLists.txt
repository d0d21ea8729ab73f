# Robot model from URDF (urdfdom private), forward kinematics, Jacobians, limits, collision spheres.
find_package(urdfdom REQUIRED)
sweep_add_module(NAME robot
  DEPS core geometry
  PRIVATE_LIBS urdfdom::urdfdom_model)
