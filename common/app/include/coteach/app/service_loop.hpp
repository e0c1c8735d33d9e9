#pragma once
// The loop-and-stop skeleton every service node shares. A ServiceLoop owns the wake-up (readers
// notify it; stop() wakes it), the heartbeat on rt/coteach/status (every status period, and at
// once when the policy version or the last error changes), the counters and the last error, and
// the stop sequence (a STOPPING status, flushed within a bound). A node registers a tick and
// nothing more:
//
//   loop_.run([this] { return stop_requested(); }, 50ms, [this](auto now) { step(now); });
//
// Threading: everything but wake() and notifier() belongs to the thread that calls run() (or to
// whoever holds the node's own lock around the calls); wake() may be called from any thread.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"

namespace coteach::app {

using Counters = std::map<std::string, std::uint64_t>;

struct ServiceLoopOptions {
  std::chrono::milliseconds status_period{1000};
  /// While there is a last error the state is DEGRADED (else RUNNING). A service that reports
  /// no errors of its own (the display) may report RUNNING regardless.
  bool degraded_on_error = true;
  std::chrono::milliseconds flush_timeout{200};  ///< bound on the final status's delivery
};

class ServiceLoop {
 public:
  using Tick = std::function<void(dds::Clock::time_point now)>;

  ServiceLoop(dds::Participant& participant, std::string service_name,
              ServiceLoopOptions options = {});

  /// The next wait lasts at most this long (from the tick that calls it; for work on a
  /// schedule, such as the display's frames).
  void wake_within(std::chrono::milliseconds wait) { next_wait_ = std::min(next_wait_, wait); }

  /// For Reader::set_notify: wakes the loop when a sample arrives. Any thread.
  std::function<void()> notifier();
  /// Wakes the loop (a node's on_stop() calls it). Any thread.
  void wake() { wakeup_.notify(); }

  Counters& counters() { return counters_; }
  std::uint64_t& counter(const std::string& name) { return counters_[name]; }

  /// Records the last error and logs it (error or warning level).
  void error(const std::string& message);
  void warning(const std::string& message);
  /// Records the last error without logging it (it was logged where it arose).
  void set_error(std::string message) { last_error_ = std::move(message); }
  void clear_error() { last_error_.clear(); }
  const std::string& last_error() const { return last_error_; }

  void set_policy_version(std::uint64_t version) { policy_version_ = version; }

  /// The state reported while running (options().degraded_on_error).
  msg::ServiceState running_state() const;
  /// Publishes a status now.
  void publish(msg::ServiceState state);

  /// Publishes RUNNING, then until stop() is true: waits for a wake-up or at most max_wait (call
  /// wake_within(0ms) before run() for a first tick at once), calls tick, and publishes the
  /// running state when the period is due or the version or error changed. Then publishes
  /// STOPPING and waits (bounded) for it to be delivered.
  void run(const std::function<bool()>& stop, std::chrono::milliseconds max_wait,
           const Tick& tick);

  const ServiceLoopOptions& options() const { return options_; }

 private:
  ServiceLoopOptions options_;
  dds::Wakeup wakeup_;
  StatusReporter status_;
  Counters counters_;
  std::string last_error_;
  std::uint64_t policy_version_ = 0;
  std::string reported_error_;
  std::uint64_t reported_version_ = 0;
  std::chrono::milliseconds next_wait_ = std::chrono::milliseconds::max();
};

}  // namespace coteach::app
