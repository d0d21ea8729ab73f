#pragma once
// Small file helpers shared by the geometry readers (private to the module).
#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <string>

#include "sweep/core/check.h"

namespace sweep::geometry::detail {

inline std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

/// Lower-case extension of the file name ("" when there is none).
inline std::string Extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return Lower(path.substr(dot + 1));
}

/// The whole file; throws "cannot open <what> '<path>'".
inline std::string ReadWholeFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  SWEEP_THROW_UNLESS(in.good(), "cannot open {} '{}'", what, path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace sweep::geometry::detail
