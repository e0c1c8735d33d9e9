#include "coteach/app/config.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/text_file.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace coteach::app {
namespace {

template <class T>
const char* type_name() {
  if constexpr (std::is_same_v<T, bool>) return "a boolean";
  if constexpr (std::is_same_v<T, int>) return "an integer";
  if constexpr (std::is_same_v<T, double>) return "a number";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  if constexpr (std::is_same_v<T, std::vector<std::string>>) return "a list of strings";
  if constexpr (std::is_same_v<T, std::vector<double>>) return "a list of numbers";
  return "a value";
}

}  // namespace

ConfigMap ConfigMap::from_text(const std::string& text, const std::string& source_name) {
  YAML::Node root;
  io::check_yaml_shape(text, source_name);
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw io::InputError(source_name, e.mark.line + 1, "", e.msg);
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw io::InputError(source_name, 1, "", "the top level must be a mapping");
  return ConfigMap(root, source_name, "", std::filesystem::path(source_name).parent_path());
}

ConfigMap ConfigMap::load_file(const std::filesystem::path& path) {
  return from_text(io::read_text_file(path, io::InputKind::kConfig), path.string());
}

ConfigMap::ConfigMap(YAML::Node node, std::string source, std::string prefix,
                     std::filesystem::path base_dir)
    : node_(std::move(node)),
      source_(std::move(source)),
      prefix_(std::move(prefix)),
      base_dir_(std::move(base_dir)) {}

bool ConfigMap::has(const std::string& key) const { return node_.IsMap() && node_[key]; }
bool ConfigMap::has_mapping(const std::string& key) const { return has(key) && node_[key].IsMap(); }

int ConfigMap::line_of(const std::string& key) const {
  if (has(key)) {
    for (const auto& kv : node_) {
      if (kv.first.IsScalar() && kv.first.Scalar() == key) return kv.first.Mark().line + 1;
    }
  }
  return node_.IsDefined() && !node_.IsNull() ? node_.Mark().line + 1 : 0;
}

void ConfigMap::fail(const std::string& key, const std::string& message) const {
  throw io::InputError(source_, line_of(key), field(key), message);
}

std::optional<YAML::Node> ConfigMap::get(const std::string& key) {
  used_.insert(key);
  if (!has(key)) return std::nullopt;
  return node_[key];
}

template <class T>
void ConfigMap::optional(const std::string& key, T& value) {
  const std::optional<YAML::Node> found = get(key);
  if (!found) return;
  const YAML::Node& n = *found;
  try {
    if constexpr (std::is_same_v<T, std::vector<std::string>> ||
                  std::is_same_v<T, std::vector<double>>) {
      if (!n.IsSequence()) fail(key, std::string("expected ") + type_name<T>());
    } else {
      if (!n.IsScalar()) fail(key, std::string("expected ") + type_name<T>());
    }
    value = n.as<T>();
  } catch (const YAML::Exception&) {
    fail(key, std::string("expected ") + type_name<T>());
  }
  if constexpr (std::is_same_v<T, double>) {
    if (!std::isfinite(value)) fail(key, "must be a finite number, found '" + n.Scalar() + "'");
  }
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    for (const double v : value) {
      if (!std::isfinite(v)) fail(key, "every number must be finite");
    }
  }
}

void ConfigMap::check_file(const std::string& key, const std::filesystem::path& path,
                           const std::string& what) const {
  if (path.empty()) return;
  const std::string why = io::not_a_regular_file(path);
  if (!why.empty()) {
    fail(key, what + " '" + io::excerpt(path.string(), 256) + "' " + why);
  }
}

void ConfigMap::check_directory(const std::string& key, const std::filesystem::path& path,
                                const std::string& what, bool may_be_missing) const {
  if (path.empty()) return;
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found) {
    if (!may_be_missing) fail(key, what + " '" + io::excerpt(path.string(), 256) + "' does not exist");
    return;
  }
  if (st.type() != std::filesystem::file_type::directory) {
    fail(key, what + " '" + io::excerpt(path.string(), 256) + "' is not a directory");
  }
}

void ConfigMap::check_range(const std::string& key, long long value, long long lo,
                            long long hi) const {
  if (value < lo || value > hi) {
    fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " +
                  std::to_string(value));
  }
}

template <class T>
void ConfigMap::required(const std::string& key, T& value) {
  if (!has(key)) fail(key, "missing required key");
  optional(key, value);
}

template void ConfigMap::optional<bool>(const std::string&, bool&);
template void ConfigMap::optional<int>(const std::string&, int&);
template void ConfigMap::optional<double>(const std::string&, double&);
template void ConfigMap::optional<std::string>(const std::string&, std::string&);
template void ConfigMap::optional<std::vector<std::string>>(const std::string&,
                                                            std::vector<std::string>&);
