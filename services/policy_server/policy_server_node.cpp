#include "policy_server_node.hpp"

#include <spdlog/spdlog.h>

#include "coteach/wire/training.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::policy_server {
namespace {

using namespace std::chrono_literals;

SessionOptions session_options(const PolicyServerConfig& c) {
  return {c.pattern, c.robot_ids, c.state_deadline_ms};
}

}  // namespace

PolicyServerConfig load_policy_server_config(const app::LaunchOptions& options) {
  PolicyServerConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "policy_server");
  m.required_path("robot", c.robot, "robot description file");
  m.optional("pattern", c.pattern);
  m.optional_path("model_store", c.model_store);
  m.optional("robot_ids", c.robot_ids);
  m.optional("state_deadline_ms", c.state_deadline_ms);
  if (c.state_deadline_ms < 1) m.fail("state_deadline_ms", "must be >= 1");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.optional("keep_versions", c.keep_versions);
  m.check_range("keep_versions", c.keep_versions, 1, 1000);
  m.check_file("robot", c.robot, "robot description");
  m.check_directory("model_store", c.model_store, "policy store", true);
  const RobotModel robot = io::load_robot(c.robot);
  if (robot.find_pattern(c.pattern) == nullptr) {
    m.fail("pattern", "robot '" + robot.name + "' has no control pattern '" +
                          io::excerpt(c.pattern) + "'");
  }
  m.finish();
  return c;
}

PolicyServerNode::PolicyServerNode(PolicyServerConfig config)
    : config_(std::move(config)),
      robot_(io::load_robot(config_.robot)),
      policies_(robot_, static_cast<std::size_t>(config_.keep_versions)),
      sessions_(policies_, robot_, session_options(config_)) {
  pattern_ = robot_.find_pattern(config_.pattern);
  if (pattern_ == nullptr) {
    throw std::invalid_argument("pattern: robot '" + robot_.name + "' has no control pattern '" +
                                config_.pattern + "'");
  }
  const auto deadline = std::chrono::milliseconds(config_.state_deadline_ms);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name,
                                                  dds::Role::kPolicyServer);
  auto& p = *participant_;
  app::ServiceLoopOptions loop;
  loop.status_period = std::chrono::milliseconds(config_.status_period_ms);
  loop_ = std::make_unique<app::ServiceLoop>(p, config_.common.name, loop);
  validator_ = std::make_unique<PolicyValidator>(policies_, loop_->notifier());
  state_in_ = std::make_unique<dds::Reader<msg::RobotStatePubSubType>>(
      p, dds::topics::kLiveState, 256, dds::qos::Tuning{deadline});
  task_in_ = std::make_unique<dds::Reader<msg::TaskConfigPubSubType>>(
      p, dds::topics::kTaskConfig, 64);
  policy_in_ = std::make_unique<dds::Reader<msg::PolicyModelPubSubType>>(
      p, dds::topics::kPolicyModel, 8);
  command_in_ = std::make_unique<dds::Reader<msg::PolicyCommandPubSubType>>(
      p, dds::topics::kPolicyCommand, 16);
  instruction_out_ = std::make_unique<dds::Writer<msg::InstructionPubSubType>>(
      p, dds::topics::kInstruction);
  state_in_->set_notify([this] { on_live_state(); });
  task_in_->set_notify(loop_->notifier());
  policy_in_->set_notify(loop_->notifier());
  command_in_->set_notify(loop_->notifier());
  spdlog::info("policy server '{}' on domain {} ({}), robot '{}', pattern {}",
               config_.common.name, config_.common.network.domain,
               dds::to_string(config_.common.network.mode), robot_.name, config_.pattern);
}

void PolicyServerNode::run() {
  {
    std::lock_guard lock(node_mutex_);
    // The store's newest valid version is served at once (a restarted server is back within
    // its start-up, not after a wait for DDS); a newer version from DDS (durable, so a running
    // trainer's latest reaches us) then swaps in as any hot swap does.
    store_checked_ = config_.model_store.empty();
    serving_ = true;
  }
  loop_->publish(msg::SERVICE_STARTING);
  loop_->run([this] { return stop_requested(); }, 100ms, [this](auto) { tick(); });
  std::lock_guard lock(node_mutex_);
  serving_ = false;
}

