#pragma once
// What the policy server decides per live robot: its task configuration, whether its live state
// is stale, and the answer to each live state (an instruction, or why there is none). The
// Instructors are rebuilt here, between two samples, when the active policy version or the task
// configuration changes. Pure C++ (no DDS): the node converts messages to the plain types below
// and the answers back. One thread at a time (the node serialises the calls).
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "coteach/core/inference.hpp"
#include "policy_switch.hpp"

namespace coteach::policy_server {

/// One live state, as views into the received message (no copy per sample).
struct LiveSample {
  const std::string& robot_id;
  std::uint64_t sequence = 0;
  double stamp = 0.0;                  ///< [s]
  std::span<const double> position;    ///< [rad] per joint
  std::span<const double> velocity;    ///< [rad/s] per joint
  std::array<double, 4> pose{};        ///< end effector x, y, z [m], pitch [rad]
};

/// Why a live state is answered without an instruction (kOk: with one).
enum class AnswerStatus { kOk, kNoPolicy, kNoTask, kBadState, kStale };

struct Answer {
  AnswerStatus status = AnswerStatus::kNoPolicy;
  const PolicyVersion* policy = nullptr;    ///< the active version, nullptr before the first
  const Instruction* instruction = nullptr; ///< kOk: valid until the next call
  /// kOk: the object list the target's object indexes (the serving policy's object_names).
  const std::vector<std::string>* object_names = nullptr;
  double source_stamp = 0.0;        ///< [s] of the state answered (kStale: the last one seen)
  std::uint64_t source_sequence = 0;
};

struct SessionOptions {
  std::string pattern = "iso";         ///< control pattern of the Instructors
  std::vector<std::string> robot_ids;  ///< robots to serve; empty = every robot
  int state_deadline_ms = 200;         ///< [ms] for the stale-state log line
};

/// Why a live state cannot be used, or empty when it can. Values are held to the bounds of
/// recorded demonstrations (io::kMaxCsvValue, io::kMaxCsvTime).
std::string state_problem(const LiveSample& state, std::size_t dof);

class Sessions {
 public:
  using Counters = std::map<std::string, std::uint64_t>;

  /// policies and robot must outlive this; policies may change between calls.
  Sessions(const PolicySwitch& policies, const RobotModel& robot, SessionOptions options);

  bool serves(const std::string& robot_id) const;

  /// A task configuration for a robot. The same revision with the same objects again changes
  /// nothing; anything else starts a new episode (counted as task_configs). Returns true then.
  bool configure(const std::string& robot_id, std::uint64_t revision,
                 std::vector<TaskObject> objects);

  /// Answers one live state (nullopt: a robot not served). A state that does not fit the robot
  /// is rejected before it reaches the Instructor (kBadState, an error).
  std::optional<Answer> answer(const LiveSample& state);

  /// The robot's live state missed its deadline: the stale answer, once per silence (nullopt
  /// while it stays silent, and for robots not served or unnamed).
  std::optional<Answer> silence(const std::string& robot_id);

  /// states_received, states_malformed, task_configs, tasks_unusable, deadline_missed; the
  /// node adds its own counters to the same map.
  Counters& counters() { return counters_; }
  /// Errors since the last call, oldest first (for the node's last error and log).
  std::vector<std::string> take_errors();
  bool has_errors() const { return !errors_.empty(); }

 private:
  struct Session {
    std::vector<TaskObject> task_objects;              // as received
    std::uint64_t task_revision = 0;
    bool has_task = false;
    std::unique_ptr<Instructor> instructor;            // rebuilt on policy swap / new task
    std::uint64_t generation = 0;                      // PolicySwitch generation it was built for
    std::shared_ptr<const InstructionPolicy> policy;   // keeps the Instructor's policy alive
    bool stale = false;
    std::uint64_t last_sequence = 0;
    double last_stamp = 0.0;
    std::string task_error;
  };

  void prepare(const std::string& robot_id, Session& session);
  void error(std::string message);

  const PolicySwitch& policies_;
  const RobotModel& robot_;
  SessionOptions options_;
  std::map<std::string, Session> sessions_;
  Counters counters_;
  std::vector<std::string> errors_;
};

}  // namespace coteach::policy_server
