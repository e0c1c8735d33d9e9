#include "sim_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "coteach/app/demo_stream.hpp"
#include "coteach/app/wire.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "coteach/study/live_operator.hpp"
#include "coteach/study/study_yaml.hpp"

namespace coteach::sim_node {
namespace {

using namespace std::chrono_literals;

}  // namespace

SimNodeConfig load_sim_node_config(const app::LaunchOptions& options) {
  SimNodeConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "sim_node");
  m.optional("robot_id", c.robot_id);
  if (c.robot_id.empty()) m.fail("robot_id", "must not be empty");
  m.optional_path("robot", c.robot);
  m.optional_path("manifest", c.manifest);
  auto read_seed = [&m](const char* key, std::uint64_t& out) {
    int v = static_cast<int>(out);
    m.optional(key, v);
    if (v < 0) m.fail(key, "must be >= 0");
    out = static_cast<std::uint64_t>(v);
  };
  read_seed("seed", c.seed);
  m.optional("demos", c.demos);
  if (c.demos < 1) m.fail("demos", "must be >= 1");
  m.optional("cycles", c.cycles);
  if (c.cycles < 1) m.fail("cycles", "must be >= 1");
  m.optional("speed", c.speed);
  if (!(c.speed > 0.0 && c.speed <= 100.0)) m.fail("speed", "must be in (0, 100]");
  m.optional("loop", c.loop);
  m.optional("publish_demos", c.publish_demos);
  m.optional("operator", c.operator_mode);
  if (c.operator_mode != "replay" && c.operator_mode != "follow" &&
      c.operator_mode != "joystick" && c.operator_mode != "novice") {
    m.fail("operator", "must be 'replay', 'follow', 'joystick' or 'novice'");
  }
  m.optional("novice_display", c.novice_display);
  if (c.novice_display != "bars" && c.novice_display != "circles" &&
      c.novice_display != "none") {
    m.fail("novice_display", "must be 'bars', 'circles' or 'none'");
  }
  read_seed("novice_seed", c.novice_seed);
  m.optional("novice_cycles", c.novice_cycles);
  if (c.novice_cycles < 1) m.fail("novice_cycles", "must be >= 1");
  m.optional("sessions", c.sessions);
  if (c.sessions < 0) m.fail("sessions", "must be >= 0 (0 = until stopped)");
  m.optional_path("study", c.study);
  m.optional_path("summary_file", c.summary_file);
  m.optional("pattern", c.pattern);
  m.optional("publish_joystick", c.publish_joystick);
  m.optional("joystick_timeout_ms", c.joystick_timeout_ms);
  if (c.joystick_timeout_ms < 1) m.fail("joystick_timeout_ms", "must be >= 1");
  m.optional("follow_duration", c.follow_duration);
  if (!(c.follow_duration > 0.0)) m.fail("follow_duration", "must be > 0");
  m.optional("start_delay_ms", c.start_delay_ms);
  if (c.start_delay_ms < 0) m.fail("start_delay_ms", "must be >= 0");
  m.optional("wait_for_readers", c.wait_for_readers);
  if (c.wait_for_readers < 0) m.fail("wait_for_readers", "must be >= 0");
  m.optional("wait_for_readers_ms", c.wait_for_readers_ms);
  if (c.wait_for_readers_ms < 0) m.fail("wait_for_readers_ms", "must be >= 0");
  m.optional("state_deadline_ms", c.state_deadline_ms);
  if (c.state_deadline_ms < 1) m.fail("state_deadline_ms", "must be >= 1");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  if (!c.manifest.empty() && !c.robot.empty()) {
    m.fail("robot", "a manifest names its own robot; give either robot or manifest");
  }
  m.finish();
  return c;
}

msg::RobotState make_state(const std::string& robot_id, const Demonstration& demo, std::size_t i,
                           double time_offset, std::uint64_t sequence) {
  return app::state_message(robot_id, demo, i, time_offset, sequence);
}

