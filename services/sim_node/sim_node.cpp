#include "sim_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/wire/serving.hpp"
#include "coteach/wire/training.hpp"

namespace coteach::sim_node {
namespace {

using namespace std::chrono_literals;
using sim::OperatorMode;

std::chrono::milliseconds ms_until(dds::Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t - dds::Clock::now());
}

}  // namespace

SimNode::SimNode(SimNodeConfig config) : config_(std::move(config)) {
  std::vector<Demonstration> demos;
  load_robot_and_demos(config_, robot_, demos);
  pattern_ = robot_.find_pattern(config_.pattern);
  if (!pattern_ && (config_.operator_mode != OperatorMode::kReplay || config_.publish_joystick)) {
    // replay without publish_joystick is the only mode that reads no sticks
    throw std::invalid_argument("pattern: robot '" + robot_.name + "' has no control pattern '" +
                                config_.pattern + "'");
  }
  if (config_.operator_mode == OperatorMode::kNovice && !sim::excavator_geometry(robot_)) {
    throw std::invalid_argument("operator: 'novice' needs the excavator (swing, boom, arm, "
                                "bucket); robot '" + robot_.name + "' is not one");
  }
  operator_ = make_operator(config_, robot_, pattern_, std::move(demos));
  novice_ = dynamic_cast<study::NoviceOperator*>(operator_.get());  // for its summary
  period_ = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(1.0 / (robot_.sample_rate * config_.speed)));
  open_endpoints();
}

void SimNode::open_endpoints() {
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name,
                                                  dds::Role::kSim);
  auto& p = *participant_;
  state_out_ = std::make_unique<dds::Writer<msg::RobotStatePubSubType>>(
      p, dds::topics::kLiveState,
      dds::qos::Tuning{std::chrono::milliseconds(config_.state_deadline_ms)});
  task_out_ = std::make_unique<dds::Writer<msg::TaskConfigPubSubType>>(p, dds::topics::kTaskConfig);
  if (config_.publish_demos) {
    demo_out_ = std::make_unique<dds::Writer<msg::DemoEventPubSubType>>(
        p, dds::topics::kDemoState, dds::qos::Tuning{.max_blocking = 5000ms});
  }
  // The readers are polled once per sample period (no notification).
  const OperatorMode mode = config_.operator_mode;
  if (mode == OperatorMode::kFollow || mode == OperatorMode::kNovice) {
    instruction_in_ = std::make_unique<dds::Reader<msg::InstructionPubSubType>>(
        p, dds::topics::kInstruction, 64);
    instruction_in_->set_notify([] {});
  }
  if (mode == OperatorMode::kJoystick) {
    joystick_in_ = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
        p, dds::topics::kJoystick, 64);
    joystick_in_->set_notify([] {});
  } else if (config_.publish_joystick) {
    // In joystick mode the input already is on the topic: publishing it again would feed the
    // simulator its own samples.
    joystick_out_ = std::make_unique<dds::Writer<msg::JoystickInputPubSubType>>(
        p, dds::topics::kJoystick);
  }
  app::ServiceLoopOptions loop;
  loop.status_period = std::chrono::milliseconds(config_.status_period_ms);
  loop_ = std::make_unique<app::ServiceLoop>(p, config_.common.name, loop);
}

// Members go in reverse order of declaration: the loop and the endpoints before the participant.
SimNode::~SimNode() = default;

void SimNode::on_stop() { loop_->wake(); }

void SimNode::run() {
  readers_until_ = dds::Clock::now() + std::chrono::milliseconds(config_.wait_for_readers_ms);
  loop_->wake_within(0ms);  // the first tick at once
  loop_->run([this] { return stop_requested() || finished_; }, loop_->options().status_period,
             [this](auto) { tick(); });
  // A demo cut short by stop() still ends with its true count: the receiver keeps it.
  if (in_episode_) end_episode();
  if (demo_out_) demo_out_->wait_for_acknowledgments(1000ms);
}

void SimNode::tick() {
  if (done_ || !readers_ready() || (!in_episode_ && !begin_episode())) return;
  // Absolute schedule: a late sample does not shift the ones after it. Waits are whole
  // milliseconds, so a slot less than one away is due.
  if (const auto wait = ms_until(next_); wait.count() > 0) return loop_->wake_within(wait);
  if (demo_out_ && !episode_->id.empty() && !demo_open_) {
    publish_demo_event(msg::DEMO_BEGIN, 0, nullptr);
    demo_open_ = true;
  }
  const std::optional<sim::OperatorSample> s = operator_->step(take_input());
  if (!s) {
    end_episode();
    return loop_->wake_within(0ms);  // the next episode at once
  }
  emit(*s);
  next_ += period_;
  loop_->wake_within(std::max(0ms, ms_until(next_)));
}

