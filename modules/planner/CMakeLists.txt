# The stages wired into one pipeline; plain C++, no DDS. Also the JSON formats of
# docs/formats.md not yet moved to contracts, so that sweepctl and sweep-plan print exactly the
# same documents.
sweep_add_module(NAME planner
  DEPS core geometry robot perception surface coverage mission motion contracts)
