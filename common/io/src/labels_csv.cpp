#include "coteach/io/labels_csv.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>

#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"

namespace coteach::io {
namespace {

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

std::vector<PrimitiveCode> load_labels_csv(const std::filesystem::path& path, std::size_t dof,
                                           const std::vector<double>& time) {
  const std::string file = path.string();
  std::string text = read_input_file(path, InputKind::kLabels);
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // UTF-8 byte order mark
  std::istringstream in(text);
  std::string line;
  std::uint64_t offset = 0;
  int line_no = 0;
  int time_col = -1, prim_col = -1;
  std::size_t columns = 0;
  std::vector<PrimitiveCode> out;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() > input_limits().max_line_bytes) {
      throw InputError(file, line_no, "",
                       "line longer than the limit of " +
                           std::to_string(input_limits().max_line_bytes) +
                           " bytes (it starts at byte offset " + std::to_string(offset) + ")");
    }
    offset += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto fields = split(line);
    if (time_col < 0) {
      for (std::size_t c = 0; c < fields.size(); ++c) {
        if (fields[c] == "time") time_col = static_cast<int>(c);
        if (fields[c] == "primitive") prim_col = static_cast<int>(c);
      }
      if (time_col < 0) throw InputError(file, line_no, "time", "missing column");
      if (prim_col < 0) throw InputError(file, line_no, "primitive", "missing column");
      columns = fields.size();
      continue;
    }
    if (fields.size() != columns) {
      throw InputError(file, line_no, "", "expected " + std::to_string(columns) + " fields, found " +
                                              std::to_string(fields.size()));
    }
    const std::size_t row = out.size();
    if (row >= time.size()) {
      throw InputError(file, line_no, "time", "more label rows than the recording has samples (" +
                                                  std::to_string(time.size()) + ")");
    }
    const std::string_view t = fields[static_cast<std::size_t>(time_col)];
    double v = 0.0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) {
      throw InputError(file, line_no, "time", "'" + excerpt(t) + "' is not a finite number");
    }
    if (std::abs(v - time[row]) > 1e-6) {
      throw InputError(file, line_no, "time", "label time " + excerpt(t) +
                                                  " s does not match the recording's sample " +
                                                  std::to_string(row) + " time");
    }
    try {
      out.push_back(primitive_from_string(fields[static_cast<std::size_t>(prim_col)], dof));
    } catch (const std::invalid_argument& e) {
      throw InputError(file, line_no, "primitive", e.what());
    }
  }
  if (time_col < 0) throw InputError(file, 0, "", "empty label file (no header row)");
  if (out.size() != time.size()) {
    throw InputError(file, line_no, "time", "labels for " + std::to_string(out.size()) +
                                                " samples, the recording has " +
                                                std::to_string(time.size()));
  }
  return out;
}

}  // namespace coteach::io
