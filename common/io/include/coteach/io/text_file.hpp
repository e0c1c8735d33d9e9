#pragma once
// Reading whole input files, with the project's error type.
#include <filesystem>
#include <optional>
#include <string>

#include "coteach/io/input_file.hpp"

namespace coteach::io {

/// The file's bytes, read through the input layer (coteach/io/input_file.hpp): regular files only,
/// at most the kind's size limit. Throws InputError(path, 0, "", why).
std::string read_text_file(const std::filesystem::path& path, InputKind kind);

/// The file's modification time, or nullopt when it cannot be inspected (e.g. missing); for
/// services that watch an input for changes.
std::optional<std::filesystem::file_time_type> last_modified(const std::filesystem::path& path);

}  // namespace coteach::io
