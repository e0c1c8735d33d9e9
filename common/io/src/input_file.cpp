#include "coteach/io/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/parser.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <set>
#include <sstream>
#include <utility>

#include "coteach/io/error.hpp"

namespace coteach::io {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kKiB = 1024;
constexpr std::uint64_t kMiB = 1024 * kKiB;
constexpr std::uint64_t kGiB = 1024 * kMiB;

constexpr const char* kKindNames[kInputKinds] = {"robot",  "manifest", "csv",    "labels",
                                                 "policy", "config",   "journal"};

std::string size_text(std::uint64_t bytes) {
  char buf[64];
  if (bytes >= kGiB && bytes % kGiB == 0) {
    std::snprintf(buf, sizeof buf, "%llu GiB", static_cast<unsigned long long>(bytes / kGiB));
  } else if (bytes >= kMiB && bytes % kMiB == 0) {
    std::snprintf(buf, sizeof buf, "%llu MiB", static_cast<unsigned long long>(bytes / kMiB));
  } else if (bytes >= kKiB && bytes % kKiB == 0) {
    std::snprintf(buf, sizeof buf, "%llu KiB", static_cast<unsigned long long>(bytes / kKiB));
  } else {
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(bytes));
  }
  return buf;
}

std::mutex& limits_mutex() {
  static std::mutex m;
  return m;
}

InputLimits& mutable_limits() {
  static InputLimits limits = [] {
    InputLimits l = default_input_limits();
    return l;
  }();
  static bool env_applied = false;
  if (!env_applied) {
    env_applied = true;
    if (const char* env = std::getenv("COTEACH_INPUT_LIMITS"); env && *env) {
      set_input_limits(env, "COTEACH_INPUT_LIMITS", "");
    }
  }
  return limits;
}

std::string file_type(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

[[noreturn]] void refuse(const std::string& source, const std::string& message) {
  throw InputError(source, 0, "", message);
}

struct Registry {
  std::mutex mutex;
  std::set<std::pair<std::uint64_t, std::uint64_t>> seen;
  std::vector<InputIdentity> files;
};

Registry& registry() {
  static Registry r;
  return r;
}

// Long-running services read ever new files (recordings, stored versions); the registry only
// serves the offline command's output check, so it stops growing at this size.
constexpr std::size_t kMaxRegistered = 100000;

void remember(const struct stat& st, const std::string& path) {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  if (r.files.size() >= kMaxRegistered) return;
  const auto key = std::make_pair(static_cast<std::uint64_t>(st.st_dev),
                                  static_cast<std::uint64_t>(st.st_ino));
  if (r.seen.insert(key).second) r.files.push_back({key.first, key.second, path});
}

}  // namespace

const char* input_kind_name(InputKind kind) { return kKindNames[static_cast<std::size_t>(kind)]; }

InputLimits default_input_limits() {
  InputLimits l{};
  l.max_bytes[static_cast<std::size_t>(InputKind::kRobot)] = 1 * kMiB;
  l.max_bytes[static_cast<std::size_t>(InputKind::kManifest)] = 16 * kMiB;
  l.max_bytes[static_cast<std::size_t>(InputKind::kDemoCsv)] = 1 * kGiB;
  l.max_bytes[static_cast<std::size_t>(InputKind::kLabels)] = 1 * kGiB;
  l.max_bytes[static_cast<std::size_t>(InputKind::kPolicy)] = 4 * kMiB;
  l.max_bytes[static_cast<std::size_t>(InputKind::kConfig)] = 1 * kMiB;
  l.max_bytes[static_cast<std::size_t>(InputKind::kJournal)] = 256 * kMiB;
  l.max_line_bytes = 64 * kKiB;
  l.max_yaml_depth = 64;
  return l;
}

const InputLimits& input_limits() {
  std::lock_guard lock(limits_mutex());
  return mutable_limits();
}