SimNode::SimNode(SimNodeConfig config) : config_(std::move(config)) {
  if (!config_.manifest.empty()) {
    io::Dataset ds = io::load_dataset(config_.manifest);
    robot_ = ds.robot;
    demos_ = std::move(ds.demos);
    spdlog::info("replaying {} demonstrations of {}", demos_.size(), config_.manifest.string());
  } else {
    robot_ = config_.robot.empty() ? sim::default_excavator() : io::load_robot(config_.robot);
    sim::SimOptions opts;
    opts.demos = static_cast<std::size_t>(config_.demos);
    opts.cycles = static_cast<std::size_t>(config_.cycles);
    opts.seed = config_.seed;
    const sim::SimulatedDataset ds = sim::excavator_geometry(robot_)
                                         ? sim::simulate_truck_loading(robot_, opts)
                                         : sim::simulate_generic(robot_, opts);
    for (const auto& d : ds.demos) demos_.push_back(d.demo);
    spdlog::info("simulated {} demonstrations (seed {}, {} cycles) of robot '{}'", demos_.size(),
                 config_.seed, config_.cycles, robot_.name);
  }
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  state_out_ = std::make_unique<dds::Writer<msg::RobotStatePubSubType>>(
      *participant_, dds::topics::kLiveState,
      dds::qos::live_state_writer(std::chrono::milliseconds(config_.state_deadline_ms)));
  task_out_ = std::make_unique<dds::Writer<msg::TaskConfigPubSubType>>(
      *participant_, dds::topics::kTaskConfig, dds::qos::latest_writer());
  if (config_.publish_demos) {
    demo_out_ = std::make_unique<dds::Writer<msg::DemoEventPubSubType>>(
        *participant_, dds::topics::kDemoState, dds::qos::lossless_writer(5000ms));
  }
  const bool have_pattern = robot_.find_pattern(config_.pattern) != nullptr;
  if (!have_pattern && (config_.operator_mode != "replay" || config_.publish_joystick)) {
    // replay without publish_joystick is the only mode that reads no sticks
    throw std::invalid_argument("pattern: robot '" + robot_.name + "' has no control pattern '" +
                                config_.pattern + "'");
  }
  if (config_.operator_mode == "novice" && !sim::excavator_geometry(robot_)) {
    throw std::invalid_argument("operator: 'novice' needs the excavator (swing, boom, arm, "
                                "bucket); robot '" + robot_.name + "' is not one");
  }
  if (config_.operator_mode == "follow" || config_.operator_mode == "novice") {
    instruction_in_ = std::make_unique<dds::Reader<msg::InstructionPubSubType>>(
        *participant_, dds::topics::kInstruction, dds::qos::event_reader(64), 64);
    instruction_in_->set_notify([] {});  // polled once per sample period
  }
  if (config_.operator_mode == "joystick") {
    joystick_in_ = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
        *participant_, dds::topics::kJoystick, dds::qos::event_reader(16), 64);
    joystick_in_->set_notify([] {});  // polled once per sample period
  } else if (config_.publish_joystick) {
    // In joystick mode the input already is on the topic: publishing it again would feed the
    // simulator its own samples.
    joystick_out_ = std::make_unique<dds::Writer<msg::JoystickInputPubSubType>>(
        *participant_, dds::topics::kJoystick, dds::qos::event_writer(16));
  }
  status_ = std::make_unique<app::StatusReporter>(*participant_, config_.common.name);
}

Eigen::VectorXd stick_velocities(const RobotModel& robot, const ControlPattern& pattern,
                                 const msg::Instruction& instruction) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot.dof()));
  for (const StickAxis& a : pattern.axes) {
    for (const msg::StickCommand& c : instruction.sticks()) {
      if (c.stick() != a.stick || c.axis() != a.axis || a.joint >= robot.dof()) continue;
      const double deflection = std::clamp(c.deflection(), -1.0, 1.0);
      v[static_cast<Eigen::Index>(a.joint)] +=
          a.sign * deflection * robot.joints[a.joint].max_velocity;
    }
  }
  return v;
}

