// The simulator node's configuration (docs/deployment.md: coteach-sim).
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "coteach/io/input_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "coteach/study/study_yaml.hpp"
#include "sim_node.hpp"

namespace coteach::sim_node {

using sim::OperatorMode;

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
  std::string mode(sim::operator_mode_name(c.operator_mode));
  m.optional("operator", mode);
  try {
    c.operator_mode = sim::parse_operator_mode(mode);
  } catch (const std::invalid_argument& e) {
    m.fail("operator", e.what());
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
  // Counts bounded so that a typo cannot simulate for hours before the first sample.
  m.check_range("demos", c.demos, 1, 1000);
  m.check_range("cycles", c.cycles, 1, 100);
  m.check_range("novice_cycles", c.novice_cycles, 1, 100);
  m.check_file("robot", c.robot, "robot description");
  m.check_file("manifest", c.manifest, "dataset manifest");
  m.check_file("study", c.study, "study configuration");
  if (c.manifest.empty()) {
    const RobotModel robot = c.robot.empty() ? sim::default_excavator() : io::load_robot(c.robot);
    const bool needs_pattern = c.operator_mode != sim::OperatorMode::kReplay || c.publish_joystick;
    if (needs_pattern && robot.find_pattern(c.pattern) == nullptr) {
      m.fail("pattern", "robot '" + robot.name + "' has no control pattern '" +
                            io::excerpt(c.pattern) + "'");
    }
  }
  if (!c.study.empty()) (void)study::load_study_config(c.study);  // its errors name its lines
  m.finish();
  return c;
}

void load_robot_and_demos(const SimNodeConfig& config, RobotModel& robot,
                          std::vector<Demonstration>& demos) {
  if (!config.manifest.empty()) {
    io::Dataset ds = io::load_dataset(config.manifest);
    robot = ds.robot;
    demos = std::move(ds.demos);
    spdlog::info("replaying {} demonstrations of {}", demos.size(), config.manifest.string());
  } else {
    robot = config.robot.empty() ? sim::default_excavator() : io::load_robot(config.robot);
    sim::SimOptions opts;
    opts.demos = static_cast<std::size_t>(config.demos);
    opts.cycles = static_cast<std::size_t>(config.cycles);
    opts.seed = config.seed;
    const sim::SimulatedDataset ds = sim::excavator_geometry(robot)
                                         ? sim::simulate_truck_loading(robot, opts)
                                         : sim::simulate_generic(robot, opts);
    for (const auto& d : ds.demos) demos.push_back(d.demo);
    spdlog::info("simulated {} demonstrations (seed {}, {} cycles) of robot '{}'", demos.size(),
                 config.seed, config.cycles, robot.name);
  }
}

std::unique_ptr<sim::Operator> make_operator(const SimNodeConfig& config, const RobotModel& robot,
                                             const ControlPattern* pattern,
                                             std::vector<Demonstration> demos) {
  const double duration = config.follow_duration;
  switch (config.operator_mode) {
    case OperatorMode::kReplay:
      return std::make_unique<sim::ReplayOperator>(robot, std::move(demos), pattern,
                                                   config.loop);
    case OperatorMode::kFollow:
      return std::make_unique<sim::FollowOperator>(robot, *pattern, demos.front(), duration);
    case OperatorMode::kJoystick:
      return std::make_unique<sim::JoystickOperator>(robot, *pattern, demos.front(), duration,
                                                     config.joystick_timeout_ms / 1000.0);
    case OperatorMode::kNovice: break;
  }
  study::StudyConfig sc =
      config.study.empty() ? study::StudyConfig{} : study::load_study_config(config.study);
  sc.pattern = config.pattern;
  const sim::Display display = config.novice_display == "bars"      ? sim::Display::kBars
                               : config.novice_display == "circles" ? sim::Display::kCircles
                                                                      : sim::Display::kNone;
  return std::make_unique<study::NoviceOperator>(
      robot, sc, display, config.novice_seed, static_cast<std::size_t>(config.novice_cycles),
      static_cast<std::size_t>(config.sessions));
}

}  // namespace coteach::sim_node
