# Persistence of scans, scenes, surfaces, plans, trajectories and executions: SQLite in WAL
# mode for the index and documents, large blobs in files beside it written atomically.
find_package(SQLite3 REQUIRED)
sweep_add_module(NAME store
  DEPS core
  PRIVATE_LIBS SQLite::SQLite3)
