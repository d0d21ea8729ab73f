#pragma once
// Stable, sortable, unique ids for stored items: "<prefix>-<yyyymmddThhmmss>-<6 hex>".

#include <string>
#include <string_view>

namespace sweep {

std::string NewId(std::string_view prefix);
/// True for ids of the form NewId produces, or any [A-Za-z0-9_.-]{1,64} (user-given names).
bool IsValidId(std::string_view id);
/// Wall-clock time as ISO 8601 UTC ("2026-12-13T05:16:02Z").
std::string NowIso8601();

}  // namespace sweep
