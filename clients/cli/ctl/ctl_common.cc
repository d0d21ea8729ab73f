#include "ctl_common.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <csignal>

namespace sweep::cli {

CancelToken& InterruptToken() {
  static CancelToken t;
  return t;
}

namespace {
std::atomic<int> g_interrupts{0};
extern "C" void OnInterrupt(int) {
  if (g_interrupts.fetch_add(1) >= 1) ::_exit(130);
  InterruptToken().Cancel();
  const char msg[] = "\nsweepctl: cancelling (Ctrl-C again to leave at once)\n";
  (void)!::write(2, msg, sizeof(msg) - 1);
}
}  // namespace

void InstallInterruptHandler() {
  (void)InterruptToken();
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
}

transport::JobOptions JobOptionsWithProgress(const GlobalOptions& g, const std::string& what,
                                             double timeout_s) {
  InstallInterruptHandler();
  transport::JobOptions o;
  o.timeout_s = timeout_s;
  o.cancel = InterruptToken();
  const bool tty = ::isatty(2) == 1;
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  o.feedback = [what, tty, last, quiet = g.json && !tty](const transport::ProgressUpdate& u) {
    if (quiet) return;
    const auto now = std::chrono::steady_clock::now();
    if (!tty && now - *last < std::chrono::seconds(3)) return;
    *last = now;
    std::string line = fmt::format("{}: {:.1f} s", what, u.elapsed_s);
    if (u.progress >= 0) line += fmt::format(", {:.0f} %", 100 * u.progress);
    if (u.incumbent > 0) line += fmt::format(", best {:.4f}, bound {:.4f}, gap {:.2f} %", u.incumbent, u.lower_bound, 100 * u.gap);
    if (!u.message.empty()) line += ", " + u.message;
    if (tty) {
      fmt::print(stderr, "\r{:<100}", line);
    } else {
      fmt::print(stderr, "{}\n", line);
    }
    std::fflush(stderr);
  };
  return o;
}

int PrintDocument(const GlobalOptions& g, const Expected<transport::Document>& doc,
                  const std::function<void(const nlohmann::json&)>& human) {
  if (::isatty(2) == 1) fmt::print(stderr, "\r{:<100}\r", "");
  if (!doc) return Fail(doc.failure());
  if (g.json) {
    std::cout << doc->json << "\n";
    return 0;
  }
  human(nlohmann::json::parse(doc->json));
  return 0;
}

}  // namespace sweep::cli
