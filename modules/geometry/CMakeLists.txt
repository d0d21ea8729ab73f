find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(PNG REQUIRED)
sweep_add_module(NAME geometry
  DEPS core
  PUBLIC_LIBS Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_LIBS PNG::PNG)