void PolicyServerNode::tick() {
  std::lock_guard lock(node_mutex_);
  report_errors();  // those found on DDS threads since the last tick come first
  while (auto m = policy_in_->try_take()) {
    ++policies_taken_;
    ++counters_["policies_received"];
    if (m->robot_name() != robot_.name) {
      spdlog::debug("ignoring policy version {} for robot '{}'", m->version(),
                    io::excerpt(m->robot_name(), 64));
      continue;
    }
    spdlog::debug("policy version {} from dds:{} received ({} bytes), validating", m->version(),
                  io::excerpt(m->producer(), 64), m->text().size());
    validator_->offer({m->version(), std::move(m->text()), "dds:" + m->producer(),
                       m->content_hash()});
  }
  install_validated();
  while (validator_->in_flight() == 0) {
    auto c = command_in_->try_take();
    if (!c) break;
    ++commands_taken_;
    handle_command(*c);
  }
  check_store();
  serve_live_locked();
  report_errors();
  const PolicyVersion* active = policies_.active();
  loop_->set_policy_version(active ? active->version : 0);
  loop_->counters() = counters_;
  for (const auto& [name, value] : sessions_.counters()) loop_->counter(name) = value;
  loop_->counter("states_dropped") = state_in_->counters().dropped;  // the server fell behind
}

void PolicyServerNode::report_errors() {
  for (const std::string& e : sessions_.take_errors()) loop_->warning(e);
}

void PolicyServerNode::check_store() {
  if (store_checked_) return;
  store_checked_ = true;
  if (policies_.active() != nullptr) return;
  for (const auto& message : load_newest_from_store(policies_, config_.model_store)) {
    spdlog::info("policy store: {}", message);
  }
  if (policies_.active() == nullptr) {
    loop_->warning("no valid policy in policy store " + config_.model_store.string());
  }
}

void PolicyServerNode::serve_live_locked() {
  while (auto t = task_in_->try_take()) {
    sessions_.configure(t->robot_id(), t->revision(), wire::objects_from_message(t->objects()));
  }
  while (auto d = state_in_->take_deadline_missed()) {
    if (auto a = sessions_.silence(d->robot_id())) {
      instruction_out_->write(instruction_message(d->robot_id(), *a, robot_, *pattern_));
    }
  }
  while (auto s = state_in_->try_take()) handle_state(*s);
}

bool PolicyServerNode::control_pending() const {
  auto pending = [](const auto& reader, std::uint64_t taken) {
    const dds::ReaderCounters c = reader.counters();
    return c.received - c.dropped > taken;
  };
  // A command waiting behind a validation must not hold up live samples.
  return (pending(*command_in_, commands_taken_) && validator_->in_flight() == 0) ||
         pending(*policy_in_, policies_taken_) || validator_->ready();
}

void PolicyServerNode::on_live_state() {
  // Answered right here, on the DDS thread that delivered the sample, when the run thread is
  // idle: handing each sample over to it cost a thread wake-up (about 0.1 ms on 2 vCPUs, see
  // docs/performance.md). Anything that must be applied before the state (a command, a policy,
  // the start-up store check) or a busy run thread sends the sample the usual way.
  std::unique_lock lock(node_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !serving_ || !store_checked_ || stop_requested() ||
      control_pending()) {
    if (lock.owns_lock()) lock.unlock();
    loop_->wake();
    return;
  }
  serve_live_locked();
  if (sessions_.has_errors()) loop_->wake();  // the run thread reports them at once
}

void PolicyServerNode::install_validated() {
  while (auto v = validator_->take()) {
    const SwitchResult r = policies_.install(std::move(*v));
    if (r.ok) {
      spdlog::info("{}", r.message);
    } else {
      ++counters_["policies_rejected"];
      loop_->warning(r.message);
    }
  }
}

void PolicyServerNode::handle_command(const msg::PolicyCommand& c) {
  if (!c.target().empty() && c.target() != config_.common.name) return;
  SwitchResult r;
  switch (c.kind()) {
    case msg::POLICY_PIN: r = policies_.pin(c.version()); break;
    case msg::POLICY_UNPIN: r = policies_.unpin(); break;
    case msg::POLICY_ROLLBACK: r = policies_.rollback(); break;
  }
  ++counters_["commands"];
  if (r.ok) {
    spdlog::info("command {}: {}", c.command_number(), r.message);
  } else {
    loop_->warning("command " + std::to_string(c.command_number()) + ": " + r.message);
  }
}

void PolicyServerNode::handle_state(const msg::RobotState& s) {
  const std::optional<Answer> a = sessions_.answer(live_sample(s));
  if (!a) return;
  if (instruction_out_->write(instruction_message(s.robot_id(), *a, robot_, *pattern_)) ==
      ReturnCode_t::RETCODE_OK) {
    ++counters_["instructions_sent"];
  } else {
    ++counters_["instructions_failed"];
  }
}

}  // namespace coteach::policy_server
