#include "display_node.hpp"

#include <spdlog/spdlog.h>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"

namespace coteach::display {
namespace {

using namespace std::chrono_literals;

}  // namespace

DisplayConfig load_display_config(const app::LaunchOptions& options) {
  DisplayConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "display");
  m.optional_path("snapshot_file", c.snapshot_file);
  m.optional("snapshot_period_ms", c.snapshot_period_ms);
  if (c.snapshot_period_ms < 10) m.fail("snapshot_period_ms", "must be >= 10");
  m.optional_path("record_file", c.record_file);
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.finish();
  return c;
}

DisplayNode::DisplayNode(DisplayConfig config) : config_(std::move(config)) {
  if (!config_.record_file.empty()) {
    record_.open(config_.record_file, std::ios::app);
    if (!record_) {
      throw std::runtime_error("cannot open record_file " + config_.record_file.string());
    }
  }
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  auto& p = *participant_;
  instruction_in_ = std::make_unique<dds::Reader<msg::InstructionPubSubType>>(
      p, dds::topics::kInstruction, dds::qos::event_reader(64), 1024);
  joystick_in_ = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
      p, dds::topics::kJoystick, dds::qos::event_reader(16), 64);
  status_in_ = std::make_unique<dds::Reader<msg::ServiceStatusPubSubType>>(
      p, dds::topics::kStatus, dds::qos::latest_reader(), 256);
  status_ = std::make_unique<app::StatusReporter>(p, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  instruction_in_->set_notify(notify);
  joystick_in_->set_notify(notify);
  status_in_->set_notify(notify);
}

DisplayNode::~DisplayNode() {
  instruction_in_.reset();
  joystick_in_.reset();
  status_in_.reset();
  status_.reset();
  participant_.reset();
}

void DisplayNode::write_snapshot() {
  if (config_.snapshot_file.empty()) return;
  try {
    io::write_file_atomic(config_.snapshot_file, model_.to_json().dump(2) + "\n");
    ++counters_["snapshots"];
  } catch (const std::exception& e) {
    spdlog::warn("snapshot: {}", e.what());
  }
}

void DisplayNode::run() {
  status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
  auto next_snapshot = dds::Clock::now();
  auto next_status = dds::Clock::now() + std::chrono::milliseconds(config_.status_period_ms);
  while (!stop_requested()) {
    wakeup_.wait(50ms);
    while (auto s = status_in_->try_take()) {
      for (const auto& line : model_.update(*s)) spdlog::info("{}", line);
    }
    while (auto j = joystick_in_->try_take()) model_.update(*j);
    while (auto m = instruction_in_->try_take()) {
      ++counters_["instructions"];
      for (const auto& line : model_.update(*m)) spdlog::info("{}", line);
      if (record_.is_open()) record_ << instruction_json(*m).dump() << "\n";
    }
    const auto now = dds::Clock::now();
    if (now >= next_snapshot) {
      write_snapshot();
      if (record_.is_open()) record_.flush();
      next_snapshot = now + std::chrono::milliseconds(config_.snapshot_period_ms);
    }
    if (now >= next_status) {
      status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
      next_status = now + std::chrono::milliseconds(config_.status_period_ms);
    }
  }
  write_snapshot();
  status_->publish(msg::SERVICE_STOPPING, 0, counters_, "");
  status_->flush(200ms);
}

}  // namespace coteach::display
