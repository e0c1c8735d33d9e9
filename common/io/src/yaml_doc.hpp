#pragma once
// The document tree the YAML readers work on, built from libyaml's event parser in one pass.
//
// yaml-cpp scans a 150 kB policy file at about 3 MB/s (its scanner matches every character
// against regular expressions), and the shape check scanned it a second time; libyaml reads
// the same text an order of magnitude faster (docs/performance.md, BM_ParsePolicy). The tree
// keeps only what the readers use: the kind, a scalar's text, the 1-based line and the
// children. Anchors and aliases are refused and nesting is bounded while the tree is built, as
// the shape check did (docs/formats.md, "Limits").
#include <cstddef>
#include <string>
#include <vector>

namespace coteach::io::detail {

struct YamlNode {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  std::string scalar;  ///< a scalar's text (empty for the other kinds)
  int line = 0;        ///< 1-based line of the node's first character
  /// A sequence's items; a mapping's keys and values alternating (key 0, value 0, key 1, ...).
  std::vector<YamlNode> children;

  std::size_t size() const {
    return kind == Kind::kMap ? children.size() / 2 : children.size();
  }
};

/// Parses the first document of `text`; later documents are read for syntax and shape only.
/// A plain `~`, `null`, `Null`, `NULL` or empty scalar is null (YAML's core schema). Throws
/// InputError naming `source` and the line for syntax errors, anchors, aliases and nesting
/// deeper than `max_depth` sequences and mappings. An empty stream gives a null root.
YamlNode load_yaml(const std::string& text, const std::string& source, std::size_t max_depth);

}  // namespace coteach::io::detail