Eigen::VectorXd deflection_velocities(const RobotModel& robot, const ControlPattern& pattern,
                                      const std::vector<msg::StickCommand>& axes) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot.dof()));
  for (const StickAxis& a : pattern.axes) {
    for (const msg::StickCommand& c : axes) {
      if (c.stick() != a.stick || c.axis() != a.axis || a.joint >= robot.dof() ||
          !std::isfinite(c.deflection())) {
        continue;
      }
      v[static_cast<Eigen::Index>(a.joint)] +=
          a.sign * std::clamp(c.deflection(), -1.0, 1.0) * robot.joints[a.joint].max_velocity;
    }
  }
  return v;
}

std::vector<double> velocity_deflections(const RobotModel& robot, const ControlPattern& pattern,
                                         const Eigen::VectorXd& velocity) {
  std::vector<double> d;
  d.reserve(pattern.axes.size());
  for (const StickAxis& a : pattern.axes) {
    d.push_back(a.joint < robot.dof() && a.joint < static_cast<std::size_t>(velocity.size())
                    ? std::clamp(a.sign * velocity[static_cast<Eigen::Index>(a.joint)] /
                                     robot.joints[a.joint].max_velocity,
                                 -1.0, 1.0)
                    : 0.0);
  }
  return d;
}

msg::JoystickInput make_joystick(const std::string& robot_id, double stamp,
                                 const ControlPattern& pattern,
                                 const std::vector<double>& deflections) {
  msg::JoystickInput j;
  j.robot_id(robot_id);
  j.stamp(stamp);
  j.pattern(pattern.name);
  std::vector<msg::StickCommand> axes;
  for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
    msg::StickCommand c;
    c.stick(pattern.axes[a].stick);
    c.axis(pattern.axes[a].axis);
    c.deflection(a < deflections.size() ? deflections[a] : 0.0);
    axes.push_back(std::move(c));
  }
  j.axes(std::move(axes));
  return j;
}

SimNode::~SimNode() {
  state_out_.reset();
  task_out_.reset();
  demo_out_.reset();
  instruction_in_.reset();
  joystick_in_.reset();
  joystick_out_.reset();
  status_.reset();
  participant_.reset();
}

void SimNode::publish_task(const Demonstration& demo) {
  msg::TaskConfig t;
  t.robot_id(config_.robot_id);
  t.stamp(app::wall_time());
  t.revision(++revision_);
  t.objects(app::objects_message(demo.objects));
  if (task_out_->write(t) != ReturnCode_t::RETCODE_OK) {
    spdlog::warn("task configuration revision {} not accepted by DDS", revision_);
  }
  // Reliable, but on another topic than the best-effort samples: let it land first, so that the
  // demo's first samples are not answered under the previous configuration.
  task_out_->wait_for_acknowledgments(1000ms);
  spdlog::info("task configuration revision {} ({})", revision_, demo.name);
}

void SimNode::publish_demo_event(msg::DemoEventKind kind, const std::string& demo_id,
                                 const Demonstration& demo, std::uint64_t count,
                                 const msg::RobotState* state) {
  msg::DemoEvent e;
  e.robot_id(config_.robot_id);
  e.demo_id(demo_id);
  e.kind(kind);
  e.sample_count(count);
  if (state != nullptr) e.state(*state);
  if (kind == msg::DEMO_BEGIN) e.objects(app::objects_message(demo.objects));
  // Lossless: retry while the reader's history is full rather than drop the sample.
  if (!demo_out_->write_reliably(e, 5000ms)) {
    ++counters_["demo_events_failed"];
    spdlog::error("demo '{}': event not accepted within 5 s", demo_id);
  }
}

