#pragma once
// Shared by the sweepctl subcommands: the client from the global flags, failures to exit codes.
#include <iostream>
#include <memory>

#include "command.h"
#include "sweep/client/client.h"
#include "sweep/core/expected.h"

namespace sweep::cli {

inline std::unique_ptr<client::Client> MakeClient(const GlobalOptions& g) {
  client::Options o;
  o.domain = g.domain;
  o.robot = g.robot;
  o.timeout_s = g.timeout_s;
  return std::make_unique<client::Client>(o);
}

/// Prints "sweepctl: <status>: <message>" and returns the contract's exit code.
inline int Fail(const Failure& f) {
  std::cerr << "sweepctl: " << ToString(f.status) << ": " << f.message << "\n";
  return ExitCode(f.status);
}

}  // namespace sweep::cli
