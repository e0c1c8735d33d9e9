#pragma once
// Validation of offered policy versions on a thread of its own: parsing a policy takes tens of
// ms, during which the policy server keeps answering live states. Pure C++ (no DDS).
//
// Threading: offer(), in_flight() and take() may be called from any thread; the validator's
// thread only runs PolicySwitch::validate (const, reads the robot) and the on_validated callback.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "policy_switch.hpp"

namespace coteach::policy_server {

struct PolicyOffer {
  std::uint64_t version = 0;
  std::string text;
  std::string source;         ///< "dds:<producer>"
  std::string expected_hash;  ///< the content hash the offer names
};

class PolicyValidator {
 public:
  /// on_validated: called on the validator's thread after each validation (a wake-up).
  PolicyValidator(const PolicySwitch& policies, std::function<void()> on_validated);
  ~PolicyValidator();  ///< stops the thread; offers not yet validated are dropped
  PolicyValidator(const PolicyValidator&) = delete;
  PolicyValidator& operator=(const PolicyValidator&) = delete;

  void offer(PolicyOffer offer);
  /// Offered and not yet taken (queued, parsing or validated).
  std::size_t in_flight() const;
  /// A validated version is ready to be taken.
  bool ready() const;
  /// The oldest validated version, in offer order; nullopt if none is ready.
  std::optional<ValidatedVersion> take();

 private:
  void loop();

  const PolicySwitch& policies_;
  std::function<void()> on_validated_;
  mutable std::mutex mutex_;  // guards the queues, the counts and stop_
  std::condition_variable cv_;
  std::deque<PolicyOffer> offered_;
  std::deque<ValidatedVersion> validated_;
  std::size_t in_flight_ = 0;
  bool stop_ = false;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace coteach::policy_server
