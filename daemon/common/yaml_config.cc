#include "yaml_config.h"

#include <algorithm>
#include <filesystem>

#include "sweep/core/check.h"

namespace fs = std::filesystem;

namespace sweep::daemon {

ConfigReader::ConfigReader(YAML::Node node, std::string where)
    : node_(std::move(node)), where_(std::move(where)) {
  if (node_ && !node_.IsNull() && !node_.IsMap())
    problems_.push_back(where_ + ": the top level must be a mapping of key: value");
}

void ConfigReader::Finish() {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    // A complex key ("? [a, b]: 1" or "? {a: 1}: 2") has no name: yaml-cpp would throw its own
    // exception converting it (found by fuzzing the bridge config).
    if (!kv.first.IsScalar()) {
      problems_.push_back(where_ + ": a key must be a plain name, got " + Scalar(kv.first) + " (line " +
                          std::to_string(kv.first.Mark().line + 1) + ")");
      continue;
    }
    const std::string k = kv.first.Scalar();
    if (!known_.count(k)) problems_.push_back(where_ + ": unknown key '" + k + "'");
  }
}

std::string ConfigReader::Scalar(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "null";
}

YAML::Node LoadYamlFile(const std::string& path) {
  SWEEP_THROW_UNLESS(fs::is_regular_file(path), "config file '{}' does not exist", path);
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    SWEEP_THROW(Status::kInvalidArgument, "{}:{}:{}: YAML syntax error: {}", path, e.mark.line + 1,
                e.mark.column + 1, e.msg);
  } catch (const YAML::Exception& e) {  // e.g. BadFile: unreadable
    SWEEP_THROW(Status::kInvalidArgument, "config file '{}' cannot be read: {}", path, e.what());
  }
}

std::vector<std::string> DropIns(const std::string& config_file) {
  std::vector<std::string> out;
  const fs::path d = fs::path(config_file).parent_path() / "conf.d";
  std::error_code ec;
  if (!fs::is_directory(d, ec)) return out;
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().extension() == ".yaml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace sweep::daemon
