#include "coteach/app/policy_store.hpp"

#include <algorithm>
#include <cstdio>
#include <regex>
#include <stdexcept>

#include "coteach/io/atomic_file.hpp"

namespace coteach::app {

std::filesystem::path held_back_marker(const StoreEntry& entry) {
  std::filesystem::path p = entry.path;
  return p.replace_extension(".held");
}

bool is_held_back(const StoreEntry& entry) {
  return std::filesystem::exists(held_back_marker(entry));
}

void mark_held_back(const StoreEntry& entry, const std::string& reason) {
  io::write_file_atomic(held_back_marker(entry), reason + "\n");
}

std::string store_file_name(std::uint64_t version) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "policy-v%06llu.yaml", static_cast<unsigned long long>(version));
  return buf;
}

std::vector<StoreEntry> scan_store(const std::filesystem::path& dir) {
  std::vector<StoreEntry> out;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  static const std::regex kName(R"(policy-v([0-9]{6,19})\.yaml)");
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || !std::regex_match(name, m, kName)) continue;
    try {
      out.push_back({std::stoull(m[1].str()), entry.path()});
    } catch (const std::out_of_range&) {
      continue;  // not a version this code could have written
    }
  }
  std::sort(out.begin(), out.end(),
            [](const StoreEntry& a, const StoreEntry& b) { return a.version < b.version; });
  return out;
}

StoreEntry store_new_version(const std::filesystem::path& dir, const std::string& text,
                             std::uint64_t min_version) {
  std::filesystem::create_directories(dir);
  const auto entries = scan_store(dir);
  std::uint64_t version = std::max<std::uint64_t>(
      min_version, entries.empty() ? 1 : entries.back().version + 1);
  // Bounded: each failure means another writer stored that version concurrently.
  for (int attempt = 0; attempt < 100; ++attempt, ++version) {
    const auto path = dir / store_file_name(version);
    try {
      io::write_file_new(path, text);
      return {version, path};
    } catch (const io::FileExistsError&) {
      continue;
    }
  }
  throw std::runtime_error("policy store " + dir.string() + ": no free version after 100 tries");
}

}  // namespace coteach::app
