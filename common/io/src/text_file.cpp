#include "coteach/io/text_file.hpp"

#include <fstream>
#include <sstream>

#include "coteach/io/error.hpp"

namespace coteach::io {

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, "", "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), 0, "", "cannot read file");
  return ss.str();
}

std::optional<std::filesystem::file_time_type> last_modified(const std::filesystem::path& path) {
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(path, ec);
  if (ec) return std::nullopt;
  return t;
}

}  // namespace coteach::io
