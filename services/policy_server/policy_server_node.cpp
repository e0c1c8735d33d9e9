#include "policy_server_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::policy_server {
namespace {

using namespace std::chrono_literals;

// Why a live state cannot be used, or empty when it can.
std::string state_problem(const msg::RobotState& state, std::size_t dof) {
  if (state.velocity().size() != dof) {
    return std::to_string(state.velocity().size()) + " velocities, the robot has " +
           std::to_string(dof) + " joints";
  }
  if (state.position().size() != dof) {
    return std::to_string(state.position().size()) + " positions, the robot has " +
           std::to_string(dof) + " joints";
  }
  for (std::size_t j = 0; j < dof; ++j) {
    if (!std::isfinite(state.velocity()[j])) return "velocity " + std::to_string(j) + " not finite";
    if (!std::isfinite(state.position()[j])) return "position " + std::to_string(j) + " not finite";
  }
  const auto& p = state.pose();
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()) ||
      !std::isfinite(p.pitch())) {
    return "end-effector pose not finite";
  }
  if (!std::isfinite(state.stamp())) return "stamp not finite";
  return {};
}

msg::ObjectFramePose object_frame_pose(const ObjectState& s) {
  msg::ObjectFramePose p;
  p.x(s[0]);
  p.y(s[1]);
  p.z(s[2]);
  p.pitch(s[3]);
  return p;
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
  if (c.keep_versions < 1) m.fail("keep_versions", "must be >= 1");
  m.finish();
  return c;
}

void fill_instruction(const Instruction& in, const RobotModel& robot, const ControlPattern& pattern,
                      const std::vector<std::string>& object_names, msg::Instruction& out) {
  const std::size_t dof = robot.dof();
  out.subgoal(in.subgoal);
  out.in_region(in.in_region);
  out.current_primitive(in.current ? primitive_to_string(in.current, dof) : "");
  out.instructed_primitive(in.instructed ? primitive_to_string(in.instructed, dof) : "");
  std::vector<std::string> ranked;
  for (PrimitiveCode p : in.ranked) ranked.push_back(primitive_to_string(p, dof));
  out.ranked(std::move(ranked));
  std::vector<msg::JointCommand> joints(dof);
  for (std::size_t j = 0; j < dof; ++j) {
    joints[j].joint(robot.joints[j].name);
    const Motion motion = in.instructed ? primitive_motion(in.instructed, j) : Motion::kStationary;
    joints[j].direction(motion == Motion::kPositive ? 1 : motion == Motion::kNegative ? -1 : 0);
    const double v = j < static_cast<std::size_t>(in.desired_velocity.size())
                         ? in.desired_velocity[static_cast<Eigen::Index>(j)]
                         : 0.0;
    joints[j].magnitude(std::abs(v));
  }
  out.joints(std::move(joints));
  std::vector<msg::StickCommand> sticks(pattern.axes.size());
  for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
    sticks[a].stick(pattern.axes[a].stick);
    sticks[a].axis(pattern.axes[a].axis);
    sticks[a].deflection(a < in.joystick.size() ? in.joystick[a] : 0.0);
  }
  out.sticks(std::move(sticks));
  out.operator_matches(in.operator_matches);
  out.erroneous(in.erroneous);
  out.changed(in.changed);
  out.confidence(in.confidence);

  const InstructionTarget& t = in.target;
  msg::InstructionTarget target;
  target.subgoal(t.subgoal);
  target.object(t.subgoal >= 0 && t.object < object_names.size() ? object_names[t.object] : "");
  target.pose(object_frame_pose(t.pose));
  target.offset(object_frame_pose(t.offset));
  target.distance(t.distance);
  target.pitch_error(t.pitch_error);
  target.progress(t.progress);
  target.timed(t.timed);
  target.time_remaining(t.time_remaining);
  out.target(std::move(target));
  out.next_primitive(in.next_ranked.empty() ? "" : primitive_to_string(in.next_ranked.front(), dof));
  out.plan_event(plan_event_name(in.event));
}

