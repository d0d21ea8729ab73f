#include "command.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/core/status.h"
#include "sweep/core/version.h"

namespace sweep::cli {

std::vector<std::pair<int, Registrar>>& Registry() {
  static std::vector<std::pair<int, Registrar>> r;
  return r;
}

bool Register(int order, Registrar r) {
  Registry().emplace_back(order, std::move(r));
  return true;
}

int Main(int argc, char** argv, const std::string& name, const std::string& description,
         bool daemon_client) {
  CLI::App app{description, name};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(Version()));
  GlobalOptions globals;
  std::string log_level = "warn";
  app.add_flag("--json", globals.json, "Print one JSON document on stdout");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off")
      ->capture_default_str();
  if (daemon_client) {
    app.add_option("--domain", globals.domain,
                   "DDS domain id (default: SWEEP_DOMAIN, else 0)");
    app.add_option("--robot", globals.robot, "Robot id of the daemon to talk to")
        ->capture_default_str();
    app.add_option("--timeout", globals.timeout_s, "Seconds to wait for the daemon")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    app.add_option("--keystore", globals.keystore,
                   "DDS Security keystore made by scripts/sweep-keys (default: SWEEP_KEYSTORE)");
    app.add_option("--enclave", globals.enclave,
                   "Enclave to run as, /sweep/operator or /sweep/viewer (default: SWEEP_ENCLAVE)");
  }
  auto& reg = Registry();
  std::stable_sort(reg.begin(), reg.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Registered> subs;
  for (auto& [order, r] : reg) subs.push_back(r(app, globals));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    log::Init(name, log::ParseLevel(log_level));
    for (auto& s : subs)
      if (s.sub && s.sub->parsed()) return s.run();
    std::cerr << name << ": no subcommand given (see --help)\n";
    return 2;
  } catch (const Error& e) {
    std::cerr << name << ": " << ToString(e.status()) << ": " << e.what() << "\n";
    return ExitCode(e.status());
  } catch (const std::exception& e) {
    std::cerr << name << ": internal error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace sweep::cli
