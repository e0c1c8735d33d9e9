#pragma once
// The ingest journal: an append-only JSON-lines file of what ingest announced and published
// (docs/formats.md, "Ingest journal"). It keeps dataset revisions monotonic across restarts and
// records which demonstrations were served to whom. Pure C++ (no DDS).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace coteach::ingest {

struct JournalDemo {
  std::string id;            ///< demo id (CSV file stem)
  std::string file;          ///< CSV file, relative to the dataset directory
  std::uint64_t samples = 0;
  std::string sha256;        ///< of the CSV file's bytes
  bool operator==(const JournalDemo&) const = default;
};

class Journal {
 public:
  /// Opens (creating if needed) and reads the journal. A torn last line (no newline: the process
  /// died while writing it) is dropped with a warning; any other unreadable line is an
  /// io::InputError naming file, line and field.
  explicit Journal(std::filesystem::path path);

  std::uint64_t revision(const std::string& dataset) const;
  /// The demo list of the dataset's last announcement (empty if none).
  const std::vector<JournalDemo>& announced(const std::string& dataset) const;
  std::uint64_t published_count() const { return published_; }
  const std::filesystem::path& path() const { return path_; }

  /// Each appends one line and flushes it to disk (fsync) before returning.
  void record_announcement(const std::string& dataset, std::uint64_t revision,
                           const std::vector<JournalDemo>& demos, double stamp);
  void record_publication(const std::string& dataset, std::uint64_t revision,
                          const std::string& demo_id, std::uint64_t samples,
                          const std::string& reason, double stamp);

 private:
  void append(const std::string& line);

  struct Entry {
    std::uint64_t revision = 0;
    std::vector<JournalDemo> demos;
  };
  std::filesystem::path path_;
  std::vector<std::pair<std::string, Entry>> datasets_;
  std::uint64_t published_ = 0;
  static const std::vector<JournalDemo> kNone;
};

}  // namespace coteach::ingest