PolicyServerNode::PolicyServerNode(PolicyServerConfig config)
    : config_(std::move(config)),
      robot_(io::load_robot(config_.robot)),
      policies_(robot_, static_cast<std::size_t>(config_.keep_versions)) {
  pattern_ = robot_.find_pattern(config_.pattern);
  if (pattern_ == nullptr) {
    throw std::invalid_argument("pattern: robot '" + robot_.name + "' has no control pattern '" +
                                config_.pattern + "'");
  }
  const auto deadline = std::chrono::milliseconds(config_.state_deadline_ms);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  auto& p = *participant_;
  state_in_ = std::make_unique<dds::Reader<msg::RobotStatePubSubType>>(
      p, dds::topics::kLiveState, dds::qos::live_state_reader(deadline), 256);
  task_in_ = std::make_unique<dds::Reader<msg::TaskConfigPubSubType>>(
      p, dds::topics::kTaskConfig, dds::qos::latest_reader(), 64);
  policy_in_ = std::make_unique<dds::Reader<msg::PolicyModelPubSubType>>(
      p, dds::topics::kPolicyModel, dds::qos::latest_reader(), 8);
  command_in_ = std::make_unique<dds::Reader<msg::PolicyCommandPubSubType>>(
      p, dds::topics::kPolicyCommand, dds::qos::event_reader(16), 16);
  instruction_out_ = std::make_unique<dds::Writer<msg::InstructionPubSubType>>(
      p, dds::topics::kInstruction, dds::qos::event_writer(32));
  status_ = std::make_unique<app::StatusReporter>(p, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  state_in_->set_notify([this] { on_live_state(); });
  task_in_->set_notify(notify);
  policy_in_->set_notify(notify);
  command_in_->set_notify(notify);
  validator_ = std::thread([this] { validate_loop(); });
  spdlog::info("policy server '{}' on domain {} ({}), robot '{}', pattern {}",
               config_.common.name, config_.common.network.domain,
               dds::to_string(config_.common.network.mode), robot_.name, config_.pattern);
}

PolicyServerNode::~PolicyServerNode() {
  {
    std::lock_guard lock(validate_mutex_);
    validator_stop_ = true;
  }
  validate_cv_.notify_all();
  if (validator_.joinable()) validator_.join();
  // Readers and writers before the participant.
  state_in_.reset();
  task_in_.reset();
  policy_in_.reset();
  command_in_.reset();
  instruction_out_.reset();
  status_.reset();
  participant_.reset();
}

bool PolicyServerNode::serves(const std::string& robot_id) const {
  return config_.robot_ids.empty() ||
         std::find(config_.robot_ids.begin(), config_.robot_ids.end(), robot_id) !=
             config_.robot_ids.end();
}

void PolicyServerNode::note_error(const std::string& message) {
  spdlog::warn("{}", message);
  last_error_ = message;
}

void PolicyServerNode::run() {
  publish_status(msg::SERVICE_STARTING);
  {
    std::lock_guard lock(node_mutex_);
    // A policy from DDS (durable, so a running trainer's latest reaches us) wins; the store is
    // the fallback when none has arrived shortly after matching.
    store_after_ = dds::Clock::now() + 1500ms;
    store_checked_ = config_.model_store.empty();
    next_status_ = dds::Clock::now();
    publish_status(msg::SERVICE_RUNNING);
    serving_ = true;
  }
  while (!stop_requested()) {
    wakeup_.wait(100ms);
    if (stop_requested()) break;
    std::lock_guard lock(node_mutex_);
    while (auto m = policy_in_->try_take()) {
      ++policies_taken_;
      handle_policy(*m);
    }
    install_validated();
    while (validations_in_flight_ == 0) {
      auto c = command_in_->try_take();
      if (!c) break;
      ++commands_taken_;
      handle_command(*c);
    }
    if (!store_checked_ &&
        (policies_.active() != nullptr || dds::Clock::now() >= store_after_)) {
      store_checked_ = true;
      if (policies_.active() == nullptr) {
        for (const auto& message : load_newest_from_store(policies_, config_.model_store)) {
          spdlog::info("model store: {}", message);
        }
        if (policies_.active() == nullptr) {
          note_error("no valid policy in model store " + config_.model_store.string());
        }
      }
    }
    serve_live_locked();
  }
  std::lock_guard lock(node_mutex_);
  serving_ = false;
  publish_status(msg::SERVICE_STOPPING);
  status_->flush(200ms);
}

void PolicyServerNode::serve_live_locked() {
  while (auto t = task_in_->try_take()) handle_task(*t);
  while (auto d = state_in_->take_deadline_missed()) handle_deadline(*d);
  while (auto s = state_in_->try_take()) handle_state(*s);
  const PolicyVersion* active = policies_.active();
  const bool version_changed = (active ? active->version : 0) != reported_version_;
  if (version_changed || last_error_ != reported_error_ || dds::Clock::now() >= next_status_) {
    publish_status(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED);
    next_status_ = dds::Clock::now() + std::chrono::milliseconds(config_.status_period_ms);
  }
}

bool PolicyServerNode::control_pending() const {
  auto pending = [](const auto& reader, std::uint64_t taken) {
    const dds::ReaderCounters c = reader.counters();
    return c.received - c.dropped > taken;
  };
  bool ready = false;
  {
    std::lock_guard lock(validate_mutex_);
    ready = !validated_.empty();
  }
  // A command waiting behind a validation must not hold up live samples.
  return (pending(*command_in_, commands_taken_) && validations_in_flight_ == 0) ||
         pending(*policy_in_, policies_taken_) || ready;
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
    wakeup_.notify();
    return;
  }
  serve_live_locked();
}

