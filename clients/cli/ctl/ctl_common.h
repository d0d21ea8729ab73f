#pragma once
// Shared by the sweepctl subcommands: the client from the global flags, failures to exit codes.
#include <iostream>
#include <functional>
#include <thread>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.h"
#include "sweep/client/client.h"
#include "sweep/core/expected.h"

namespace sweep::cli {

inline std::unique_ptr<client::Client> MakeClient(const GlobalOptions& g) {
  client::Options o;
  o.domain = g.domain;
  o.robot = g.robot;
  o.timeout_s = g.timeout_s;
  o.keystore = g.keystore;
  o.enclave = g.enclave;
  return std::make_unique<client::Client>(o);
}

/// Ctrl-C while a job runs: the first one cancels the goal on the daemon (which stops the
/// job and answers kCancelled), a second one exits at once.
CancelToken& InterruptToken();
void InstallInterruptHandler();

/// Options of a job call with a progress line on stderr (a terminal: one updating line;
/// otherwise a line every few seconds) and Ctrl-C wired to cancel.
transport::JobOptions JobOptionsWithProgress(const GlobalOptions& g, const std::string& what,
                                             double timeout_s);

/// Prints a document reply: --json the document itself, else `human(doc)`.
int PrintDocument(const GlobalOptions& g, const Expected<transport::Document>& doc,
                  const std::function<void(const nlohmann::json&)>& human);

/// Prints "sweepctl: <status>: <message>" and returns the contract's exit code.
inline int Fail(const Failure& f) {
  std::cerr << "sweepctl: " << ToString(f.status) << ": " << f.message << "\n";
  return ExitCode(f.status);
}

}  // namespace sweep::cli
