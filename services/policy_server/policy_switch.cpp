#include "policy_switch.hpp"

#include <fstream>
#include <sstream>

#include "coteach/io/error.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/text_file.hpp"

namespace coteach::policy_server {
namespace {

std::string short_hash(const std::string& hash) { return hash.substr(0, 12); }

}  // namespace

PolicySwitch::PolicySwitch(RobotModel robot, std::size_t keep)
    : robot_(std::move(robot)), keep_(keep < 1 ? 1 : keep) {}

const PolicyVersion* PolicySwitch::active() const {
  return active_ ? &kept_.at(*active_) : nullptr;
}

std::vector<std::uint64_t> PolicySwitch::versions() const {
  std::vector<std::uint64_t> out;
  for (const auto& [v, p] : kept_) out.push_back(v);
  return out;
}

void PolicySwitch::activate(std::uint64_t version) {
  if (active_ == version) return;
  active_ = version;
  ++generation_;
}

void PolicySwitch::trim() {
  // Drop the oldest versions beyond `keep`, but never the active one.
  while (kept_.size() > keep_) {
    auto oldest = kept_.begin();
    if (active_ && oldest->first == *active_) ++oldest;
    if (oldest == kept_.end()) return;
    kept_.erase(oldest);
  }
}

ValidatedVersion PolicySwitch::validate(std::uint64_t version, const std::string& text,
                                        const std::string& source,
                                        const std::string& expected_hash) const {
  const std::string what = "version " + std::to_string(version) + " from " + source;
  if (version == 0) return {false, what + " rejected: version must be >= 1", {}};
  std::shared_ptr<const InstructionPolicy> policy;
  std::string hash;
  try {
    policy =
        std::make_shared<const InstructionPolicy>(io::parse_policy(text, source, &robot_, &hash));
  } catch (const std::exception& e) {
    return {false, what + " rejected: " + e.what(), {}};
  }
  if (!expected_hash.empty() && expected_hash != hash) {
    return {false,
            what + " rejected: announced hash " + short_hash(expected_hash) +
                " differs from the content's " + short_hash(hash),
            {}};
  }
  return {true, what, PolicyVersion{version, hash, source, std::move(policy)}};
}

SwitchResult PolicySwitch::install(ValidatedVersion validated) {
  if (!validated.ok) return {false, false, validated.message};
  const std::string& what = validated.message;
  const std::uint64_t version = validated.version.version;
  const std::string hash = validated.version.content_hash;
  if (auto it = kept_.find(version); it != kept_.end()) {
    if (it->second.content_hash != hash) {
      return {false, false,
              what + " rejected: version already known with other content (" +
                  short_hash(it->second.content_hash) + ")"};
    }
    return {true, false, what + " already known"};
  }
  kept_[version] = std::move(validated.version);
  std::string message = what + " (" + short_hash(hash) + ") accepted";
  bool activated = false;
  if (pinned_) {
    message += "; kept, version " + std::to_string(*active_) + " is pinned";
  } else if (!active_ || version > *active_) {
    activate(version);
    activated = true;
    message += " and active";
  } else {
    message += "; kept, older than active version " + std::to_string(*active_);
  }
  trim();
  return {true, activated, message};
}

SwitchResult PolicySwitch::offer(std::uint64_t version, const std::string& text,
                                 const std::string& source, const std::string& expected_hash) {
  return install(validate(version, text, source, expected_hash));
}

SwitchResult PolicySwitch::pin(std::uint64_t version) {
  if (!kept_.count(version)) {
    return {false, false, "pin " + std::to_string(version) + " refused: version not kept"};
  }
  const bool change = active_ != version;
  activate(version);
  pinned_ = true;
  return {true, change, "version " + std::to_string(version) + " pinned"};
}

SwitchResult PolicySwitch::unpin() {
  pinned_ = false;
  if (kept_.empty()) return {true, false, "unpinned; no version kept"};
  const std::uint64_t newest = kept_.rbegin()->first;
  const bool change = active_ != newest;
  activate(newest);
  return {true, change, "unpinned; serving newest version " + std::to_string(newest)};
}

SwitchResult PolicySwitch::rollback() {
  if (!active_) return {false, false, "rollback refused: no active version"};
  auto it = kept_.find(*active_);
  if (it == kept_.begin()) {
    return {false, false,
            "rollback refused: no kept version older than " + std::to_string(*active_)};
  }
  --it;
  const std::uint64_t from = *active_;
  activate(it->first);
  pinned_ = true;
  return {true, true,
          "rolled back from version " + std::to_string(from) + " to " +
              std::to_string(it->first) + " (pinned)"};
}

std::vector<std::string> load_newest_from_store(PolicySwitch& policies,
                                                const std::filesystem::path& dir) {
  std::vector<std::string> messages;
  const auto entries = scan_store(dir);
  for (auto it = entries.rbegin(); it != entries.rend(); ++it) {
    if (app::is_held_back(*it)) {
      // The trainer's publish gate found that this version's instructions do not carry the
      // task: never served, not even as the fallback.
      messages.push_back("version " + std::to_string(it->version) +
                         " skipped: held back by the trainer's publish gate (" +
                         app::held_back_marker(*it).string() + ")");
      continue;
    }
    std::string text;
    try {
      text = io::read_text_file(it->path, io::InputKind::kPolicy);
    } catch (const io::InputError& e) {
      messages.push_back(std::string("version ") + std::to_string(it->version) +
                         " skipped: " + e.what());
      continue;
    }
    const SwitchResult r = policies.offer(it->version, text, it->path.string());
    messages.push_back(r.message);
    if (r.ok) break;
  }
  return messages;
}

}  // namespace coteach::policy_server
