#pragma once
// Simulated live robot: publishes the task configuration (durable) and the robot state at the
// robot's sample rate. Its operator either replays demonstrations (simulated in-process or read
// from a dataset manifest), follows the instructions it receives (the instructed stick
// deflections drive the joints: velocity = sign x deflection x max velocity, as on the machine),
// or is a person at a joystick: the newest JoystickInput for its robot_id drives the joints.
// In replay and follow mode it also publishes, for every state sample, the stick deflections of
// its operator on rt/coteach/joystick (replay: derived from the demo's joint velocities through
// the control pattern, deflection = velocity / (sign x max velocity), clamped to [-1, 1]).
//
// Threading: listener threads only copy instructions / joystick samples into the readers'
// queues; run() does the rest.
#include <cstdint>
#include <map>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"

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
  /// "replay" (the demos), "follow" (the instructions), "joystick" (rt/coteach/joystick) or
  /// "novice" (a simulated novice loading the truck, looking at the instructions)
  std::string operator_mode = "replay";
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
  /// task configuration, and of the demo stream when publishing demos) have matched:
  /// best-effort samples sent before matching are lost.
  int wait_for_readers = 0;
  int wait_for_readers_ms = 10000;    ///< [ms] bound of that wait
  int state_deadline_ms = 200;        ///< [ms] offered DEADLINE of the live state
  int status_period_ms = 1000;        ///< [ms]
};

SimNodeConfig load_sim_node_config(const app::LaunchOptions& options);

/// A demo's sample i as a wire message (stamp = time_offset + demo time).
msg::RobotState make_state(const std::string& robot_id, const Demonstration& demo, std::size_t i,
                           double time_offset, std::uint64_t sequence);

/// Joint velocities [rad/s] the operator produces with the instructed stick deflections, read
/// in the robot's control pattern (sticks matched by stick and axis name).
Eigen::VectorXd stick_velocities(const RobotModel& robot, const ControlPattern& pattern,
                                 const msg::Instruction& instruction);

/// Joint velocities [rad/s] of stick deflections (stick, axis, deflection) read in `pattern`:
/// velocity = sign x clamp(deflection, -1, 1) x max velocity; unknown axes are ignored.
Eigen::VectorXd deflection_velocities(const RobotModel& robot, const ControlPattern& pattern,
                                      const std::vector<msg::StickCommand>& axes);

/// Per axis of `pattern`: the deflection that produces joint velocity v [rad/s],
/// clamp(sign x v / max velocity, -1, 1) (the inverse of deflection_velocities).
std::vector<double> velocity_deflections(const RobotModel& robot, const ControlPattern& pattern,
                                         const Eigen::VectorXd& velocity);

/// A JoystickInput sample: one StickCommand per axis of `pattern` with the given deflections.
msg::JoystickInput make_joystick(const std::string& robot_id, double stamp,
                                 const ControlPattern& pattern,
                                 const std::vector<double>& deflections);

class SimNode : public app::Application {
 public:
  explicit SimNode(SimNodeConfig config);
  ~SimNode() override;
  void run() override;

 private:
  void publish_task(const Demonstration& demo);
  void replay();
  /// follow / joystick: integrates the operator's joint velocities from the start posture.
  void drive();
  /// The operator's stick deflections (per pattern axis) for the next sample; follow: the
  /// newest instruction, joystick: the newest live joystick sample.
  std::vector<double> operator_deflections(const ControlPattern& pattern);
  /// novice: sessions of novice_cycles cycles each; returns when done (or stopped).
  void novice();
  void write_summary(const std::string& text);
  /// After a sample: the status heartbeat when due, then a sleep until the next slot of the
  /// absolute schedule `next` (advanced by period, so a late tick does not shift later ones).
  /// Returns true when stopping.
  bool pace(dds::Clock::time_point& next, dds::Clock::duration period);
  void publish_joystick(const ControlPattern& pattern, double stamp,
                        const std::vector<double>& deflections);
  void wait_for_readers();
  void publish_demo_event(msg::DemoEventKind kind, const std::string& demo_id,
                          const Demonstration& demo, std::uint64_t count,
                          const msg::RobotState* state);

  SimNodeConfig config_;
  RobotModel robot_;
  std::vector<Demonstration> demos_;
  std::uint64_t sequence_ = 0;
  std::uint64_t revision_ = 0;
  std::map<std::string, std::uint64_t> counters_;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RobotStatePubSubType>> state_out_;
  std::unique_ptr<dds::Writer<msg::TaskConfigPubSubType>> task_out_;
  std::unique_ptr<dds::Writer<msg::DemoEventPubSubType>> demo_out_;  // only with publish_demos
  std::unique_ptr<dds::Reader<msg::InstructionPubSubType>> instruction_in_;  // follow mode
  std::unique_ptr<dds::Reader<msg::JoystickInputPubSubType>> joystick_in_;   // joystick mode
  std::unique_ptr<dds::Writer<msg::JoystickInputPubSubType>> joystick_out_;  // replay / follow
  std::vector<double> deflections_;   ///< follow / joystick: the operator's current ones
  std::optional<dds::Clock::time_point> joystick_rx_;  ///< joystick: when the newest arrived
  std::unique_ptr<app::StatusReporter> status_;
  dds::Clock::time_point next_status_{};  ///< next heartbeat of pace()
};

}  // namespace coteach::sim_node