void SimNode::wait_for_readers() {
  if (config_.wait_for_readers <= 0) return;
  // In slices, so that a stop request is honoured while waiting.
  const auto until = dds::Clock::now() + std::chrono::milliseconds(config_.wait_for_readers_ms);
  auto matched = [&] {
    return state_out_->matched() >= config_.wait_for_readers && task_out_->matched() >= 1 &&
           (!demo_out_ || demo_out_->matched() >= 1);
  };
  while (!matched() && dds::Clock::now() < until) {
    if (state_out_->wait_for_matched(config_.wait_for_readers, 100ms) && matched()) break;
    if (stop_requested()) return;
  }
  if (!matched()) {
    spdlog::warn("only {} live-state readers after {} ms; starting anyway", state_out_->matched(),
                 config_.wait_for_readers_ms);
  }
}

void SimNode::run() {
  status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
  next_status_ = dds::Clock::now() + std::chrono::milliseconds(config_.status_period_ms);
  wait_for_readers();
  if (config_.operator_mode == "novice") {
    novice();
    if (config_.sessions > 0) {  // done: the run is over
      status_->publish(msg::SERVICE_STOPPING, 0, counters_, "");
      status_->flush(200ms);
      return;
    }
  } else if (config_.operator_mode == "follow" || config_.operator_mode == "joystick") {
    drive();
  } else {
    replay();
  }
  const auto status_period = std::chrono::milliseconds(config_.status_period_ms);
  while (!wait_for_stop(status_period)) status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
  status_->publish(msg::SERVICE_STOPPING, 0, counters_, "");
  status_->flush(200ms);
  if (demo_out_) demo_out_->wait_for_acknowledgments(1000ms);
}

void SimNode::publish_joystick(const ControlPattern& pattern, double stamp,
                               const std::vector<double>& deflections) {
  if (!joystick_out_) return;
  if (joystick_out_->write(make_joystick(config_.robot_id, stamp, pattern, deflections)) ==
      ReturnCode_t::RETCODE_OK) {
    ++counters_["joystick_sent"];
  }
}

std::vector<double> SimNode::operator_deflections(const ControlPattern& pattern) {
  if (instruction_in_) {
    // The operator reacts to the newest instruction for this robot (one period of delay) and
    // moves the sticks as instructed; anything but an instruction releases them.
    while (auto ins = instruction_in_->try_take()) {
      if (ins->robot_id() != config_.robot_id) continue;
      deflections_.assign(pattern.axes.size(), 0.0);
      if (ins->status() != msg::INSTRUCTION_OK) continue;
      for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
        for (const msg::StickCommand& c : ins->sticks()) {
          if (c.stick() == pattern.axes[a].stick && c.axis() == pattern.axes[a].axis) {
            deflections_[a] = std::clamp(c.deflection(), -1.0, 1.0);
          }
        }
      }
    }
  }
  if (joystick_in_) {
    while (auto j = joystick_in_->try_take()) {
      if (j->robot_id() != config_.robot_id) continue;
      // Read in the sample's own pattern when the robot has it, then expressed in ours.
      const ControlPattern* in = robot_.find_pattern(j->pattern());
      const Eigen::VectorXd v = deflection_velocities(robot_, in ? *in : pattern, j->axes());
      deflections_ = velocity_deflections(robot_, pattern, v);
      joystick_rx_ = dds::Clock::now();
      ++counters_["joystick_received"];
    }
    // A released or vanished joystick (browser closed, cable pulled) stops the machine.
    if (joystick_rx_ && dds::Clock::now() - *joystick_rx_ >
                            std::chrono::milliseconds(config_.joystick_timeout_ms)) {
      deflections_.assign(pattern.axes.size(), 0.0);
      joystick_rx_.reset();
    }
  }
  deflections_.resize(pattern.axes.size(), 0.0);
  return deflections_;
}

