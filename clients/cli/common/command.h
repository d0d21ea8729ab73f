#pragma once
// Subcommand registry shared by sweep-plan and sweepctl: each subcommand lives in its own
// .cc file and registers itself, so adding one never edits a shared file.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace sweep::cli {

/// What a registered subcommand returns to main: its CLI11 node and the function that runs
/// it after parsing (returns the process exit code, docs/interfaces.md#exit-codes).
struct Registered {
  CLI::App* sub = nullptr;
  std::function<int()> run;
};

/// Global options every subcommand can read (filled by main before run()).
struct GlobalOptions {
  bool json = false;
  int domain = -1;             ///< -1: from config / SWEEP_DOMAIN
  std::string robot = "robot1";
  double timeout_s = 10.0;
  std::string config;
  std::string keystore;        ///< DDS Security keystore ("" = SWEEP_KEYSTORE)
  std::string enclave;         ///< enclave to run as ("" = SWEEP_ENCLAVE)
};

using Registrar = std::function<Registered(CLI::App& root, const GlobalOptions& globals)>;

/// One registry per executable; `order` sorts --help.
std::vector<std::pair<int, Registrar>>& Registry();
bool Register(int order, Registrar r);

/// Runs main for an executable: parses, dispatches, maps exceptions to exit codes.
int Main(int argc, char** argv, const std::string& name, const std::string& description,
         bool daemon_client);

}  // namespace sweep::cli
