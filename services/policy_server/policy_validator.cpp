#include "policy_validator.hpp"

namespace coteach::policy_server {

PolicyValidator::PolicyValidator(const PolicySwitch& policies, std::function<void()> on_validated)
    : policies_(policies), on_validated_(std::move(on_validated)), thread_([this] { loop(); }) {}

PolicyValidator::~PolicyValidator() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void PolicyValidator::offer(PolicyOffer offer) {
  {
    std::lock_guard lock(mutex_);
    offered_.push_back(std::move(offer));
    ++in_flight_;
  }
  cv_.notify_one();
}

std::size_t PolicyValidator::in_flight() const {
  std::lock_guard lock(mutex_);
  return in_flight_;
}

bool PolicyValidator::ready() const {
  std::lock_guard lock(mutex_);
  return !validated_.empty();
}

std::optional<ValidatedVersion> PolicyValidator::take() {
  std::lock_guard lock(mutex_);
  if (validated_.empty()) return std::nullopt;
  ValidatedVersion v = std::move(validated_.front());
  validated_.pop_front();
  --in_flight_;
  return v;
}

void PolicyValidator::loop() {
  for (;;) {
    PolicyOffer o;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || !offered_.empty(); });
      if (stop_) return;
      o = std::move(offered_.front());
      offered_.pop_front();
    }
    ValidatedVersion v = policies_.validate(o.version, o.text, o.source, o.expected_hash);
    {
      std::lock_guard lock(mutex_);
      validated_.push_back(std::move(v));
    }
    if (on_validated_) on_validated_();
  }
}

}  // namespace coteach::policy_server