template void ConfigMap::optional<std::vector<double>>(const std::string&, std::vector<double>&);
template void ConfigMap::required<bool>(const std::string&, bool&);
template void ConfigMap::required<int>(const std::string&, int&);
template void ConfigMap::required<double>(const std::string&, double&);
template void ConfigMap::required<std::string>(const std::string&, std::string&);

void ConfigMap::optional_path(const std::string& key, std::filesystem::path& value) {
  std::string text;
  if (!has(key)) {
    used_.insert(key);
    return;
  }
  optional(key, text);
  if (text.empty()) fail(key, "expected a non-empty path");
  std::filesystem::path p(text);
  value = p.is_relative() && !base_dir_.empty() ? base_dir_ / p : p;
}

void ConfigMap::required_path(const std::string& key, std::filesystem::path& value,
                              const std::string& what) {
  if (!has(key)) fail(key, "missing required key (" + what + ")");
  optional_path(key, value);
}

ConfigMap& ConfigMap::child(const std::string& key) {
  YAML::Node n = get(key).value_or(YAML::Node(YAML::NodeType::Null));
  if (!n.IsMap() && !n.IsNull()) fail(key, "expected a mapping");
  if (n.IsNull()) n = YAML::Node(YAML::NodeType::Map);
  children_.emplace_back(key, ConfigMap(n, source_, field(key), base_dir_));
  return children_.back().second;
}

void ConfigMap::finish() const {
  if (node_.IsMap()) {
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) {
        throw io::InputError(source_, kv.first.Mark().line + 1, prefix_, "keys must be plain names");
      }
      const std::string key = kv.first.Scalar();
      if (!used_.count(key)) {
        throw io::InputError(source_, kv.first.Mark().line + 1, field(key), "unknown key");
      }
    }
  }
  for (const auto& [key, c] : children_) c.finish();
}

namespace {

// network.security: `off`, or {dir: DIR, identity: NAME}; the files must exist (FILE:LINE).
void read_security(ConfigMap& net, dds::SecurityConfig& out, const std::string& name) {
  if (!net.has("security")) return;
  if (!net.has_mapping("security")) {
    std::string value;
    net.optional("security", value);
    if (value != "off") net.fail("security", "expected {dir: DIR, identity: NAME} or 'off'");
    out.mode = dds::SecurityMode::kOff;
    return;
  }
  ConfigMap& sec = net.child("security");
  std::filesystem::path dir;
  sec.required_path("dir", dir, "the site's security directory (coteach security init)");
  sec.check_directory("dir", dir, "security directory", false);
  out.mode = dds::SecurityMode::kOn;
  out.dir = std::filesystem::absolute(dir).lexically_normal().string();
  out.identity = name;
  sec.optional("identity", out.identity);
  if (out.identity.empty() || out.identity.find('/') != std::string::npos ||
      out.identity == "." || out.identity == "..") {
    sec.fail("identity", "must be a plain name (a subdirectory of the security directory)");
  }
  const std::string missing = dds::missing_security_file(dds::security_files(out));
  if (!missing.empty()) {
    sec.fail(sec.has("identity") ? "identity" : "dir",
             missing + " (`coteach security issue " + out.identity + " --role ROLE --dir " +
                 out.dir + "` makes it)");
  }
}

}  // namespace

void read_common(ConfigMap& config, CommonConfig& out, const std::string& default_name) {
  out.name = default_name;
  config.optional("name", out.name);
  if (out.name.empty()) config.fail("name", "must not be empty");
  config.optional("log_level", out.log_level);
  if (spdlog::level::from_str(out.log_level) == spdlog::level::off && out.log_level != "off") {
    config.fail("log_level", "expected trace, debug, info, warn, error, critical or off");
  }
  ConfigMap& net = config.child("network");
  net.optional("domain", out.network.domain);
  std::string mode = dds::to_string(out.network.mode);
  net.optional("mode", mode);
  try {
    out.network.mode = dds::network_mode_from_string(mode);
  } catch (const std::invalid_argument& e) {
    net.fail("mode", e.what());
  }
  net.optional("interfaces", out.network.interfaces);
  net.optional("initial_peers", out.network.initial_peers);
  // discovery_server: one server (id 0); discovery_servers: redundant ones (the k-th has id k).
  std::string single;
  net.optional("discovery_server", single);
  net.optional("discovery_servers", out.network.discovery_servers);
  if (!single.empty()) {
    if (!out.network.discovery_servers.empty()) {
      net.fail("discovery_server", "give either discovery_server or discovery_servers, not both");
    }
    out.network.discovery_servers.push_back(single);
  }
  net.optional("shm", out.network.shm);
  read_security(net, out.network.security, out.name);
  try {
    dds::validate_network_config(out.network);
  } catch (const std::invalid_argument& e) {
    net.fail("", e.what());
  }
}

}  // namespace coteach::app