void SimNode::drive() {
  const ControlPattern& pattern = *robot_.find_pattern(config_.pattern);
  const Demonstration& start = demos_.front();  // task configuration and start posture
  const double dt = 1.0 / robot_.sample_rate;
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(dt / config_.speed));
  const auto n = static_cast<Eigen::Index>(robot_.dof());
  double time_offset = 0.0;
  while (!stop_requested()) {
    publish_task(start);
    if (wait_for_stop(std::chrono::milliseconds(config_.start_delay_ms))) return;
    Eigen::VectorXd q = start.position.row(0).transpose();
    Demonstration one;  // a single-sample buffer for make_state
    one.position.resize(1, n);
    one.velocity.resize(1, n);
    one.pose.resize(1, 4);
    one.time = {0.0};
    auto next = dds::Clock::now();
    const auto steps = static_cast<std::size_t>(config_.follow_duration * robot_.sample_rate);
    for (std::size_t i = 0; i < steps && !stop_requested(); ++i) {
      const std::vector<double> sticks = operator_deflections(pattern);
      std::vector<msg::StickCommand> axes;
      for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
        msg::StickCommand c;
        c.stick(pattern.axes[a].stick);
        c.axis(pattern.axes[a].axis);
        c.deflection(sticks[a]);
        axes.push_back(std::move(c));
      }
      Eigen::VectorXd v = deflection_velocities(robot_, pattern, axes);
      for (Eigen::Index j = 0; j < n; ++j) {
        const JointSpec& spec = robot_.joints[static_cast<std::size_t>(j)];
        const double target = q[j] + v[j] * dt;
        q[j] = std::clamp(target, spec.min_position, spec.max_position);
        if (q[j] != target) v[j] = 0.0;  // at a joint limit the cylinder stops
      }
      one.time[0] = static_cast<double>(i) * dt;
      one.position.row(0) = q.transpose();
      one.velocity.row(0) = v.transpose();
      one.pose.row(0) = robot_.forward_kinematics(q).transpose();
      msg::RobotState state = make_state(config_.robot_id, one, 0, time_offset, sequence_++);
      state.joystick(sticks);  // what the operator does with the sticks (limits stop joints)
      state_out_->write(state);
      ++counters_["states_sent"];
      publish_joystick(pattern, state.stamp(), sticks);
      if (pace(next, period)) return;
    }
    time_offset += config_.follow_duration + dt;
  }
}

bool SimNode::pace(dds::Clock::time_point& next, dds::Clock::duration period) {
  if (dds::Clock::now() >= next_status_) {
    status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
    next_status_ = dds::Clock::now() + std::chrono::milliseconds(config_.status_period_ms);
  }
  next += period;
  const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next - dds::Clock::now());
  return wait.count() > 0 && wait_for_stop(wait);
}

void SimNode::write_summary(const std::string& text) {
  if (config_.summary_file.empty()) return;
  try {
    io::write_file_atomic(config_.summary_file, text);
  } catch (const std::exception& e) {
    spdlog::error("summary_file: {}", e.what());
  }
}

