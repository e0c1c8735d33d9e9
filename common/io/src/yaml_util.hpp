#pragma once
// Private helpers shared by the YAML formats: strict scalar parsing with file/line/field errors,
// and deterministic, locale-independent text for writers.

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "yaml_doc.hpp"

namespace coteach::io::detail {

// ---------------------------------------------------------------------------------------------
// Numbers and strings as text

/// Shortest text that reads back to the identical double (std::to_chars: locale-independent and
/// the same on every platform), always with a decimal point so that YAML readers see a float.
inline std::string format_double(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, result.ptr);
  const auto e = s.find('e');
  const std::string mantissa = s.substr(0, e);
  if (mantissa.find('.') == std::string::npos) {
    s.insert(e == std::string::npos ? s.size() : e, ".0");
  }
  return s;
}

/// Strict: the whole text must be a number (an optional leading '+' is accepted).
inline bool parse_double(std::string_view text, double& out) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  if (text == ".inf" || text == ".Inf" || text == ".INF") {
    out = HUGE_VAL;
    return true;
  }
  if (text == "-.inf" || text == "-.Inf" || text == "-.INF") {
    out = -HUGE_VAL;
    return true;
  }
  if (text == ".nan" || text == ".NaN" || text == ".NAN") {
    out = std::nan("");
    return true;
  }
  const auto result = std::from_chars(text.data(), text.data() + text.size(), out);
  if (result.ec == std::errc::result_out_of_range && result.ptr == text.data() + text.size()) {
    out = text.front() == '-' ? -HUGE_VAL : HUGE_VAL;  // reported as not finite
    return true;
  }
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

inline bool parse_int(std::string_view text, std::int64_t& out) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), out);
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

inline bool is_plain_safe(std::string_view s) {
  if (s.empty()) return false;
  const char c0 = s.front();
  if (!((c0 >= 'a' && c0 <= 'z') || (c0 >= 'A' && c0 <= 'Z') || c0 == '_')) return false;
  for (const char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.' || c == '/';
    if (!ok) return false;
  }
  std::string lower(s);
  for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  // Words that YAML 1.1 readers turn into booleans or null.
  for (const char* word : {"true", "false", "yes", "no", "on", "off", "y", "n", "null"}) {
    if (lower == word) return false;
  }
  return true;
}

/// A YAML scalar that reads back as exactly this string: plain when unambiguous, otherwise
/// double-quoted with escapes.
inline std::string yaml_string(std::string_view s) {
  if (is_plain_safe(s)) return std::string(s);
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7F) {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
    } else {
      out += ch;
    }
  }
  out += '"';
  return out;
}

inline std::string flow_numbers(const double* v, std::size_t n) {
  std::string out = "[";
  for (std::size_t i = 0; i < n; ++i) {
    if (i) out += ", ";
    out += format_double(v[i]);
  }
  out += "]";
  return out;
}

template <typename Vector>
std::string flow_vector(const Vector& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += format_double(v(i));
  }
  out += "]";
  return out;
}

inline std::string flow_strings(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) out += ", ";
    out += yaml_string(items[i]);
  }
  out += "]";
  return out;
}

// ---------------------------------------------------------------------------------------------
// Reading

/// A node with the line to report for it and its field path ("joints[2].limits"). It shares
/// the document it points into, so a Node stays valid after the Reader that made it.
struct Node {
  std::shared_ptr<const YamlNode> doc;
  const YamlNode* node = nullptr;
  int line = 0;
  std::string path;

  bool is_map() const { return node->kind == YamlNode::Kind::kMap; }
  bool is_seq() const { return node->kind == YamlNode::Kind::kSequence; }
  bool is_scalar() const { return node->kind == YamlNode::Kind::kScalar; }
  /// A scalar's text; empty for the other kinds.
  const std::string& scalar() const { return node->scalar; }
};

