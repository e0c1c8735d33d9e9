#include "coteach/io/error.hpp"

#include <utility>

#include "coteach/io/input_file.hpp"

namespace coteach::io {
namespace {

std::string format_location(const std::string& file, int line, const std::string& field,
                            const std::string& message) {
  std::string out;
  // Every part is bounded: a hostile file can make a field name or a value megabytes long, and
  // the message must stay one readable line.
  if (!file.empty()) {
    out += excerpt(file, 512);
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
  } else if (line > 0) {
    out += "line " + std::to_string(line) + ": ";
  }
  if (!field.empty()) out += "field '" + excerpt(field, 128) + "': ";
  out += excerpt(message, 1024);
  return out;
}

}  // namespace

InputError::InputError(std::string file, int line, std::string field, std::string message)
    : std::runtime_error(format_location(file, line, field, message)),
      file_(std::move(file)),
      line_(line),
      field_(std::move(field)),
      message_(std::move(message)) {}

}  // namespace coteach::io