void set_input_limits(std::string_view spec, const std::string& source, const std::string& field) {
  InputLimits& limits = mutable_limits();
  InputLimits next = limits;
  while (!spec.empty()) {
    const std::size_t comma = spec.find(',');
    const std::string_view item = spec.substr(0, comma);
    spec = comma == std::string_view::npos ? std::string_view() : spec.substr(comma + 1);
    const std::size_t eq = item.find('=');
    const std::string name(item.substr(0, eq));
    const std::string where = field.empty() ? name : field;
    if (eq == std::string_view::npos) {
      throw InputError(source, 0, where, "expected KIND=SIZE, found '" + excerpt(item) + "'");
    }
    std::string_view value = item.substr(eq + 1);
    std::uint64_t unit = 1;
    if (!value.empty()) {
      switch (value.back()) {
        case 'K': case 'k': unit = kKiB; break;
        case 'M': case 'm': unit = kMiB; break;
        case 'G': case 'g': unit = kGiB; break;
        default: break;
      }
      if (unit != 1) value.remove_suffix(1);
    }
    std::uint64_t n = 0;
    const auto r = std::from_chars(value.data(), value.data() + value.size(), n);
    if (value.empty() || r.ec != std::errc() || r.ptr != value.data() + value.size() || n == 0 ||
        n > (std::uint64_t{1} << 50) / unit) {
      throw InputError(source, 0, where,
                       "size '" + excerpt(item.substr(eq + 1)) +
                           "' is not a positive number of bytes (suffix K, M or G allowed, "
                           "at most 1024 TiB)");
    }
    n *= unit;
    bool known = false;
    for (std::size_t k = 0; k < kInputKinds; ++k) {
      if (name == kKindNames[k]) {
        next.max_bytes[k] = n;
        known = true;
      }
    }
    if (name == "line") {
      next.max_line_bytes = static_cast<std::size_t>(n);
      known = true;
    } else if (name == "yaml_depth") {
      next.max_yaml_depth = static_cast<std::size_t>(std::min<std::uint64_t>(n, 10000));
      known = true;
    }
    if (!known) {
      std::string names;
      for (const char* k : kKindNames) names += std::string(names.empty() ? "" : ", ") + k;
      throw InputError(source, 0, where,
                       "unknown kind '" + excerpt(name) + "' (expected " + names +
                           ", line or yaml_depth)");
    }
  }
  limits = next;
}

std::string not_a_regular_file(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) return "does not exist";
    return std::string("cannot be inspected: ") + std::strerror(errno);
  }
  if (!S_ISREG(st.st_mode)) return "is " + file_type(st.st_mode) + "; only regular files are read";
  return {};
}

InputFile::InputFile(const fs::path& path, InputKind kind) : source_(path.string()), kind_(kind) {
  // stat before open: opening a FIFO without a writer would block, a device may never end.
  if (const std::string why = not_a_regular_file(path); !why.empty()) refuse(source_, why);
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd_ < 0) refuse(source_, std::string("cannot open file: ") + std::strerror(errno));
  struct stat st {};
  // The name may have been replaced between stat and open: judge the file actually opened.
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    refuse(source_, "is not a regular file; only regular files are read");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
  const std::uint64_t limit = input_limits().max_bytes[static_cast<std::size_t>(kind)];
  if (size_ > limit) {
    ::close(fd_);
    fd_ = -1;
    refuse(source_, "is " + std::to_string(size_) + " bytes, more than the limit of " +
                        size_text(limit) + " for " + input_kind_name(kind) +
                        " files (raise it with COTEACH_INPUT_LIMITS=" + input_kind_name(kind) +
                        "=SIZE)");
  }
  remember(st, source_);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

