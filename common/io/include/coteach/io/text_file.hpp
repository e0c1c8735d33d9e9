#pragma once
// Reading whole input files, with the project's error type.
#include <filesystem>
#include <optional>
#include <string>

namespace coteach::io {

/// The file's bytes. Throws InputError(path, 0, "", "cannot open file" / "cannot read file").
std::string read_text_file(const std::filesystem::path& path);

/// The file's modification time, or nullopt when it cannot be inspected (e.g. missing); for
/// services that watch an input for changes.
std::optional<std::filesystem::file_time_type> last_modified(const std::filesystem::path& path);

}  // namespace coteach::io
