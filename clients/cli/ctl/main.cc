// sweepctl: the operator's client; every request goes to a running sweepd over DDS.
#include "command.h"

int main(int argc, char** argv) {
  return sweep::cli::Main(
      argc, argv, "sweepctl",
      "sweepctl: talk to the sweep planning daemon (sweepd) of a robot over DDS.\n"
      "Global flags come before the subcommand, e.g. `sweepctl --robot robot2 --json status`.\n"
      "The domain comes from --domain, else SWEEP_DOMAIN, else 0; CYCLONEDDS_URI selects the\n"
      "network profile. With --keystore DIR --enclave NAME (or SWEEP_KEYSTORE, SWEEP_ENCLAVE) it\n"
      "runs under DDS Security (scripts/sweep-keys makes the keystore).\n"
      "Exit codes: 0 ok, 2 bad input, 3 infeasible, 4 time limit/cancelled, 5 daemon unreachable,\n"
      "6 not allowed by the enclave's permissions, 1 internal.",
      /*daemon_client=*/true);
}
