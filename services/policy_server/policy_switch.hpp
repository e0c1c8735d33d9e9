#pragma once
// Which policy version the policy server serves: validation of offered versions, hot swap, pin,
// unpin, rollback, and the policy store on disk. Pure C++ (no DDS); one thread (the server's),
// except validate(), which is const and may run on another thread.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/policy_store.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::policy_server {

/// A validated policy version.
struct PolicyVersion {
  std::uint64_t version = 0;
  std::string content_hash;  ///< sha256 of the text up to its content_hash line
  std::string source;        ///< where it came from ("dds:trainer", a store path)
  std::shared_ptr<const InstructionPolicy> policy;
};

/// Outcome of an offer or a command, for logs and the status topic.
struct SwitchResult {
  bool ok = false;         ///< accepted (offer) / applied (command)
  bool activated = false;  ///< the active version changed
  std::string message;     ///< human-readable reason, always set
};

/// An offered version after validation (the expensive part of an offer: parsing the text).
struct ValidatedVersion {
  bool ok = false;
  std::string message;   ///< why rejected (ok = false) or "version N from S"
  PolicyVersion version; ///< ok: the parsed policy
};

using app::scan_store;
using app::store_file_name;
using app::StoreEntry;

class PolicySwitch {
 public:
  /// robot: what every policy must have been trained for (joint count, robot hash).
  /// keep: how many validated versions are kept for pin / rollback (>= 1).
  explicit PolicySwitch(RobotModel robot, std::size_t keep = 8);

  /// Validates text with io::parse_policy against the robot. A valid version newer than the
  /// active one becomes active unless a version is pinned; an older one is only kept. Rejected
  /// (the active version keeps serving): invalid text, a hash that differs from
  /// expected_hash (when not empty), version 0, a known version number with other content.
  /// Offering a known version with the same content again is accepted and changes nothing.
  SwitchResult offer(std::uint64_t version, const std::string& text, const std::string& source,
                     const std::string& expected_hash = "");

  /// The two halves of offer(): validate() parses and checks the text (tens of ms for a
  /// 100 KB policy; reads only the robot, so any thread may call it while another uses the
  /// switch), install() does the rest (known-version check, activation; microseconds).
  ValidatedVersion validate(std::uint64_t version, const std::string& text,
                            const std::string& source, const std::string& expected_hash) const;
  SwitchResult install(ValidatedVersion validated);

  /// Serves `version` (which must be kept) and ignores newer offers until unpin().
  SwitchResult pin(std::uint64_t version);
  /// Follows the newest kept version again (activating it if it is not active).
  SwitchResult unpin();
  /// Serves the newest kept version older than the active one, and pins it.
  SwitchResult rollback();

  /// nullptr before the first valid version.
  const PolicyVersion* active() const;
  bool pinned() const { return pinned_; }
  /// +1 on every change of the active version: the caller rebuilds its Instructors when it
  /// differs from the value it last saw.
  std::uint64_t generation() const { return generation_; }
  /// Versions kept, ascending.
  std::vector<std::uint64_t> versions() const;
  const RobotModel& robot() const { return robot_; }

 private:
  void activate(std::uint64_t version);
  void trim();

  RobotModel robot_;
  std::size_t keep_;
  std::map<std::uint64_t, PolicyVersion> kept_;
  std::optional<std::uint64_t> active_;
  bool pinned_ = false;
  std::uint64_t generation_ = 0;
};

/// Offers store versions newest first until one is accepted (a corrupt newest file must not
/// keep the server without a policy). Returns the messages of every attempt.
std::vector<std::string> load_newest_from_store(PolicySwitch& policies,
                                                const std::filesystem::path& dir);

}  // namespace coteach::policy_server