void PolicyServerNode::handle_policy(const msg::PolicyModel& m) {
  ++counters_["policies_received"];
  if (m.robot_name() != robot_.name) {
    spdlog::debug("ignoring policy version {} for robot '{}'", m.version(), m.robot_name());
    return;
  }
  ++validations_in_flight_;
  {
    std::lock_guard lock(validate_mutex_);
    to_validate_.push_back(m);
  }
  validate_cv_.notify_one();
}

void PolicyServerNode::validate_loop() {
  for (;;) {
    msg::PolicyModel m;
    {
      std::unique_lock lock(validate_mutex_);
      validate_cv_.wait(lock, [&] { return validator_stop_ || !to_validate_.empty(); });
      if (validator_stop_) return;
      m = std::move(to_validate_.front());
      to_validate_.pop_front();
    }
    ValidatedVersion v =
        policies_.validate(m.version(), m.text(), "dds:" + m.producer(), m.content_hash());
    {
      std::lock_guard lock(validate_mutex_);
      validated_.push_back(std::move(v));
    }
    wakeup_.notify();
  }
}

void PolicyServerNode::install_validated() {
  for (;;) {
    ValidatedVersion v;
    {
      std::lock_guard lock(validate_mutex_);
      if (validated_.empty()) return;
      v = std::move(validated_.front());
      validated_.pop_front();
    }
    --validations_in_flight_;
    const SwitchResult r = policies_.install(std::move(v));
    if (r.ok) {
      spdlog::info("{}", r.message);
    } else {
      ++counters_["policies_rejected"];
      note_error(r.message);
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
    note_error("command " + std::to_string(c.command_number()) + ": " + r.message);
  }
}

void PolicyServerNode::handle_task(const msg::TaskConfig& t) {
  if (!serves(t.robot_id())) return;
  Session& s = sessions_[t.robot_id()];
  if (s.task && s.task->revision() == t.revision() && s.task->objects() == t.objects()) return;
  spdlog::info("robot '{}': task configuration revision {} ({} objects)", t.robot_id(),
               t.revision(), t.objects().size());
  s.task = t;
  s.objects.reset();
  s.instructor.reset();  // a new task configuration starts a new episode
  s.task_error.clear();
  ++counters_["task_configs"];
}

void PolicyServerNode::prepare(Session& s) {
  const PolicyVersion* active = policies_.active();
  if (active == nullptr || !s.task) return;
  // Built for this policy generation and task configuration already (or known not to fit them:
  // the error is reported once, not once per sample).
  if (s.generation == policies_.generation() && (s.instructor || !s.task_error.empty())) return;
  // Objects in the policy's order, matched by name (the policy's order may differ from the
  // robot's announcement).
  std::vector<TaskObject> objects;
  s.task_error.clear();
  for (const auto& name : active->policy->object_names) {
    auto it = std::find_if(s.task->objects().begin(), s.task->objects().end(),
                           [&](const msg::TaskObject& o) { return o.name() == name; });
    if (it == s.task->objects().end()) {
      s.task_error = "task configuration has no object '" + name + "' that policy version " +
                     std::to_string(active->version) + " needs";
      break;
    }
    objects.push_back({name, Eigen::Vector3d(it->position()[0], it->position()[1],
                                             it->position()[2])});
  }
  s.instructor.reset();
  s.generation = policies_.generation();
  if (!s.task_error.empty()) {
    note_error("robot '" + s.task->robot_id() + "': " + s.task_error);
    s.objects.reset();
    return;
  }
  s.objects = std::move(objects);
  s.policy = active->policy;
  // Built between two samples: the previous Instructor has answered its last one.
  s.instructor = std::make_unique<Instructor>(*s.policy, robot_, config_.pattern);
  s.instructor->reset(*s.objects);
  spdlog::info("robot '{}': serving policy version {} ({})", s.task->robot_id(), active->version,
               active->content_hash.substr(0, 12));
}

void PolicyServerNode::handle_state(const msg::RobotState& state) {
  if (!serves(state.robot_id())) return;
  ++counters_["states_received"];
  Session& s = sessions_[state.robot_id()];
  if (s.stale) spdlog::info("robot '{}': live state is back", state.robot_id());
  s.stale = false;
  s.last_sequence = state.sequence_number();
  s.last_stamp = state.stamp();

  msg::Instruction out;
  out.robot_id(state.robot_id());
  out.stamp(app::wall_time());
  out.source_stamp(state.stamp());
  out.source_sequence(state.sequence_number());
  out.subgoal(-1);
  prepare(s);
  const PolicyVersion* active = policies_.active();
  if (active != nullptr) {
    out.policy_version(active->version);
    out.policy_hash(active->content_hash);
  }
  if (active == nullptr) {
    out.status(msg::INSTRUCTION_NO_POLICY);
  } else if (!s.instructor) {
    out.status(msg::INSTRUCTION_NO_TASK);
  } else if (const std::string bad = state_problem(state, robot_.dof()); !bad.empty()) {
    // Rejected before it reaches the Instructor, whose state it would corrupt; still answered,
    // so the operator's display knows this sample was not usable.
    ++counters_["states_malformed"];
    note_error("robot '" + state.robot_id() + "': state " +
               std::to_string(state.sequence_number()) + " rejected: " + bad);
    out.status(msg::INSTRUCTION_BAD_STATE);
  } else {
    const Instruction& ins =
        s.instructor->step(state.stamp(), state.position().data(), state.velocity().data());
    fill_instruction(ins, robot_, *pattern_, s.instructor->policy().object_names, out);
    out.status(msg::INSTRUCTION_OK);
  }
  if (instruction_out_->write(out) == ReturnCode_t::RETCODE_OK) {
    ++counters_["instructions_sent"];
  } else {
    ++counters_["instructions_failed"];
  }
}

void PolicyServerNode::handle_deadline(const msg::RobotState& last) {
  if (last.robot_id().empty() || !serves(last.robot_id())) return;
  Session& s = sessions_[last.robot_id()];
  ++counters_["deadline_missed"];
  if (s.stale) return;  // one stale-state instruction per silence, not one per period
  s.stale = true;
  spdlog::warn("robot '{}': no live state for {} ms", last.robot_id(), config_.state_deadline_ms);
  msg::Instruction out;
  out.robot_id(last.robot_id());
  out.stamp(app::wall_time());
  out.source_stamp(s.last_stamp);
  out.source_sequence(s.last_sequence);
  out.subgoal(-1);
  if (const PolicyVersion* active = policies_.active()) {
    out.policy_version(active->version);
    out.policy_hash(active->content_hash);
  }
  out.status(msg::INSTRUCTION_STALE_STATE);
  instruction_out_->write(out);
}

void PolicyServerNode::publish_status(msg::ServiceState state) {
  std::map<std::string, std::uint64_t> counters = counters_;
  counters["states_dropped"] = state_in_->counters().dropped;  // the server fell behind
  const PolicyVersion* active = policies_.active();
  reported_version_ = active ? active->version : 0;
  reported_error_ = last_error_;
  status_->publish(state, reported_version_, counters, last_error_);
}

}  // namespace coteach::policy_server