bool SimNode::readers_ready() {
  // A recording is volatile: samples written before a recorder (ingest) matched are lost, and
  // the whole demo with them. So with publish_demos the simulator always waits for one.
  const bool wait_live = config_.wait_for_readers > 0;
  auto matched = [&] {
    return (!wait_live ||
            (state_out_->matched() >= config_.wait_for_readers && task_out_->matched() >= 1)) &&
           (!demo_out_ || demo_out_->matched() >= 1);
  };
  if (!readers_ok_ && (wait_live || demo_out_) && !matched()) {
    if (dds::Clock::now() < readers_until_) {  // in slices, so that a stop request is honoured
      if (wait_live) {
        state_out_->wait_for_matched(config_.wait_for_readers, 100ms);
      } else {
        demo_out_->wait_for_matched(1, 100ms);
      }
      if (!matched()) {
        loop_->wake_within(0ms);
        return false;
      }
    } else if (demo_out_ && demo_out_->matched() == 0) {
      spdlog::warn("no recorder (ingest) on the demo stream after {} ms: the demos recorded "
                   "before one joins are lost",
                   config_.wait_for_readers_ms);
    } else {
      spdlog::warn("only {} live-state readers after {} ms; starting anyway",
                   state_out_->matched(), config_.wait_for_readers_ms);
    }
  }
  if (!readers_ok_) wall_start_ = dds::Clock::now();
  readers_ok_ = true;
  return true;
}

bool SimNode::begin_episode() {
  episode_ = operator_->begin();
  if (!episode_) {
    done_ = true;
    finished_ = novice_ != nullptr;  // only a session count ends a novice
    if (!novice_) {
      spdlog::info("{} finished after {} samples", sim::operator_mode_name(config_.operator_mode),
                   sequence_);
    }
    return false;
  }
  publish_task(*episode_);
  in_episode_ = true;
  recorded_ = 0;
  next_ = dds::Clock::now() + std::chrono::milliseconds(config_.start_delay_ms);
  return true;
}

void SimNode::end_episode() {
  in_episode_ = false;
  if (demo_open_) publish_demo_event(msg::DEMO_END, recorded_, nullptr);
  demo_open_ = false;
}

sim::OperatorInput SimNode::take_input() {
  sim::OperatorInput in;
  in.now = std::chrono::duration<double>(dds::Clock::now().time_since_epoch()).count();
  in.sequence = sequence_;
  while (instruction_in_) {
    auto ins = instruction_in_->try_take();
    if (!ins) break;
    if (ins->robot_id() != config_.robot_id) continue;
    in.instructions.push_back(instruction_input(*ins, *pattern_));
  }
  while (joystick_in_) {
    auto j = joystick_in_->try_take();
    if (!j) break;
    if (j->robot_id() != config_.robot_id) continue;
    const ControlPattern* own = robot_.find_pattern(j->pattern());
    const ControlPattern& p = own ? *own : *pattern_;
    in.joystick.push_back({p.name, axis_deflections(p, j->axes())});
    ++loop_->counter("joystick_received");
  }
  return in;
}

void SimNode::emit(const sim::OperatorSample& s) {
  msg::RobotState state =
      wire::state_message(config_.robot_id, s.stamp, sequence_++, s.position, s.velocity, s.pose);
  state.joystick(s.sticks);  // what the operator does with the sticks (limits stop joints)
  state_out_->write(state);
  ++loop_->counter("states_sent");
  if (joystick_out_ &&
      joystick_out_->write(make_joystick(config_.robot_id, s.stamp, *pattern_, s.sticks)) ==
          ReturnCode_t::RETCODE_OK) {
    ++loop_->counter("joystick_sent");
  }
  if (demo_open_) {
    publish_demo_event(msg::DEMO_SAMPLE, 0, &state);
    ++recorded_;
  }
  for (const std::string& c : s.counted) ++loop_->counter(c);
  for (const sim::Note& n : s.notes) {
    if (n.warning) spdlog::warn("{}", n.text);
    else spdlog::info("{}", n.text);
  }
  if (s.session_done) write_summary();
}

void SimNode::write_summary() {
  if (config_.summary_file.empty() || !novice_) return;
  const double wall = std::chrono::duration<double>(dds::Clock::now() - wall_start_).count();
  try {
    io::write_file_atomic(config_.summary_file, summary_yaml(config_, novice_->totals(), wall));
  } catch (const std::exception& e) {
    spdlog::error("summary_file: {}", e.what());
  }
}

void SimNode::publish_task(const sim::Episode& episode) {
  const msg::TaskConfig t =
      wire::task_message(config_.robot_id, ++revision_, episode.objects, app::wall_time());
  if (task_out_->write(t) != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("task configuration revision {} not accepted by DDS", revision_);
  }
  // Reliable, but on another topic than the best-effort samples: let it land first, so that the
  // episode's first samples are not answered under the previous configuration.
  task_out_->wait_for_acknowledgments(1000ms);
  spdlog::info("task configuration revision {} ({})", revision_, episode.name);
}

void SimNode::publish_demo_event(msg::DemoEventKind kind, std::uint64_t count,
                                 const msg::RobotState* state) {
  msg::DemoEvent e;
  e.robot_id(config_.robot_id);
  e.demo_id(episode_->id);
  e.kind(kind);
  e.sample_count(count);
  if (state != nullptr) e.state(*state);
  if (kind == msg::DEMO_BEGIN) e.objects(wire::objects_message(episode_->objects));
  // Lossless: retry while the reader's history is full rather than drop the sample.
  if (!demo_out_->write_reliably(e, 5000ms)) {
    ++loop_->counter("demo_events_failed");
    spdlog::error("demo '{}': event not accepted within 5 s", episode_->id);
  }
}

}  // namespace coteach::sim_node
