#pragma once
// The one way input files are read (docs/formats.md, "Reading input files"):
// - only regular files: a directory, FIFO, socket or device is refused before anything could
//   block on it (stat first, then open with O_NONBLOCK, then fstat the open file);
// - a size limit per kind of file, checked before reading, configurable
//   (COTEACH_INPUT_LIMITS="policy=8M,csv=2G" or `coteach --input-limit KIND=SIZE`);
// - every file read is remembered (device and inode), so that an output can be refused when it
//   is one of the run's own inputs (refuse_overwriting_input).
// Errors are io::InputError naming the file and the limit that was hit.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace coteach::io {

enum class InputKind {
  kRobot,           ///< robot description (YAML)
  kManifest,        ///< dataset manifest (YAML)
  kDemoCsv,         ///< demonstration recording (CSV)
  kLabels,          ///< primitive labels (CSV)
  kPolicy,          ///< policy file (YAML)
  kConfig,          ///< training, study and service configuration files (YAML)
  kJournal,         ///< ingest's recording journal (JSON lines)
};
inline constexpr std::size_t kInputKinds = 7;

/// The name used in COTEACH_INPUT_LIMITS and in messages: robot, manifest, csv, labels, policy,
/// config, journal.
const char* input_kind_name(InputKind kind);

struct InputLimits {
  std::uint64_t max_bytes[kInputKinds];  ///< per kind, [bytes]
  std::size_t max_line_bytes;            ///< longest CSV / JSON line [bytes]
  std::size_t max_yaml_depth;            ///< deepest nesting of YAML sequences and mappings
};

/// The defaults (docs/formats.md): robot 1 MiB, manifest 16 MiB, csv 1 GiB, labels 1 GiB,
/// policy 4 MiB, config 1 MiB, journal 256 MiB; lines 64 KiB; YAML depth 64.
InputLimits default_input_limits();

/// The process's limits: the defaults with COTEACH_INPUT_LIMITS applied (on first use).
/// Throws InputError("COTEACH_INPUT_LIMITS", 0, KIND, ...) for a malformed variable.
const InputLimits& input_limits();

/// Applies "KIND=SIZE[,KIND=SIZE...]" (SIZE: bytes with an optional K, M or G suffix, binary;
/// KIND: a kind name, or `line` for max_line_bytes) on top of the current limits. Throws
/// InputError(source, 0, field, ...) naming the bad entry.
void set_input_limits(std::string_view spec, const std::string& source = "command line",
                      const std::string& field = "--input-limit");

/// A regular file open for reading. Move-only; closes on destruction.
class InputFile {
 public:
  /// Refuses anything but a regular file, and a file larger than the kind's limit.
  InputFile(const std::filesystem::path& path, InputKind kind);
  ~InputFile();
  InputFile(InputFile&& other) noexcept;
  InputFile& operator=(InputFile&&) = delete;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  std::uint64_t size() const { return size_; }
  const std::string& source() const { return source_; }
  InputKind kind() const { return kind_; }
  /// Reads up to n bytes at the current position; 0 at the end. A file that grows past its limit
  /// while being read is an InputError.
  std::size_t read(char* buffer, std::size_t n);
  /// Back to the first byte.
  void rewind();
  /// Everything from the current position to the end (bounded by the kind's limit).
  std::string read_all();

 private:
  int fd_ = -1;
  std::string source_;
  InputKind kind_;
  std::uint64_t size_ = 0;
  std::uint64_t consumed_ = 0;
};

/// The file's bytes: InputFile(path, kind).read_all().
std::string read_input_file(const std::filesystem::path& path, InputKind kind);

/// Why path cannot be read as a regular file ("is a directory", "is a FIFO (named pipe)", "does
/// not exist", ...), or empty when it is a regular file. Never opens the file.
std::string not_a_regular_file(const std::filesystem::path& path);

/// A file this process has read (identity at the time it was opened).
struct InputIdentity {
  std::uint64_t device = 0;
  std::uint64_t inode = 0;
  std::string path;
};
std::vector<InputIdentity> inputs_read();

/// Refuses an output path that would destroy an input of this run: path (following symlinks)
/// is the same file (device and inode, so hard links count) as a file read so far, or a
/// directory. Throws InputError("command line", 0, option, ...). A missing path is fine.
void refuse_overwriting_input(const std::filesystem::path& path, const std::string& option);

/// text cut to at most max_bytes for a message: longer text keeps its first bytes and says how
/// long it was ("abc… (5000000 bytes)"); never splits a UTF-8 sequence.
std::string excerpt(std::string_view text, std::size_t max_bytes = 64);

/// Throws InputError when a YAML text nests deeper than the limit or uses anchors / aliases
/// (no coteach file needs them; an alias "bomb" of a few lines expands into billions of nodes).
/// Syntax errors are left to the real parser. source names the file in messages.
void check_yaml_shape(const std::string& text, const std::string& source);

}  // namespace coteach::io
