#include "coteach/app/service_loop.hpp"

#include <spdlog/spdlog.h>

namespace coteach::app {

ServiceLoop::ServiceLoop(dds::Participant& participant, std::string service_name,
                         ServiceLoopOptions options)
    : options_(options), status_(participant, std::move(service_name)) {}

std::function<void()> ServiceLoop::notifier() {
  return [this] { wakeup_.notify(); };
}

void ServiceLoop::error(const std::string& message) {
  last_error_ = message;
  spdlog::error("{}", message);
}

void ServiceLoop::warning(const std::string& message) {
  last_error_ = message;
  spdlog::warn("{}", message);
}

msg::ServiceState ServiceLoop::running_state() const {
  return options_.degraded_on_error && !last_error_.empty() ? msg::SERVICE_DEGRADED
                                                            : msg::SERVICE_RUNNING;
}

void ServiceLoop::publish(msg::ServiceState state) {
  status_.publish(state, policy_version_, counters_, last_error_);
  reported_error_ = last_error_;
  reported_version_ = policy_version_;
}

void ServiceLoop::run(const std::function<bool()>& stop, std::chrono::milliseconds max_wait,
                      const Tick& tick) {
  publish(running_state());
  auto next_status = dds::Clock::now() + options_.status_period;
  while (!stop()) {
    const auto wait = std::min(max_wait, next_wait_);
    next_wait_ = std::chrono::milliseconds::max();
    if (wait.count() > 0) wakeup_.wait(wait);
    if (stop()) break;
    const auto now = dds::Clock::now();
    tick(now);
    if (now >= next_status || last_error_ != reported_error_ ||
        policy_version_ != reported_version_) {
      publish(running_state());
      next_status = now + options_.status_period;
    }
  }
  publish(msg::SERVICE_STOPPING);
  status_.flush(options_.flush_timeout);
}

}  // namespace coteach::app
