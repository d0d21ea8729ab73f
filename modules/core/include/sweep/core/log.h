#pragma once
// Logging facade: modules log through this, spdlog stays private to core.

#include <fmt/format.h>

#include <string>
#include <string_view>

namespace sweep::log {

enum class Level { kTrace, kDebug, kInfo, kWarn, kError, kOff };

void Write(Level level, std::string_view message);
void SetLevel(Level level);
/// Parses "trace|debug|info|warn|error|off"; throws sweep::Error naming the value otherwise.
Level ParseLevel(std::string_view name);
/// Send logs to stderr (default) with a process tag, e.g. "sweepd".
void Init(std::string_view process_name, Level level);

template <typename... Args>
void Debug(fmt::format_string<Args...> f, Args&&... args) {
  Write(Level::kDebug, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
void Info(fmt::format_string<Args...> f, Args&&... args) {
  Write(Level::kInfo, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
void Warn(fmt::format_string<Args...> f, Args&&... args) {
  Write(Level::kWarn, fmt::format(f, std::forward<Args>(args)...));
}
template <typename... Args>
void Error(fmt::format_string<Args...> f, Args&&... args) {
  Write(Level::kError, fmt::format(f, std::forward<Args>(args)...));
}

}  // namespace sweep::log