void SimNode::novice() {
  const ControlPattern& pattern = *robot_.find_pattern(config_.pattern);
  study::StudyConfig sc =
      config_.study.empty() ? study::StudyConfig{} : study::load_study_config(config_.study);
  sc.pattern = config_.pattern;
  const sim::Display display = config_.novice_display == "bars"      ? sim::Display::kBars
                               : config_.novice_display == "circles" ? sim::Display::kCircles
                                                                      : sim::Display::kNone;
  study::LiveOperator op(robot_, sc, display, config_.novice_seed);
  const double dt = 1.0 / robot_.sample_rate;
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(dt / config_.speed));
  const auto wall_start = dds::Clock::now();
  std::vector<study::CycleMetrics> all;
  std::uint64_t instructions = 0, answered = 0, samples = 0, policy_version = 0;
  double time_offset = 0.0, simulated = 0.0;
  for (int session = 0; (config_.sessions == 0 || session < config_.sessions) &&
                        !stop_requested();
       ++session) {
    const sim::TruckTask task = study::draw_task(
        robot_, sim::derive_seed(config_.novice_seed, static_cast<std::uint64_t>(session), 3));
    Demonstration placement;
    placement.name = "novice session " + std::to_string(session + 1);
    placement.objects = task.objects();
    publish_task(placement);
    if (wait_for_stop(std::chrono::milliseconds(config_.start_delay_ms))) break;
    op.begin(task);
    op.show({});
    auto next = dds::Clock::now();
    double cycle_start = 0.0;
    std::size_t dumps = 0;
    std::uint64_t last_sequence = 0;
    bool timed_out = false;
    while (!stop_requested() && dumps < static_cast<std::size_t>(config_.novice_cycles)) {
      // What arrived since the last sample: the screen shows the newest instruction; the one
      // answering the last sample also goes into the cycle metrics.
      while (auto ins = instruction_in_->try_take()) {
        if (ins->robot_id() != config_.robot_id) continue;
        ++instructions;
        policy_version = ins->policy_version();
        std::vector<double> shown;
        if (ins->status() == msg::INSTRUCTION_OK) {
          shown.assign(pattern.axes.size(), 0.0);
          for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
            for (const msg::StickCommand& c : ins->sticks()) {
              if (c.stick() == pattern.axes[a].stick && c.axis() == pattern.axes[a].axis) {
                shown[a] = std::clamp(c.deflection(), -1.0, 1.0);
              }
            }
          }
          if (samples > 0 && ins->source_sequence() == last_sequence) {
            try {
              op.answer(primitive_from_string(ins->current_primitive(), robot_.dof()),
                        ins->erroneous());
              ++answered;
            } catch (const std::invalid_argument&) {
              ++counters_["instructions_malformed"];
            }
          }
        }
        op.show(shown);
      }
      const sim::PlantEvent event = op.step();
      const sim::ExcavatorPlant& plant = op.plant();
      msg::RobotState state;
      state.robot_id(config_.robot_id);
      state.stamp(time_offset + plant.time());
      last_sequence = sequence_;
      state.sequence_number(sequence_++);
      state.position(std::vector<double>(plant.position().data(),
                                         plant.position().data() + plant.position().size()));
      state.velocity(op.measured_velocity());
      state.pose().x(plant.pose()[0]);
      state.pose().y(plant.pose()[1]);
      state.pose().z(plant.pose()[2]);
      state.pose().pitch(plant.pose()[3]);
      state.joystick(op.deflection());
      state_out_->write(state);
      ++samples;
      ++counters_["states_sent"];
      publish_joystick(pattern, state.stamp(), op.deflection());
      if (event == sim::PlantEvent::kDump) {
        ++dumps;
        ++counters_["dumps"];
        cycle_start = plant.time();
        spdlog::info("session {}: cycle {} done at {:.1f} s, dump {:.3f} m above the bed",
                     session + 1, dumps, plant.time(), plant.monitor().last_dump_height());
      } else if (event == sim::PlantEvent::kSpill) {
        ++counters_["spills"];
      } else if (plant.time() - cycle_start >= sc.max_cycle_time - 1e-9) {
        timed_out = true;
        spdlog::warn("session {}: cycle {} timed out after {:.0f} s", session + 1, dumps + 1,
                     sc.max_cycle_time);
        break;
      }
      if (pace(next, period)) break;
    }
    if (stop_requested() && dumps < static_cast<std::size_t>(config_.novice_cycles)) break;
    for (const auto& c : op.cycles()) all.push_back(c);
    simulated += op.plant().time();
    time_offset += op.plant().time() + dt;
    const study::SessionMetrics m = study::session_metrics(all);
    const double wall = std::chrono::duration<double>(dds::Clock::now() - wall_start).count();
    auto num = [](double v) { return std::isnan(v) ? std::string(".nan") : fmt::format("{:.3f}", v); };
    std::string text = "# coteach-sim, operator: novice (docs/deployment.md); totals so far\n";
    text += "robot_id: " + config_.robot_id + "\n";
    text += "display: " + config_.novice_display + "\n";
    text += "sessions: " + std::to_string(session + 1) + "\n";
    text += "cycles: " + std::to_string(m.cycles) + "\n";
    text += "cycles_completed: " + std::to_string(m.completed) + "\n";
    text += "cycle_time_mean: " + num(m.cycle_time) + "  # [s] simulated\n";
    text += "actions_per_cycle: " + num(m.primitives) + "  # changes of the operator's primitive\n";
    text += "erroneous_actions_per_cycle: " + num(m.erroneous) + "\n";
    text += "dump_height_mean: " + num(m.dump_height) + "  # [m] above the truck bed\n";
    text += "spills: " + std::to_string(m.spills) + "\n";
    text += "policy_version: " + std::to_string(policy_version) + "\n";
    text += "instructions: " + std::to_string(instructions) + "\n";
    text += "instructions_per_second: " + num(static_cast<double>(instructions) / wall) +
            "  # received, wall clock\n";
    text += "answered_fraction: " +
            num(samples ? static_cast<double>(answered) / static_cast<double>(samples) : 0.0) +
            "  # samples answered before the next one\n";
    text += "simulated_time: " + num(simulated) + "  # [s]\n";
    text += "wall_time: " + num(wall) + "  # [s] (speed " + num(config_.speed) + ")\n";
    write_summary(text);
    spdlog::info("session {} done: {} of {} cycles completed{}", session + 1, m.completed,
                 m.cycles, timed_out ? " (timed out)" : "");
  }
}