inline std::string join_path(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

inline std::string index_path(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

// A null value's mark points at whatever follows it, so nulls keep the line of their key.
inline int node_line(const YamlNode& node, int fallback) {
  if (node.kind == YamlNode::Kind::kNull || node.line <= 0) return fallback;
  return node.line;
}

inline const char* type_name(const YamlNode& node) {
  switch (node.kind) {
    case YamlNode::Kind::kNull:
      return "nothing";
    case YamlNode::Kind::kScalar:
      return "a scalar";
    case YamlNode::Kind::kSequence:
      return "a sequence";
    case YamlNode::Kind::kMap:
      return "a mapping";
  }
  return "an undefined value";
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }

  [[noreturn]] void fail(int line, const std::string& field, const std::string& message) const {
    throw InputError(source_, line, field, message);
  }
  [[noreturn]] void fail(const Node& at, const std::string& message) const {
    fail(at.line, at.path, message);
  }

  /// Parses one YAML document; syntax errors, anchors, aliases and nesting beyond the input
  /// limit become InputError with their line.
  Node parse(const std::string& text) const {
    auto doc = std::make_shared<const YamlNode>(
        load_yaml(text, source_, input_limits().max_yaml_depth));
    if (doc->kind == YamlNode::Kind::kNull) fail(0, "", "the file is empty");
    const YamlNode* root = doc.get();
    return Node{std::move(doc), root, node_line(*root, 1), ""};
  }

  void expect_map(const Node& n) const {
    if (!n.is_map()) fail(n, std::string("expected a mapping, found ") + type_name(*n.node));
  }
  void expect_seq(const Node& n) const {
    if (!n.is_seq()) fail(n, std::string("expected a sequence, found ") + type_name(*n.node));
  }

  /// Map entries in document order; rejects non-scalar and duplicate keys.
  std::vector<std::pair<std::string, Node>> entries(const Node& map) const {
    expect_map(map);
    std::vector<std::pair<std::string, Node>> out;
    const auto& kv = map.node->children;
    for (std::size_t i = 0; i + 1 < kv.size(); i += 2) {
      const int key_line = node_line(kv[i], map.line);
      if (kv[i].kind != YamlNode::Kind::kScalar) fail(key_line, map.path, "keys must be plain names");
      const std::string& key = kv[i].scalar;
      const std::string path = join_path(map.path, key);
      for (const auto& seen : out) {
        if (seen.first == key) fail(key_line, path, "duplicate key");
      }
      out.emplace_back(key, Node{map.doc, &kv[i + 1], node_line(kv[i + 1], key_line), path});
    }
    return out;
  }

  /// Rejects unknown and duplicate keys and requires every key in `required`.
  void check_keys(const Node& map, std::initializer_list<std::string_view> required,
                  std::initializer_list<std::string_view> optional = {}) const {
    const auto items = entries(map);
    for (const auto& [key, value] : items) {
      bool known = false;
      for (const auto k : required) known = known || k == key;
      for (const auto k : optional) known = known || k == key;
      if (!known) {
        std::string expected;
        for (const auto k : required) expected += (expected.empty() ? "" : ", ") + std::string(k);
        for (const auto k : optional) expected += (expected.empty() ? "" : ", ") + std::string(k);
        fail(key_line(map, key), value.path, "unknown key (expected one of: " + expected + ")");
      }
    }
    for (const auto k : required) {
      bool present = false;
      for (const auto& item : items) present = present || item.first == k;
      if (!present) fail(map.line, join_path(map.path, k), "missing required key");
    }
  }

  std::optional<Node> find(const Node& map, std::string_view key) const {
    expect_map(map);
    const auto& kv = map.node->children;
    for (std::size_t i = 0; i + 1 < kv.size(); i += 2) {
      if (kv[i].kind == YamlNode::Kind::kScalar && kv[i].scalar == key) {
        const int kl = node_line(kv[i], map.line);
        return Node{map.doc, &kv[i + 1], node_line(kv[i + 1], kl), join_path(map.path, key)};
      }
    }
    return std::nullopt;
  }

  Node get(const Node& map, std::string_view key) const {
    auto n = find(map, key);
    if (!n) fail(map.line, join_path(map.path, key), "missing required key");
    return *n;
  }

  std::size_t size(const Node& seq) const {
    expect_seq(seq);
    return seq.node->size();
  }

  Node at(const Node& seq, std::size_t i) const {
    const YamlNode& item = seq.node->children.at(i);
    return Node{seq.doc, &item, node_line(item, seq.line), index_path(seq.path, i)};
  }

  std::string string(const Node& n) const {
    if (!n.is_scalar()) fail(n, std::string("expected a string, found ") + type_name(*n.node));
    return n.scalar();
  }

  std::string nonempty_string(const Node& n) const {
    std::string s = string(n);
    if (s.empty()) fail(n, "must not be empty");
    return s;
  }

  double number(const Node& n) const {
    if (!n.is_scalar()) fail(n, std::string("expected a number, found ") + type_name(*n.node));
    double v = 0.0;
    if (!parse_double(n.scalar(), v)) {
      fail(n, "expected a number, found '" + excerpt(n.scalar()) + "'");
    }
    if (!std::isfinite(v)) {
      fail(n, "must be a finite number, found '" + excerpt(n.scalar()) + "'");
    }
    return v;
  }

  std::int64_t integer(const Node& n) const {
    if (!n.is_scalar()) {
      fail(n, std::string("expected an integer, found ") + type_name(*n.node));
    }
    std::int64_t v = 0;
    if (!parse_int(n.scalar(), v)) {
      fail(n, "expected an integer, found '" + excerpt(n.scalar()) + "'");
    }
    return v;
  }

  /// Non-negative integer.
  std::size_t count(const Node& n) const {
    const std::int64_t v = integer(n);
    if (v < 0) fail(n, "must not be negative, found " + std::to_string(v));
    return static_cast<std::size_t>(v);
  }

  bool boolean(const Node& n) const {
    const std::string& s = n.scalar();
    if (s == "true") return true;
    if (s == "false") return false;
    fail(n, "expected true or false");
  }

  /// Sequence of finite numbers of the given length.
  std::vector<double> numbers(const Node& n, std::size_t expected) const {
    const std::size_t count = size(n);
    if (count != expected) {
      fail(n, "expected " + std::to_string(expected) + " numbers, found " + std::to_string(count));
    }
    std::vector<double> out(count);
    for (std::size_t i = 0; i < count; ++i) out[i] = number(at(n, i));
    return out;
  }

  Eigen::VectorXd vector(const Node& n, std::size_t expected) const {
    const std::vector<double> v = numbers(n, expected);
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }

  /// rows x cols matrix written as a sequence of rows.
  Eigen::MatrixXd matrix(const Node& n, std::size_t rows, std::size_t cols) const {
    const std::size_t found = size(n);
    if (found != rows) {
      fail(n, "expected " + std::to_string(rows) + " rows, found " + std::to_string(found));
    }
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
    for (std::size_t r = 0; r < rows; ++r) {
      const Node row = at(n, r);
      const std::size_t width = size(row);
      if (width != cols) {
        fail(row, "expected " + std::to_string(cols) + " columns, found " + std::to_string(width));
      }
      for (std::size_t c = 0; c < cols; ++c) {
        m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = number(at(row, c));
      }
    }
    return m;
  }

 private:
  int key_line(const Node& map, const std::string& key) const {
    const auto& kv = map.node->children;
    for (std::size_t i = 0; i + 1 < kv.size(); i += 2) {
      if (kv[i].kind == YamlNode::Kind::kScalar && kv[i].scalar == key) {
        return node_line(kv[i], map.line);
      }
    }
    return map.line;
  }

  std::string source_;
};

}  // namespace coteach::io::detail
