#pragma once
// The one exception type for bad input files: it names the file, the line and the field so that
// a user can fix the file without reading the code.
#include <stdexcept>
#include <string>

namespace coteach::io {

class InputError : public std::runtime_error {
 public:
  /// line: 1-based physical line, 0 when unknown or when the problem concerns the whole file.
  /// field: path of the offending field ("joints[2].max_velocity", a CSV column name), may be
  /// empty. what() is "FILE:LINE: field 'FIELD': MESSAGE" with empty parts left out.
  InputError(std::string file, int line, std::string field, std::string message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }
  /// The message without the location prefix.
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string field_;
  std::string message_;
};

}  // namespace coteach::io
