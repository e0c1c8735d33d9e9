#include "coteach/io/text_file.hpp"

namespace coteach::io {

std::string read_text_file(const std::filesystem::path& path, InputKind kind) {
  return read_input_file(path, kind);
}

std::optional<std::filesystem::file_time_type> last_modified(const std::filesystem::path& path) {
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(path, ec);
  if (ec) return std::nullopt;
  return t;
}

}  // namespace coteach::io
