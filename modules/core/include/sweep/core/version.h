#pragma once
#include <string_view>
namespace sweep {
std::string_view Version();
}  // namespace sweep