InputFile::InputFile(InputFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      source_(std::move(other.source_)),
      kind_(other.kind_),
      size_(other.size_),
      consumed_(other.consumed_) {}

std::size_t InputFile::read(char* buffer, std::size_t n) {
  for (;;) {
    const ssize_t got = ::read(fd_, buffer, n);
    if (got < 0) {
      if (errno == EINTR) continue;
      refuse(source_, std::string("read error: ") + std::strerror(errno));
    }
    consumed_ += static_cast<std::uint64_t>(got);
    const std::uint64_t limit = input_limits().max_bytes[static_cast<std::size_t>(kind_)];
    if (consumed_ > limit) {
      refuse(source_, std::string("has more than the limit of ") + size_text(limit) + " for " +
                          input_kind_name(kind_) + " files (it grew while being read)");
    }
    return static_cast<std::size_t>(got);
  }
}

void InputFile::rewind() {
  if (::lseek(fd_, 0, SEEK_SET) != 0) {
    refuse(source_, std::string("cannot seek: ") + std::strerror(errno));
  }
  consumed_ = 0;
}

std::string InputFile::read_all() {
  std::string out;
  out.reserve(static_cast<std::size_t>(size_));
  char buffer[1 << 16];
  for (;;) {
    const std::size_t got = read(buffer, sizeof buffer);
    if (got == 0) break;
    out.append(buffer, got);
  }
  return out;
}

std::string read_input_file(const fs::path& path, InputKind kind) {
  InputFile file(path, kind);
  return file.read_all();
}

std::vector<InputIdentity> inputs_read() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  return r.files;
}

void refuse_overwriting_input(const fs::path& path, const std::string& option) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;  // does not exist (yet): cannot be an input
  if (S_ISDIR(st.st_mode)) {
    throw InputError("command line", 0, option,
                     "'" + excerpt(path.string(), 256) + "' is a directory, not a file");
  }
  for (const InputIdentity& in : inputs_read()) {
    if (in.device == static_cast<std::uint64_t>(st.st_dev) &&
        in.inode == static_cast<std::uint64_t>(st.st_ino)) {
      throw InputError("command line", 0, option,
                       "'" + excerpt(path.string(), 256) + "' is the input file '" +
                           excerpt(in.path, 256) +
                           "' of this run (same file); refusing to overwrite it");
    }
  }
}

std::string excerpt(std::string_view text, std::size_t max_bytes) {
  const bool cut = text.size() > max_bytes;
  std::size_t end = cut ? max_bytes : text.size();
  // Do not end inside a UTF-8 sequence: back up over continuation bytes.
  if (cut) {
    while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  }
  std::string out;
  out.reserve(end + 32);
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (std::size_t i = 0; i < end; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7F) {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (cut) out += "… (" + std::to_string(text.size()) + " bytes)";
  return out;
}

namespace {

struct ShapeError {
  YAML::Mark mark;
  std::string message;
};

class ShapeCheck : public YAML::EventHandler {
 public:
  explicit ShapeCheck(std::size_t max_depth) : max_depth_(max_depth) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { node(mark, anchor); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    throw ShapeError{mark, "YAML aliases (*name) are not supported in coteach files"};
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string&) override {
    node(mark, anchor);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    open(mark, anchor);
  }
  void OnSequenceEnd() override { --depth_; }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    open(mark, anchor);
  }
  void OnMapEnd() override { --depth_; }

 private:
  void node(const YAML::Mark& mark, YAML::anchor_t anchor) {
    if (anchor != YAML::NullAnchor) {
      throw ShapeError{mark, "YAML anchors (&name) are not supported in coteach files"};
    }
  }
  void open(const YAML::Mark& mark, YAML::anchor_t anchor) {
    node(mark, anchor);
    if (++depth_ > max_depth_) {
      throw ShapeError{mark, "nested more than " + std::to_string(max_depth_) +
                                 " levels deep (the limit; no coteach file needs more than 6)"};
    }
  }
  std::size_t max_depth_;
  std::size_t depth_ = 0;
};

}  // namespace

void check_yaml_shape(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  ShapeCheck check(input_limits().max_yaml_depth);
  try {
    YAML::Parser parser(in);
    while (parser.HandleNextDocument(check)) {
    }
  } catch (const ShapeError& e) {
    throw InputError(source, e.mark.line >= 0 ? e.mark.line + 1 : 0, "", e.message);
  } catch (const YAML::Exception&) {
    // Syntax errors are reported by the parser that builds the document, with its wording.
  }
}

}  // namespace coteach::io
