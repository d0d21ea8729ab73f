#include "paths.h"

#include <filesystem>

namespace sweep::daemon {
std::string DefaultRobotUrdf() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  for (const char* rel : {"../share/sweep/config/robots/quadruped_gen3.urdf", "../../config/robots/quadruped_gen3.urdf"}) {
    const fs::path p = exe.parent_path() / rel;
    if (fs::exists(p, ec)) return fs::canonical(p, ec).string();
  }
  return "";
}
}  // namespace sweep::daemon
