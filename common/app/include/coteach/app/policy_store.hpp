#pragma once
// The policy store (config key `model_store`): a directory holding every policy version ever
// published, one file per version, written atomically and never overwritten (the trainer
// writes, the policy server reads at start when no policy arrives over DDS).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace coteach::app {

/// "policy-v000042.yaml": zero-padded, so names sort like versions.
std::string store_file_name(std::uint64_t version);

struct StoreEntry {
  std::uint64_t version = 0;
  std::filesystem::path path;
};

/// Policy files of a store directory (names as store_file_name), ascending by version; other
/// files are ignored. A missing directory is an empty store.
std::vector<StoreEntry> scan_store(const std::filesystem::path& dir);

/// "policy-v000042.held": beside a version the trainer's publish gate held back; it holds the
/// reason. The policy server's fallback to the store skips such versions.
std::filesystem::path held_back_marker(const StoreEntry& entry);
/// Whether the trainer held this version back.
bool is_held_back(const StoreEntry& entry);
/// Marks the version held back (atomically written reason). Throws std::runtime_error on I/O
/// failure.
void mark_held_back(const StoreEntry& entry, const std::string& reason);

/// Writes text as the next version (newest + 1, at least min_version) with io::write_file_new,
/// creating the directory if needed; when another writer takes that version first, tries the
/// next. Returns the stored entry. Throws std::runtime_error on I/O failure.
StoreEntry store_new_version(const std::filesystem::path& dir, const std::string& text,
                             std::uint64_t min_version = 1);

}  // namespace coteach::app
