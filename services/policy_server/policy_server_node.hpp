#pragma once
// Policy server: live robot state + task configuration + policy model in, one instruction per
// live sample out. The inference is coteach::Instructor, the same code as `coteach instruct`.
//
// Threading: DDS listener threads copy samples into the readers' bounded queues and raise
// wakeup_; the policy switch, commands and the model store run on the thread of run(). Live
// states (and the heartbeat after them) are answered on the DDS thread that delivered them when
// the run thread is idle and no command or policy waits (one thread wake-up less per sample),
// else on the run thread. node_mutex_ serialises the two: every handler runs with it held.
// Offered policies are validated (parsed: tens of ms) on a validator thread of their own, so
// live samples keep being answered meanwhile; the validated version is installed by the run
// thread between two samples. Commands wait until no validation is in flight, so they apply to
// the versions offered before them.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <thread>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "policy_switch.hpp"

namespace coteach::policy_server {

struct PolicyServerConfig {
  app::CommonConfig common;
  std::filesystem::path robot;        ///< robot description file (required)
  std::string pattern = "iso";        ///< control pattern for stick commands
  std::filesystem::path model_store;  ///< scanned at start when no policy arrives; may be empty
  std::vector<std::string> robot_ids; ///< robots to serve; empty = every robot
  int state_deadline_ms = 200;        ///< [ms] live state older than this is stale
  int status_period_ms = 1000;        ///< [ms] heartbeat period
  int keep_versions = 8;              ///< validated versions kept for pin / rollback
};

/// Reads the policy server's keys (see config/services/policy_server.yaml); throws io::InputError.
PolicyServerConfig load_policy_server_config(const app::LaunchOptions& options);

/// Converts one core instruction for the wire (robot, stamps and policy fields are the caller's).
/// object_names: the policy's object list (InstructionPolicy::object_names), which the target's
/// object indexes.
void fill_instruction(const Instruction& in, const RobotModel& robot, const ControlPattern& pattern,
                      const std::vector<std::string>& object_names, msg::Instruction& out);

class PolicyServerNode : public app::Application {
 public:
  explicit PolicyServerNode(PolicyServerConfig config);
  ~PolicyServerNode() override;

  void run() override;

 private:
  struct Session {  // one live robot
    std::optional<std::vector<TaskObject>> objects;  // in the policy's object order
    std::optional<msg::TaskConfig> task;             // as received
    std::unique_ptr<Instructor> instructor;          // rebuilt on policy swap / new task
    std::uint64_t generation = 0;                    // PolicySwitch generation it was built for
    std::shared_ptr<const InstructionPolicy> policy; // keeps the Instructor's policy alive
    bool stale = false;
    std::uint64_t last_sequence = 0;
    double last_stamp = 0.0;
    std::string task_error;
  };

  void on_stop() override { wakeup_.notify(); }
  void on_live_state();        // the state reader's notify (DDS thread)
  void serve_live_locked();    // tasks, deadlines, states, heartbeat
  bool control_pending() const;  // a command or policy is queued and not yet taken
  bool serves(const std::string& robot_id) const;
  void handle_policy(const msg::PolicyModel& m);  // queues it for the validator
  void install_validated();                        // run thread, node_mutex_ held
  void validate_loop();                            // the validator thread
  void handle_command(const msg::PolicyCommand& c);
  void handle_task(const msg::TaskConfig& t);
  void handle_state(const msg::RobotState& s);
  void handle_deadline(const msg::RobotState& last);
  void prepare(Session& session);
  void publish_status(msg::ServiceState state);
  void note_error(const std::string& message);

  PolicyServerConfig config_;
  RobotModel robot_;
  const ControlPattern* pattern_ = nullptr;
  PolicySwitch policies_;
  std::map<std::string, Session> sessions_;
  std::string last_error_;
  std::uint64_t reported_version_ = 0;  // in the last status: a change is published at once
  std::string reported_error_;
  std::map<std::string, std::uint64_t> counters_;
  std::uint64_t commands_taken_ = 0;
  std::uint64_t policies_taken_ = 0;
  dds::Clock::time_point store_after_{};  // the store is scanned then if no policy arrived
  bool store_checked_ = false;
  dds::Clock::time_point next_status_{};
  bool serving_ = false;  // run() is in its loop: live states may be answered on DDS threads

  // Guards every member above and the handlers; before the DDS entities so that it outlives
  // their callbacks.
  std::mutex node_mutex_;

  mutable std::mutex validate_mutex_;    // guards the two queues and validator_stop_
  std::condition_variable validate_cv_;
  std::deque<msg::PolicyModel> to_validate_;
  std::deque<ValidatedVersion> validated_;
  bool validator_stop_ = false;
  std::size_t validations_in_flight_ = 0;  // queued, parsing or not yet installed (node_mutex_)
  std::thread validator_;
  // DDS entities: participant first, so that it is destroyed last.
  dds::Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> state_in_;
  std::unique_ptr<dds::Reader<msg::TaskConfigPubSubType>> task_in_;
  std::unique_ptr<dds::Reader<msg::PolicyModelPubSubType>> policy_in_;
  std::unique_ptr<dds::Reader<msg::PolicyCommandPubSubType>> command_in_;
  std::unique_ptr<dds::Writer<msg::InstructionPubSubType>> instruction_out_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::policy_server
