#pragma once
// The simulator node's operators: who moves the simulated robot, one sample at a time. Each
// operator is a strategy behind one small interface, on plain structs (the node turns wire
// messages into these and samples back into messages):
//   replay   - plays demonstrations back; its sticks are derived from the demo's joint
//              velocities through the control pattern (ControlPattern::deflections);
//   follow   - holds the sticks as the newest instruction says;
//   joystick - holds the sticks as the newest live joystick sample says, and releases them
//              when that sample is older than a timeout;
//   novice   - a simulated novice loading the truck (coteach/study/novice_operator.hpp: it
//              needs the study's novice model and metrics).
// follow and joystick integrate the joint velocities of their sticks
// (ControlPattern::joint_velocities) from the start posture; a joint at its limit stops.
//
// An operator works in episodes (a demo, a follow episode, a novice session): begin() starts
// the next one (nothing: the operator is done), step() gives the sample of each period until it
// gives nothing (the episode is over). Pure C++; one thread.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::sim {

enum class OperatorMode { kReplay, kFollow, kJoystick, kNovice };

/// "replay", "follow", "joystick" or "novice"; anything else throws std::invalid_argument.
OperatorMode parse_operator_mode(std::string_view name);
std::string_view operator_mode_name(OperatorMode mode);

/// An instruction for this robot, its sticks read in the operator's control pattern.
struct InstructionInput {
  bool ok = false;                    ///< an instruction (anything else: the sticks released)
  std::vector<double> sticks;         ///< per pattern axis, in [-1, 1]; 0 where not instructed
  std::string current_primitive;      ///< the operator's debounced primitive, as on the wire
  bool erroneous = false;             ///< the operator's current action is erroneous
  std::uint64_t source_sequence = 0;  ///< sequence number of the sample it answers
  std::uint64_t policy_version = 0;
};

/// A live joystick sample for this robot, in its own control pattern.
struct JoystickReading {
  std::string pattern;              ///< a pattern of the robot
  std::vector<double> deflections;  ///< per axis of that pattern
};

/// What reached the operator since its last sample, oldest first.
struct OperatorInput {
  double now = 0.0;             ///< [s] a steady clock
  std::uint64_t sequence = 0;   ///< sequence number the next sample will carry
  std::vector<InstructionInput> instructions;
  std::vector<JoystickReading> joystick;
};

/// The start of an episode: what the task configuration shows.
struct Episode {
  std::string name;   ///< the demo's name, "novice session N", ...
  std::string id;     ///< replay: the demo's id on the demo stream (name_pass)
  std::vector<TaskObject> objects;
};

/// Something worth a log line.
struct Note {
  bool warning = false;
  std::string text;
};

/// One sample of the robot.
struct OperatorSample {
  double stamp = 0.0;            ///< [s], increasing over episodes
  Eigen::VectorXd position;      ///< [rad]
  Eigen::VectorXd velocity;      ///< [rad/s]
  Pose pose = Pose::Zero();      ///< [m, m, m, rad]
  std::vector<double> sticks;    ///< per pattern axis; empty without a pattern (replay)
  std::vector<std::string> counted;  ///< counters this sample increments ("dumps", ...)
  std::vector<Note> notes;
  bool session_done = false;     ///< novice: the last sample of a complete session
};

class Operator {
 public:
  virtual ~Operator() = default;
  /// The next episode; nothing when the operator is done.
  virtual std::optional<Episode> begin() = 0;
  /// This period's sample; nothing when the episode is over.
  virtual std::optional<OperatorSample> step(const OperatorInput& input) = 0;
};

/// Plays the demos in order (again and again with loop); stamps continue across demos, one
/// sample period apart. With a pattern, each sample carries the sticks that produce its joint
/// velocities.
class ReplayOperator : public Operator {
 public:
  ReplayOperator(const RobotModel& robot, std::vector<Demonstration> demos,
                 const ControlPattern* pattern, bool loop);
  std::optional<Episode> begin() override;
  std::optional<OperatorSample> step(const OperatorInput& input) override;

 private:
  const RobotModel& robot_;
  std::vector<Demonstration> demos_;
  const ControlPattern* pattern_;
  bool loop_;
  std::size_t demo_ = 0, sample_ = 0;
  std::uint64_t pass_ = 0;
  bool started_ = false;
  double time_offset_ = 0.0;  ///< [s]
};

/// Moves the joints with its sticks from the start demo's first posture, in episodes of
/// `duration` [s] (each starts over from that posture).
class StickOperator : public Operator {
 public:
  StickOperator(const RobotModel& robot, const ControlPattern& pattern, Demonstration start,
                double duration);
  std::optional<Episode> begin() override;
  std::optional<OperatorSample> step(const OperatorInput& input) override;

 protected:
  /// The sticks (per axis of pattern()) for this period.
  virtual std::vector<double> sticks(const OperatorInput& input) = 0;
  const RobotModel& robot() const { return robot_; }
  const ControlPattern& pattern() const { return pattern_; }

 private:
  const RobotModel& robot_;
  const ControlPattern& pattern_;
  Demonstration start_;
  double duration_;            ///< [s]
  std::size_t steps_, step_ = 0;
  Eigen::VectorXd q_;          ///< [rad]
  double time_offset_ = 0.0;   ///< [s]
};

/// follow: the newest instruction's sticks (one period of delay); anything but an instruction
/// releases them.
class FollowOperator : public StickOperator {
 public:
  using StickOperator::StickOperator;

 protected:
  std::vector<double> sticks(const OperatorInput& input) override;

 private:
  std::vector<double> held_;
};

/// joystick: the newest joystick sample's sticks, read in its own pattern and expressed in
/// ours; released once the newest sample is older than timeout [s] (browser closed, cable
/// pulled).
class JoystickOperator : public StickOperator {
 public:
  JoystickOperator(const RobotModel& robot, const ControlPattern& pattern, Demonstration start,
                   double duration, double timeout);

 protected:
  std::vector<double> sticks(const OperatorInput& input) override;

 private:
  double timeout_;                 ///< [s]
  std::vector<double> held_;
  std::optional<double> received_;  ///< [s] when the newest sample arrived
};

}  // namespace coteach::sim
