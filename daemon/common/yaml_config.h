#pragma once
// Reading a daemon's YAML config into plain structs, collecting every problem at once
// (unknown keys, wrong types, out-of-range values) instead of stopping at the first.

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

namespace sweep::daemon {

class ConfigReader {
 public:
  /// `where` names the source in messages ("/etc/sweep/sweepd.yaml").
  ConfigReader(YAML::Node node, std::string where);

  template <typename T>
  void Read(const std::string& key, T& value) {
    known_.insert(key);
    if (!node_ || !node_.IsMap()) return;
    const YAML::Node n = node_[key];
    if (!n) return;
    try {
      value = n.as<T>();
    } catch (const YAML::Exception&) {
      problems_.push_back(where_ + ": '" + key + "' has the wrong type (got '" + Scalar(n) + "')");
    }
  }
  /// A nested mapping (`ros2: {...}`): `fn(ConfigReader&)` reads its keys; its problems
  /// (unknown keys included) join this reader's, prefixed with the section's name.
  template <typename Fn>
  void Section(const std::string& key, Fn&& fn) {
    known_.insert(key);
    YAML::Node n;
    if (node_ && node_.IsMap()) n = node_[key];
    if (n && !n.IsNull() && !n.IsMap()) {
      problems_.push_back(where_ + ": '" + key + "' must be a mapping (got '" + Scalar(n) + "')");
      return;
    }
    ConfigReader child(n, where_ + ": " + key);
    fn(child);
    child.Finish();
    problems_.insert(problems_.end(), child.problems_.begin(), child.problems_.end());
  }
  /// Unknown keys (typos) become problems.
  void Finish();
  std::vector<std::string>& problems() { return problems_; }

 private:
  static std::string Scalar(const YAML::Node& n);
  YAML::Node node_;
  std::string where_;
  std::set<std::string> known_;
  std::vector<std::string> problems_;
};

/// Loads a YAML file; throws sweep::Error naming the file and line on a syntax error.
YAML::Node LoadYamlFile(const std::string& path);
/// The drop-in directory of a config file: "<dir of file>/conf.d", its *.yaml sorted.
std::vector<std::string> DropIns(const std::string& config_file);

}  // namespace sweep::daemon
