#pragma once
// systemd integration: sd_notify READY/WATCHDOG/STOPPING/STATUS (no-ops outside systemd,
// i.e. when NOTIFY_SOCKET is unset), and signal handling for a clean drain on SIGTERM.

#include <chrono>
#include <string>

namespace sweep::daemon {

void NotifyReady(const std::string& status);
void NotifyStatus(const std::string& status);
void NotifyWatchdog();
void NotifyStopping();
/// The watchdog interval systemd asked for (WatchdogSec), zero when none.
std::chrono::microseconds WatchdogInterval();

/// Blocks SIGTERM, SIGINT and SIGHUP in this thread; call before any thread (and the DDS
/// participant) is created so that only WaitForSignal sees them.
void BlockTerminationSignals();
/// Waits up to `timeout` for a blocked termination signal; returns it, or 0 on timeout.
int WaitForSignal(std::chrono::milliseconds timeout);

}  // namespace sweep::daemon
