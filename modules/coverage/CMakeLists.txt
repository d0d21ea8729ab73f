# Coverage paths on a flattened surface (geometry::SurfaceMap) and the coverage measure.
sweep_add_module(NAME coverage
  DEPS core geometry)
