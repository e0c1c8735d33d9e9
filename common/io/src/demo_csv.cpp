#include "coteach/io/demo_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "yaml_util.hpp"

namespace coteach::io {
namespace {

constexpr const char* kPoseColumns[4] = {"ee.x", "ee.y", "ee.z", "ee.pitch"};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) {
    s.remove_prefix(1);
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

bool is_skipped(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

constexpr std::string_view kBom = "\xEF\xBB\xBF";

[[noreturn]] void line_too_long(const std::string& source, int line, std::uint64_t offset) {
  const std::size_t limit = input_limits().max_line_bytes;
  throw InputError(source, line, "",
                   "line longer than the limit of " + std::to_string(limit) +
                       " bytes (it starts at byte offset " + std::to_string(offset) +
                       "; raise the limit with COTEACH_INPUT_LIMITS=line=SIZE)");
}

// Physical lines of an in-memory text, numbered from 1; '\r' of CRLF files is left to trim().
// A UTF-8 byte order mark before the first line is skipped.
class TextLines {
 public:
  TextLines(std::string_view text, const std::string& source) : text_(text), source_(source) {
    if (text_.substr(0, kBom.size()) == kBom) pos_ = kBom.size();
  }

  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const char* begin = text_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', text_.size() - pos_);
    const std::size_t len =
        nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : text_.size() - pos_;
    if (len > input_limits().max_line_bytes) line_too_long(source_, number_ + 1, pos_);
    line = std::string_view(begin, len);
    offset_ = pos_;
    pos_ += len + 1;
    ++number_;
    return true;
  }
  int number() const { return number_; }
  std::uint64_t offset() const { return offset_; }

 private:
  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  std::uint64_t offset_ = 0;
  int number_ = 0;
};

// Physical lines of a file, read in large chunks into one reused buffer: long recordings are
// parsed without holding the whole file in memory (touching fresh memory is what dominates the
// cost of reading a big file). A line is valid until the next call. Lines are bounded
// (InputLimits::max_line_bytes), so a file without newlines cannot grow the buffer.
class StreamLines {
 public:
  explicit StreamLines(InputFile& in) : in_(in), buffer_(1 << 20) { in_.rewind(); }

  bool next(std::string_view& line) {
    const std::size_t max_line = input_limits().max_line_bytes;
    while (true) {
      const std::size_t left = end_ - pos_;
      const void* nl = left ? std::memchr(buffer_.data() + pos_, '\n', left) : nullptr;
      if (nl || (eof_ && left > 0)) {
        const std::size_t len =
            nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - (buffer_.data() + pos_))
               : left;
        std::size_t skip = 0;
        if (number_ == 0 && std::string_view(buffer_.data() + pos_, len).substr(0, 3) == kBom) {
          skip = kBom.size();
        }
        if (len - skip > max_line) line_too_long(in_.source(), number_ + 1, base_ + pos_);
        line = std::string_view(buffer_.data() + pos_ + skip, len - skip);
        offset_ = base_ + pos_ + skip;
        pos_ += nl ? len + 1 : len;
        ++number_;
        return true;
      }
      if (eof_) return false;
      if (left > max_line + kBom.size()) line_too_long(in_.source(), number_ + 1, base_ + pos_);
      // Keep the incomplete line, grow only for lines longer than the buffer.
      std::memmove(buffer_.data(), buffer_.data() + pos_, left);
      base_ += pos_;
      end_ = left;
      pos_ = 0;
      if (end_ == buffer_.size()) buffer_.resize(2 * buffer_.size());
      const std::size_t got = in_.read(buffer_.data() + end_, buffer_.size() - end_);
      end_ += got;
      if (got == 0) eof_ = true;
    }
  }
  int number() const { return number_; }
  std::uint64_t offset() const { return offset_; }

 private:
  InputFile& in_;
  std::vector<char> buffer_;
  std::size_t pos_ = 0;
  std::size_t end_ = 0;
  std::uint64_t base_ = 0;    // file offset of buffer_[0]
  std::uint64_t offset_ = 0;  // file offset of the current line
  bool eof_ = false;
  int number_ = 0;
};

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.emplace_back(
        trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

[[noreturn]] void fail(const std::string& source, int line, const std::string& field,
                       const std::string& message) {
  throw InputError(source, line, field, message);
}

// What the header says: which column goes where.
struct Layout {
  int header_line = 0;
  std::vector<std::string> header;
  /// Per column: -1 ignored, 0 time, 1..n positions, n+1..2n velocities, then ee.x..ee.pitch.
  std::vector<int> slot;
  bool has_velocity = false;
  bool has_pose = false;
};

template <typename Lines>
Layout read_header(Lines& lines, const std::string& source, const RobotModel& robot) {
  std::string_view line;
  bool found = false;
  while (lines.next(line)) {
    if (!is_skipped(line)) {
      found = true;
      break;
    }
  }
  if (!found) fail(source, 0, "", "no header row (the file is empty or has only comments)");

  Layout layout;
  layout.header_line = lines.number();
  layout.header = split(line);
  const int hl = layout.header_line;
  std::unordered_map<std::string, std::size_t> column_of;
  for (std::size_t c = 0; c < layout.header.size(); ++c) {
    if (layout.header[c].empty()) {
      fail(source, hl, "", "column " + std::to_string(c + 1) + " has no name");
    }
    if (!column_of.emplace(layout.header[c], c).second) {
      fail(source, hl, layout.header[c], "duplicate column");
    }
  }
  const auto find = [&](const std::string& name) -> long {
    const auto it = column_of.find(name);
    return it == column_of.end() ? -1 : static_cast<long>(it->second);
  };

  layout.slot.assign(layout.header.size(), -1);
  int next_slot = 0;
  const auto require = [&](const std::string& name) {
    const long c = find(name);
    if (c < 0) fail(source, hl, name, "missing required column");
    layout.slot[static_cast<std::size_t>(c)] = next_slot++;
  };
  require("time");
  for (const JointSpec& j : robot.joints) require(j.name + ".pos");

  // All-or-none groups: a partial group is almost always a typo, and mixing given and computed
  // values would silently change what the data means.
  const auto group = [&](const std::vector<std::string>& names, const std::string& what) {
    std::size_t present = 0;
    for (const auto& name : names) present += find(name) >= 0;
    if (present == 0) return false;
    for (const auto& name : names) {
      if (find(name) < 0) {
        fail(source, hl, name,
             "missing column: " + what + " columns must be given for all or none");
      }
    }
    for (const auto& name : names) require(name);
    return true;
  };
  std::vector<std::string> vel_names;
  for (const JointSpec& j : robot.joints) vel_names.push_back(j.name + ".vel");
  layout.has_velocity = group(vel_names, "velocity (<joint>.vel)");
  layout.has_pose = group({kPoseColumns[0], kPoseColumns[1], kPoseColumns[2], kPoseColumns[3]},
                          "end-effector pose (ee.x, ee.y, ee.z, ee.pitch)");
  return layout;
}

template <typename Lines>
std::size_t count_rows(Lines& lines) {
  std::size_t rows = 0;
  std::string_view line;
  while (lines.next(line)) rows += is_skipped(line) ? 0 : 1;
  return rows;
}

// Destination column (contiguous, Eigen is column-major) of every header slot; nullptr for an
// ignored column.
std::vector<double*> column_destinations(const Layout& layout, std::size_t rows,
                                         Demonstration& demo) {
  const std::size_t columns = layout.header.size();
  const auto t = static_cast<Eigen::Index>(rows);
  const auto n = demo.position.cols();
  std::vector<double*> dest(columns, nullptr);
  for (std::size_t c = 0; c < columns; ++c) {
    const int s = layout.slot[c];
    if (s < 0) continue;
    if (s == 0) {
      dest[c] = demo.time.data();
    } else if (s <= n) {
      dest[c] = demo.position.data() + (s - 1) * t;
    } else if (layout.has_velocity && s <= 2 * n) {
      dest[c] = demo.velocity.data() + (s - 1 - n) * t;
    } else {
      dest[c] = demo.pose.data() + (s - 1 - (layout.has_velocity ? 2 * n : n)) * t;
    }
  }
  return dest;
}

// The number in one field of column `col`, or a FILE:LINE: field error. `offset` is the field's
// byte offset in the file (named for long fields).
double parse_field(std::string_view field, const Layout& layout, std::size_t col,
                   const std::string& source, int ln, std::uint64_t offset) {
  field = trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  double v = 0.0;
  const auto result = std::from_chars(field.data(), field.data() + field.size(), v);
  const bool whole = result.ptr == field.data() + field.size();
  const std::string& name = layout.header[col];
  if (result.ec != std::errc() || !whole || !std::isfinite(v)) {
    if (field.empty()) fail(source, ln, name, "empty field");
    std::string quoted = "'" + excerpt(field) + "'";
    if (field.size() > 64) quoted += " at byte offset " + std::to_string(offset);
    if (result.ec == std::errc::result_out_of_range && whole) {
      fail(source, ln, name, quoted + " is out of range");
    }
    if (result.ec != std::errc() || !whole) fail(source, ln, name, quoted + " is not a number");
    fail(source, ln, name, quoted + " is not finite");
  }
  // Bounded so that squares and sums over millions of samples stay finite: the value that
  // would break the model is named here, not as a non-finite policy later.
  const double bound = layout.slot[col] == 0 ? kMaxCsvTime : kMaxCsvValue;
  if (!(std::abs(v) <= bound)) {
    fail(source, ln, name,
         "'" + excerpt(field) + "' is too large: |value| must be at most " +
             detail::format_double(bound) +
             (layout.slot[col] == 0 ? " s" : " (rad, rad/s or m)"));
  }
  return v;
}

// Time strictly increasing, by at least the minimum step, from row - 1 to row.
void check_time_step(const Demonstration& demo, std::size_t row, const std::string& source,
                     int ln) {
  if (row == 0) return;
  if (!(demo.time[row] > demo.time[row - 1])) {
    fail(source, ln, "time",
         "time " + detail::format_double(demo.time[row]) + " is not greater than the previous " +
             detail::format_double(demo.time[row - 1]) + " (time must be strictly increasing)");
  }
  if (!(demo.time[row] - demo.time[row - 1] >= kMinCsvTimeStep)) {
    fail(source, ln, "time",
         "time step " + detail::format_double(demo.time[row] - demo.time[row - 1]) +
             " s is shorter than the minimum " + detail::format_double(kMinCsvTimeStep) +
             " s (sample rates up to 1 MHz)");
  }
}

// Parses the data rows straight into the demonstration's columns (allocated for `rows`).
template <typename Lines>
void read_rows(Lines& lines, const Layout& layout, const std::string& source, std::size_t rows,
               Demonstration& demo, std::vector<int>& row_lines) {
  row_lines.assign(rows, 0);
  std::string_view line;
  while (lines.number() < layout.header_line && lines.next(line)) {
  }
  const std::size_t columns = layout.header.size();
  const std::vector<double*> dest = column_destinations(layout, rows, demo);
  std::size_t row = 0;
  while (lines.next(line)) {
    if (line.empty() || is_skipped(line)) continue;
    const int ln = lines.number();
    if (row == rows) fail(source, ln, "", "the file changed while it was being read");
    const char* p = line.data();
    const char* const end = line.data() + line.size();
    std::size_t col = 0;
    while (true) {
      const void* hit = std::memchr(p, ',', static_cast<std::size_t>(end - p));
      const char* comma = hit ? static_cast<const char*>(hit) : end;
      if (col >= columns) {
        std::size_t found = 1;
        for (const char c : line) found += c == ',';
        fail(source, ln, "",
             std::to_string(found) + " fields, but the header has " + std::to_string(columns));
      }
      if (double* out = dest[col]) {
        const std::string_view field(p, static_cast<std::size_t>(comma - p));
        out[row] = parse_field(field, layout, col, source, ln,
                               lines.offset() + static_cast<std::uint64_t>(p - line.data()));
      }
      ++col;
      if (comma == end) break;
      p = comma + 1;
    }
    if (col != columns) {
      fail(source, ln, layout.header[col],
           std::to_string(col) + " fields, but the header has " + std::to_string(columns));
    }
    check_time_step(demo, row, source, ln);
    row_lines[row] = ln;
    ++row;
  }
  if (row != rows) fail(source, 0, "", "the file changed while it was being read");
}

// Two passes over the lines (make_lines() restarts them): the first counts the rows so that the
// second can parse straight into exactly sized matrices.
template <typename MakeLines>
Demonstration parse_lines(MakeLines make_lines, const std::string& source,
                          const RobotModel& robot) {
  Layout layout;
  std::size_t rows = 0;
  {
    auto lines = make_lines();
    layout = read_header(lines, source, robot);
    rows = count_rows(lines);
  }
  Demonstration demo;
  std::vector<int> row_lines;
  demo.name = std::filesystem::path(source).stem().string();
  const auto t = static_cast<Eigen::Index>(rows);
  const auto dof = static_cast<Eigen::Index>(robot.dof());
  demo.time.resize(rows);
  demo.position.resize(t, dof);
  if (layout.has_velocity) demo.velocity.resize(t, dof);
  if (layout.has_pose) demo.pose.resize(t, kPoseDim);
  {
    auto lines = make_lines();
    read_rows(lines, layout, source, rows, demo, row_lines);
  }
  if (rows < 3) {
    fail(source, 0, "time",
         "only " + std::to_string(rows) + " samples; a demonstration needs at least 3");
  }
  if (!layout.has_velocity) {
    demo.velocity = central_differences(demo.time, demo.position);
    for (Eigen::Index i = 0; i < demo.velocity.rows(); ++i) {
      for (Eigen::Index j = 0; j < demo.velocity.cols(); ++j) {
        const double v = demo.velocity(i, j);
        if (!(std::abs(v) <= kMaxCsvValue)) {
          fail(source, row_lines[static_cast<std::size_t>(i)],
               robot.joints[static_cast<std::size_t>(j)].name + ".pos",
               "the velocity computed from the positions is " + detail::format_double(v) +
                   " rad/s; |velocity| must be at most " + detail::format_double(kMaxCsvValue) +
                   " rad/s (a jump in position or a tiny time step)");
        }
      }
    }
  }
  if (!layout.has_pose) demo.pose = poses_from_positions(robot, demo.position);
  return demo;
}

void append_number(std::string& out, double v) {
  char buf[32];
  // Same text as printf("%.9g"), but independent of the C locale.
  const auto result = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 9);
  out.append(buf, result.ptr);
}

}  // namespace