void SimNode::replay() {
  const ControlPattern* pattern = robot_.find_pattern(config_.pattern);  // may be absent here
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(1.0 / (robot_.sample_rate * config_.speed)));
  double time_offset = 0.0;
  std::uint64_t pass = 0;
  do {
    for (const Demonstration& demo : demos_) {
      if (stop_requested()) break;
      publish_task(demo);
      if (wait_for_stop(std::chrono::milliseconds(config_.start_delay_ms))) break;
      const std::string demo_id = demo.name + "_" + std::to_string(pass);
      if (demo_out_) publish_demo_event(msg::DEMO_BEGIN, demo_id, demo, 0, nullptr);
      std::uint64_t recorded = 0;
      // Absolute schedule: a late tick does not shift the ones after it.
      auto next = dds::Clock::now();
      for (std::size_t i = 0; i < demo.size() && !stop_requested(); ++i) {
        msg::RobotState state = make_state(config_.robot_id, demo, i, time_offset, sequence_++);
        if (pattern != nullptr) {
          // The sticks an operator holds to produce the recorded joint velocities.
          state.joystick(velocity_deflections(
              robot_, *pattern, demo.velocity.row(static_cast<Eigen::Index>(i)).transpose()));
        }
        state_out_->write(state);
        ++counters_["states_sent"];
        if (pattern != nullptr) publish_joystick(*pattern, state.stamp(), state.joystick());
        if (demo_out_) {
          publish_demo_event(msg::DEMO_SAMPLE, demo_id, demo, 0, &state);
          ++recorded;
        }
        if (pace(next, period)) break;
      }
      // A demo cut short by stop() still ends with its true count: the receiver keeps it.
      if (demo_out_) publish_demo_event(msg::DEMO_END, demo_id, demo, recorded, nullptr);
      // Keep stamps increasing across demos: the next one starts one period later.
      time_offset += demo.time.back() + 1.0 / robot_.sample_rate;
    }
    ++pass;
  } while (config_.loop && !stop_requested());
  if (!stop_requested()) spdlog::info("replay finished after {} samples", sequence_);
}

}  // namespace coteach::sim_node
