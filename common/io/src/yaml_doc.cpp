#include "yaml_doc.hpp"

#include <yaml.h>

#include <optional>
#include <utility>

#include "coteach/io/error.hpp"

namespace coteach::io::detail {
namespace {

int line_of(const yaml_mark_t& mark) { return static_cast<int>(mark.line) + 1; }

bool is_null_scalar(const yaml_event_t& e) {
  const auto& s = e.data.scalar;
  if (s.tag != nullptr || s.style != YAML_PLAIN_SCALAR_STYLE) return false;
  const std::string_view v(reinterpret_cast<const char*>(s.value), s.length);
  return v.empty() || v == "~" || v == "null" || v == "Null" || v == "NULL";
}

/// Owns the libyaml parser and the current event, so every exit path frees them.
class EventReader {
 public:
  explicit EventReader(const std::string& text) {
    yaml_parser_initialize(&parser_);
    yaml_parser_set_input_string(&parser_, reinterpret_cast<const unsigned char*>(text.data()),
                                 text.size());
  }
  ~EventReader() {
    clear();
    yaml_parser_delete(&parser_);
  }
  EventReader(const EventReader&) = delete;
  EventReader& operator=(const EventReader&) = delete;

  /// The next event; false on a syntax error (see problem()).
  bool next() {
    clear();
    if (!yaml_parser_parse(&parser_, &event_)) return false;
    has_event_ = true;
    return true;
  }
  const yaml_event_t& event() const { return event_; }

  int problem_line() const {
    const yaml_mark_t& m = parser_.problem_mark;
    return m.line == 0 && m.column == 0 && m.index == 0 ? 0 : line_of(m);
  }
  std::string problem() const {
    std::string s = parser_.problem != nullptr ? parser_.problem : "unreadable YAML";
    if (parser_.context != nullptr) {
      s += std::string(" (") + parser_.context + " at line " +
           std::to_string(line_of(parser_.context_mark)) + ")";
    }
    return s;
  }

 private:
  void clear() {
    if (has_event_) yaml_event_delete(&event_);
    has_event_ = false;
  }
  yaml_parser_t parser_{};
  yaml_event_t event_{};
  bool has_event_ = false;
};

class TreeBuilder {
 public:
  TreeBuilder(const std::string& source, std::size_t max_depth)
      : source_(source), max_depth_(max_depth) {}

  /// Handles one event of the stream; returns false at the stream's end.
  bool handle(const yaml_event_t& e) {
    switch (e.type) {
      case YAML_STREAM_END_EVENT:
        return false;
      case YAML_DOCUMENT_END_EVENT:
        ++documents_;
        break;
      case YAML_ALIAS_EVENT:
        fail(e, "YAML aliases (*name) are not supported in coteach files");
      case YAML_SCALAR_EVENT:
        refuse_anchor(e, e.data.scalar.anchor);
        add(scalar(e));
        break;
      case YAML_SEQUENCE_START_EVENT:
        refuse_anchor(e, e.data.sequence_start.anchor);
        open(e, YamlNode::Kind::kSequence);
        break;
      case YAML_MAPPING_START_EVENT:
        refuse_anchor(e, e.data.mapping_start.anchor);
        open(e, YamlNode::Kind::kMap);
        break;
      case YAML_SEQUENCE_END_EVENT:
      case YAML_MAPPING_END_EVENT: {
        YamlNode done = std::move(open_.back());
        open_.pop_back();
        add(std::move(done));
        break;
      }
      default:  // stream and document starts, no-events
        break;
    }
    return true;
  }

  YamlNode root() { return root_ ? std::move(*root_) : YamlNode{}; }

 private:
  [[noreturn]] void fail(const yaml_event_t& e, const std::string& message) const {
    throw InputError(source_, line_of(e.start_mark), "", message);
  }
  void refuse_anchor(const yaml_event_t& e, const yaml_char_t* anchor) const {
    if (anchor != nullptr) fail(e, "YAML anchors (&name) are not supported in coteach files");
  }
  static YamlNode scalar(const yaml_event_t& e) {
    YamlNode n;
    n.line = line_of(e.start_mark);
    if (is_null_scalar(e)) return n;
    n.kind = YamlNode::Kind::kScalar;
    n.scalar.assign(reinterpret_cast<const char*>(e.data.scalar.value), e.data.scalar.length);
    return n;
  }
  void open(const yaml_event_t& e, YamlNode::Kind kind) {
    if (open_.size() + 1 > max_depth_) {
      fail(e, "nested more than " + std::to_string(max_depth_) +
                  " levels deep (the limit; no coteach file needs more than 6)");
    }
    YamlNode n;
    n.kind = kind;
    n.line = line_of(e.start_mark);
    open_.push_back(std::move(n));
  }
  void add(YamlNode n) {
    if (!open_.empty()) {
      open_.back().children.push_back(std::move(n));
    } else if (documents_ == 0 && !root_) {
      root_ = std::move(n);  // later documents are checked, not kept
    }
  }

  const std::string& source_;
  std::size_t max_depth_;
  std::vector<YamlNode> open_;
  std::optional<YamlNode> root_;
  int documents_ = 0;
};

}  // namespace

YamlNode load_yaml(const std::string& text, const std::string& source, std::size_t max_depth) {
  EventReader reader(text);
  TreeBuilder builder(source, max_depth);
  while (true) {
    if (!reader.next()) {
      throw InputError(source, reader.problem_line(), "", "YAML syntax error: " + reader.problem());
    }
    if (!builder.handle(reader.event())) break;
  }
  return builder.root();
}

}  // namespace coteach::io::detail