Demonstration parse_demo_csv(std::istream& in, const std::string& source_name,
                             const RobotModel& robot) {
  // A stream may not be seekable, so keep its text for the second pass.
  std::string content;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof(buffer)) || in.gcount() > 0) {
    content.append(buffer, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(source_name, 0, "", "read error");
  return parse_lines([&] { return TextLines(content, source_name); }, source_name, robot);
}

Demonstration load_demo_csv(const std::filesystem::path& path, const RobotModel& robot) {
  InputFile in(path, InputKind::kDemoCsv);
  return parse_lines([&] { return StreamLines(in); }, in.source(), robot);
}

void write_demo_csv(const std::filesystem::path& path, const Demonstration& demo,
                    const RobotModel& robot) {
  const auto t = static_cast<Eigen::Index>(demo.size());
  const auto n = static_cast<Eigen::Index>(robot.dof());
  if (demo.position.rows() != t || demo.position.cols() != n || demo.velocity.rows() != t ||
      demo.velocity.cols() != n || demo.pose.rows() != t || demo.pose.cols() != kPoseDim) {
    throw std::invalid_argument("write_demo_csv: demonstration '" + demo.name +
                                "' does not match robot '" + robot.name + "' (" +
                                std::to_string(n) + " joints, " + std::to_string(t) +
                                " samples): position, velocity and pose sizes differ");
  }
  std::string out;
  out += "time";
  for (const JointSpec& j : robot.joints) out += "," + j.name + ".pos";
  for (const JointSpec& j : robot.joints) out += "," + j.name + ".vel";
  for (const char* c : kPoseColumns) out += std::string(",") + c;
  out += "\n";
  out.reserve(out.size() + static_cast<std::size_t>(t) * static_cast<std::size_t>(2 * n + 5) * 14);
  for (Eigen::Index i = 0; i < t; ++i) {
    append_number(out, demo.time[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < n; ++j) {
      out += ',';
      append_number(out, demo.position(i, j));
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      out += ',';
      append_number(out, demo.velocity(i, j));
    }
    for (Eigen::Index k = 0; k < kPoseDim; ++k) {
      out += ',';
      append_number(out, demo.pose(i, k));
    }
    out += '\n';
  }
  write_file_atomic(path, out);
}

}  // namespace coteach::io
