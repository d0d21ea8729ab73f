# The JSON documents of docs/formats.md that cross process boundaries, each reader and writer
# beside the type it reads (sweep.trajectory.v1 and sweep.bridge_result.v1 so far; the rest are
# still in planner, issue 17),
# so that sweep-bridge reads trajectories without linking the planning stack.
sweep_add_module(NAME contracts
  DEPS core geometry robot motion)
