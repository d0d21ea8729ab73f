#include "sweep/core/ids.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <random>

namespace sweep {

namespace {
std::tm UtcNow() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  return tm;
}
}  // namespace

std::string NewId(std::string_view prefix) {
  static std::atomic<std::uint32_t> counter{0};
  static const std::uint32_t salt = [] {
    std::random_device rd;
    return rd();
  }();
  const std::tm tm = UtcNow();
  const std::uint32_t n = (salt + counter.fetch_add(0x9E3779B1u)) & 0xFFFFFFu;
  return fmt::format("{}-{:04d}{:02d}{:02d}T{:02d}{:02d}{:02d}-{:06x}", prefix, tm.tm_year + 1900,
                     tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, n);
}

bool IsValidId(std::string_view id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return id != "." && id != "..";
}

std::string NowIso8601() {
  const std::tm tm = UtcNow();
  return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}Z", tm.tm_year + 1900, tm.tm_mon + 1,
                     tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec);
}

}  // namespace sweep
