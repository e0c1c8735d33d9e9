#pragma once
// Typed YAML configuration. Every key a service reads is declared where it is read; whatever is
// left over is an unknown key and rejected with file, line and field (io::InputError), so a typo
// never silently falls back to a default.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <deque>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "coteach/dds/network.hpp"
#include "coteach/io/error.hpp"

namespace coteach::app {

/// The rule of every "which ones" list in a configuration (datasets, robot_ids): an empty list
/// selects every name, otherwise the names listed.
inline bool selects(const std::vector<std::string>& list, const std::string& name) {
  return list.empty() || std::find(list.begin(), list.end(), name) != list.end();
}

/// One YAML mapping plus where it came from. Not thread-safe (used while starting up).
class ConfigMap {
 public:
  /// Reads a file whose top level must be a mapping (an empty file is an empty mapping).
  /// Throws io::InputError.
  static ConfigMap load_file(const std::filesystem::path& path);
  static ConfigMap from_text(const std::string& text, const std::string& source_name);

  /// An empty mapping (no file given: every key keeps its default).
  ConfigMap() = default;
  ConfigMap(YAML::Node node, std::string source, std::string prefix,
            std::filesystem::path base_dir);

  bool has(const std::string& key) const;
  /// The key is present and its value is a mapping.
  bool has_mapping(const std::string& key) const;

  /// Reads key into value if present (value keeps its default otherwise). Supported: bool, int,
  /// double, std::string, std::vector<std::string>, std::vector<double>. Throws io::InputError
  /// naming the field when the value has the wrong type.
  template <class T>
  void optional(const std::string& key, T& value);
  /// Like optional() but the key must be present.
  template <class T>
  void required(const std::string& key, T& value);
  /// A path, resolved against the directory of the configuration file when relative.
  void optional_path(const std::string& key, std::filesystem::path& value);
  /// Like optional_path, but a missing key is an error "missing required key (what)".
  void required_path(const std::string& key, std::filesystem::path& value,
                     const std::string& what);

  /// Cross-checks of a path read from key (nothing happens for an empty path): it must be an
  /// existing regular file (what: "robot description"), or a directory (a missing one is
  /// accepted when may_be_missing: the service creates it). Throws io::InputError at key's line.
  void check_file(const std::string& key, const std::filesystem::path& path,
                  const std::string& what) const;
  void check_directory(const std::string& key, const std::filesystem::path& path,
                       const std::string& what, bool may_be_missing) const;
  /// An integer value in [lo, hi] (the value is read with optional() first).
  void check_range(const std::string& key, long long value, long long lo, long long hi) const;

  /// The nested mapping under key (an empty one when absent). Its keys are checked by its own
  /// finish(), which this finish() calls for every child taken.
  ConfigMap& child(const std::string& key);

  /// Throws io::InputError for the first key (in document order) nobody read.
  void finish() const;

  /// Throws io::InputError at key's line (or the mapping's line when key is absent).
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  const std::string& source() const { return source_; }
  std::string field(const std::string& key) const {
    if (key.empty()) return prefix_;
    return prefix_.empty() ? key : prefix_ + "." + key;
  }

 private:
  int line_of(const std::string& key) const;
  std::optional<YAML::Node> get(const std::string& key);  // marks key as read

  YAML::Node node_;
  std::string source_;
  std::string prefix_;
  std::filesystem::path base_dir_;
  std::set<std::string> used_;
  std::deque<std::pair<std::string, ConfigMap>> children_;  // deque: child() hands out references
};

/// Settings every service has.
struct CommonConfig {
  std::string name;              ///< instance name: status key, participant name, log tag
  std::string log_level = "info";
  dds::NetworkConfig network;    ///< loopback unless the file says otherwise
};

/// Reads `name`, `log_level` and the `network` mapping (domain, mode, interfaces, initial_peers,
/// discovery_server(s), shm, security) and validates them. name defaults to default_name; the
/// security identity defaults to the name.
void read_common(ConfigMap& config, CommonConfig& out, const std::string& default_name);

}  // namespace coteach::app
