#include "sweep/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "sweep/core/check.h"

namespace sweep::log {
namespace {
spdlog::level::level_enum ToSpd(Level l) {
  switch (l) {
    case Level::kTrace: return spdlog::level::trace;
    case Level::kDebug: return spdlog::level::debug;
    case Level::kInfo: return spdlog::level::info;
    case Level::kWarn: return spdlog::level::warn;
    case Level::kError: return spdlog::level::err;
    case Level::kOff: return spdlog::level::off;
  }
  return spdlog::level::info;
}

std::shared_ptr<spdlog::logger>& Logger() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::stderr_color_mt("sweep");
    l->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [%n] %v");
    l->set_level(spdlog::level::warn);
    return l;
  }();
  return logger;
}
}  // namespace

void Write(Level level, std::string_view message) { Logger()->log(ToSpd(level), message); }

void SetLevel(Level level) { Logger()->set_level(ToSpd(level)); }

Level ParseLevel(std::string_view name) {
  if (name == "trace") return Level::kTrace;
  if (name == "debug") return Level::kDebug;
  if (name == "info") return Level::kInfo;
  if (name == "warn" || name == "warning") return Level::kWarn;
  if (name == "error") return Level::kError;
  if (name == "off") return Level::kOff;
  SWEEP_THROW_UNLESS(false, "log level must be one of trace|debug|info|warn|error|off, got '{}'",
                     name);
  return Level::kInfo;
}

void Init(std::string_view process_name, Level level) {
  auto& l = Logger();
  l->set_pattern(fmt::format("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [{}] %v", process_name));
  l->set_level(ToSpd(level));
  l->flush_on(spdlog::level::info);
}

}  // namespace sweep::log
