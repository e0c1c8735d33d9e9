#pragma once
// Simulated live robot: publishes the task configuration (durable) and the robot state at the
// robot's sample rate. Its operator either replays demonstrations (simulated in-process or read
// from a dataset manifest), follows the instructions it receives (the instructed stick
// deflections drive the joints: velocity = sign x deflection x max velocity, as on the machine),
// is a person at a joystick (the newest JoystickInput for its robot_id drives the joints), or
// is a simulated novice loading the truck, looking at the instructions. In every mode but
// joystick it also publishes, for every state sample, the stick deflections of its operator on
// rt/coteach/joystick (replay: derived from the demo's joint velocities through
// the control pattern, deflection = velocity / (sign x max velocity), clamped to [-1, 1]).
//
// The operators themselves are strategies in common (coteach/sim/operators.hpp); this node only
// turns wire messages into their inputs and their samples into wire messages, on a ServiceLoop.
//
// Threading: listener threads only copy instructions / joystick samples into the readers'
// queues; run() does the rest.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/service_loop.hpp"
#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "coteach/sim/operators.hpp"
#include "coteach/study/novice_operator.hpp"

namespace coteach::sim_node {

struct SimNodeConfig {
  app::CommonConfig common;
  std::string robot_id = "sim1";      ///< key of the published instances
  std::filesystem::path robot;        ///< robot description; empty = the built-in excavator
  std::filesystem::path manifest;     ///< replay these demos; empty = simulate (below)
  std::uint64_t seed = 1;             ///< simulate: scripted-expert seed
  int demos = 1;                      ///< simulate: number of demonstrations
  int cycles = 2;                     ///< simulate: task cycles per demonstration
  double speed = 1.0;                 ///< replay speed factor (2 = twice real time)
  bool loop = false;                  ///< start over after the last demo
  /// Also publish each replayed demo as a recording on rt/coteach/state/demo (lossless).
  bool publish_demos = false;
  /// operator: "replay" (the demos), "follow" (the instructions), "joystick"
  /// (rt/coteach/joystick) or "novice" (a simulated novice loading the truck, looking at the
  /// instructions)
  sim::OperatorMode operator_mode = sim::OperatorMode::kReplay;
  std::string pattern = "iso";        ///< control pattern the sticks are read / written in
  /// replay / follow: publish the operator's stick deflections on rt/coteach/joystick
  bool publish_joystick = true;
  /// [ms] joystick: a sample older than this no longer moves the joints (stick released)
  int joystick_timeout_ms = 500;
  double follow_duration = 60.0;      ///< [s] follow: episode length, then a new episode
  int start_delay_ms = 0;             ///< [ms] after the task configuration, before samples
  // novice: the simulated study's novice and plant (docs/study.md) guided live.
  std::string novice_display = "bars";  ///< what its screen shows: bars, circles or none
  std::uint64_t novice_seed = 1;      ///< novice profile, behaviour and truck placements
  int novice_cycles = 3;              ///< truck-loading cycles per session (new placement each)
  int sessions = 1;                   ///< sessions, then the process exits 0; 0 = run until stopped
  std::filesystem::path study;        ///< study config (plant and novice ranges); empty = defaults
  std::filesystem::path summary_file; ///< written atomically after every session; empty = none
  /// Before the first sample, wait until this many readers of the live state (and one of the
  /// task configuration) have matched: best-effort samples sent before matching are lost.
  /// With publish_demos, the first sample always waits for a reader of the demo stream (a
  /// recorder), whatever this says: a demo begun before it matched would be lost whole.
  int wait_for_readers = 0;
  int wait_for_readers_ms = 10000;    ///< [ms] bound of either wait, then it starts anyway
  int state_deadline_ms = 200;        ///< [ms] offered DEADLINE of the live state
  int status_period_ms = 1000;        ///< [ms]
};

SimNodeConfig load_sim_node_config(const app::LaunchOptions& options);

/// The robot and the demos of a configuration: the manifest's, or simulated ones.
void load_robot_and_demos(const SimNodeConfig& config, RobotModel& robot,
                          std::vector<Demonstration>& demos);

/// The operator of the configuration (the mode chosen once, here); pattern may be null only in
/// replay.
std::unique_ptr<sim::Operator> make_operator(const SimNodeConfig& config, const RobotModel& robot,
                                             const ControlPattern* pattern,
                                             std::vector<Demonstration> demos);

/// Per axis of `pattern`: the deflection of the stick command for that axis (matched by stick
/// and axis name; the last one counts), clamped to [-1, 1]; 0 where there is none.
std::vector<double> axis_deflections(const ControlPattern& pattern,
                                     const std::vector<msg::StickCommand>& sticks);

/// A JoystickInput sample: one StickCommand per axis of `pattern` with the given deflections.
msg::JoystickInput make_joystick(const std::string& robot_id, double stamp,
                                 const ControlPattern& pattern,
                                 const std::vector<double>& deflections);

/// An instruction for this robot as the operator reads it (sticks in `pattern`).
sim::InstructionInput instruction_input(const msg::Instruction& ins,
                                        const ControlPattern& pattern);

/// The novice summary file (YAML): totals so far, after `wall` [s] of wall clock.
std::string summary_yaml(const SimNodeConfig& config, const study::NoviceTotals& totals,
                         double wall);

/// The adapter between the wire and the operator (coteach/sim/operators.hpp): on a ServiceLoop
/// tick it waits for readers, begins episodes (publishing their task configuration) and, on the
/// sample schedule, gives the operator what arrived and publishes the sample it returns.
class SimNode : public app::Application {
 public:
  explicit SimNode(SimNodeConfig config);
  ~SimNode() override;
  void run() override;
  void on_stop() override;

