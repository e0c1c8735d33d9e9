#pragma once
// Crash-safe file writes: readers see either the old file or the complete new one, never a
// partial write.
#include <filesystem>
#include <stdexcept>
#include <string_view>

namespace coteach::io {

/// Thrown by write_file_new when the target already exists.
class FileExistsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes content to a temporary file in the target's directory, fsyncs it, renames it over the
/// target and fsyncs the directory. On failure the temporary file is removed, the target is left
/// as it was, and std::runtime_error naming the path is thrown. A target that is a character
/// device (/dev/null, a terminal) or a FIFO is written to directly and stays what it is.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// Like write_file_atomic but never replaces an existing file: the complete temporary file is
/// hard-linked to the target, which fails atomically if the target exists (also when another
/// process creates it concurrently). Throws FileExistsError in that case.
void write_file_new(const std::filesystem::path& path, std::string_view content);

}  // namespace coteach::io
