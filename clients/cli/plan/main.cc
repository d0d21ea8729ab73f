// sweep-plan: the planning pipeline offline, in one process, no DDS.
#include "command.h"

int main(int argc, char** argv) {
  return sweep::cli::Main(argc, argv, "sweep-plan",
                          "sweep-plan: plan coverage inspection missions offline (no DDS).\n"
                          "Each subcommand prints JSON (docs/formats.md) on stdout; "
                          "exit codes: 0 ok, 2 bad input, 3 infeasible, 4 time limit, 1 internal.",
                          /*daemon_client=*/false);
}