 private:
  void open_endpoints();
  void tick();
  bool readers_ready();
  /// Begins the next episode; false when there is none (the operator is done).
  bool begin_episode();
  void end_episode();
  sim::OperatorInput take_input();
  void emit(const sim::OperatorSample& s);
  void write_summary();
  void publish_task(const sim::Episode& episode);
  void publish_demo_event(msg::DemoEventKind kind, std::uint64_t count,
                          const msg::RobotState* state);

  SimNodeConfig config_;
  RobotModel robot_;
  const ControlPattern* pattern_ = nullptr;  ///< absent only in replay without joystick output
  std::unique_ptr<sim::Operator> operator_;
  study::NoviceOperator* novice_ = nullptr;  ///< operator_, in novice mode
  std::uint64_t sequence_ = 0;
  std::uint64_t revision_ = 0;

  // Where the loop is.
  bool readers_ok_ = false;
  dds::Clock::time_point readers_until_{};
  bool in_episode_ = false;
  bool done_ = false;      ///< the operator has nothing more; idle until stopped
  bool finished_ = false;  ///< novice with a session count: done, the run is over
  std::optional<sim::Episode> episode_;
  bool demo_open_ = false;      ///< replay with publish_demos: a demo is open on the demo stream
  std::uint64_t recorded_ = 0;  ///< its samples so far
  dds::Clock::duration period_{};
  dds::Clock::time_point next_{};  ///< the next sample's slot (absolute schedule)
  dds::Clock::time_point wall_start_{};

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RobotStatePubSubType>> state_out_;
  std::unique_ptr<dds::Writer<msg::TaskConfigPubSubType>> task_out_;
  std::unique_ptr<dds::Writer<msg::DemoEventPubSubType>> demo_out_;  // only with publish_demos
  std::unique_ptr<dds::Reader<msg::InstructionPubSubType>> instruction_in_;  // follow / novice
  std::unique_ptr<dds::Reader<msg::JoystickInputPubSubType>> joystick_in_;   // joystick mode
  std::unique_ptr<dds::Writer<msg::JoystickInputPubSubType>> joystick_out_;  // not joystick mode
  std::unique_ptr<app::ServiceLoop> loop_;
};

}  // namespace coteach::sim_node
