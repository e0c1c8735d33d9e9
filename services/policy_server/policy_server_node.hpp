#pragma once
// Policy server: live robot state + task configuration + policy model in, one instruction per
// live sample out. A thin adapter: what it decides per robot is Sessions (sessions.hpp, around
// coteach::Instructor, the same code as `coteach instruct`), which version it serves is
// PolicySwitch (policy_switch.hpp), offered versions are parsed by PolicyValidator
// (policy_validator.hpp); the loop, heartbeat and stop are app::ServiceLoop.
//
// Threading, and which thread touches what:
// - DDS listener threads copy samples into the readers' bounded queues and wake the loop. The
//   live-state reader's listener (on_live_state) also answers live states itself, with
//   node_mutex_ held (try_lock), when the run thread is idle and no command, policy or start-up
//   store check waits (one thread wake-up less per sample); otherwise it wakes the loop.
// - The run thread (run(), the ServiceLoop's tick) takes policies, installs validated versions,
//   applies commands, checks the policy store and answers what the listener left, all with
//   node_mutex_ held. Only it touches loop_'s counters, last error and version: the tick copies
//   them from the node (counters_, sessions_) under node_mutex_, and the loop publishes them
//   after the tick. Errors found on a listener thread wait in sessions_ until the next tick (the
//   listener wakes the loop, so they are reported at once).
// - The validator's thread (inside validator_) parses offered versions; it reads only the robot
//   of policies_ (PolicySwitch::validate is const) and wakes the loop when one is ready.
// - node_mutex_ guards policies_, sessions_, counters_, the taken counts, the store check and
//   serving_ (config_, robot_ and pattern_ are read-only after construction). Commands wait
//   until no validation is in flight, so they apply to the versions offered before them.
// - Any thread: loop_->wake() and the readers' counters. app::ServiceLoop offers no way to set
//   its last error from another thread or without logging it, hence the hand-over through
//   Sessions::take_errors() in the tick.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/service_loop.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "instruction_wire.hpp"
#include "policy_switch.hpp"
#include "policy_validator.hpp"
#include "sessions.hpp"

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

class PolicyServerNode : public app::Application {
 public:
  explicit PolicyServerNode(PolicyServerConfig config);
  ~PolicyServerNode() override = default;  // members in order: readers before what they call

  void run() override;

 private:
  void on_stop() override { loop_->wake(); }
  void on_live_state();        // the state reader's notify (DDS thread)
  void tick();                 // run thread: everything, then the loop's status inputs
  void serve_live_locked();    // tasks, deadlines, states (either thread, node_mutex_ held)
  bool control_pending() const;  // a command or policy is queued and not yet taken
  void install_validated();
  void handle_command(const msg::PolicyCommand& c);
  void check_store();
  void handle_state(const msg::RobotState& s);
  void report_errors();        // run thread: sessions_' errors become the loop's last error

  PolicyServerConfig config_;
  RobotModel robot_;
  const ControlPattern* pattern_ = nullptr;
  PolicySwitch policies_;
  Sessions sessions_;
  app::Counters counters_;  // the node's own; sessions_ holds the per-robot ones
  std::uint64_t commands_taken_ = 0;
  std::uint64_t policies_taken_ = 0;
  bool store_checked_ = false;
  bool serving_ = false;  // run() is in its loop: live states may be answered on DDS threads

  // Guards every member above and the handlers; before the DDS entities so that it outlives
  // their callbacks.
  std::mutex node_mutex_;

  // DDS entities: participant first, so that it is destroyed last.
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<app::ServiceLoop> loop_;  // the wake-up, heartbeat, last error, stop
  std::unique_ptr<PolicyValidator> validator_;  // wakes loop_: destroyed before it
  std::unique_ptr<dds::Reader<msg::TaskConfigPubSubType>> task_in_;
  std::unique_ptr<dds::Reader<msg::PolicyModelPubSubType>> policy_in_;
  std::unique_ptr<dds::Reader<msg::PolicyCommandPubSubType>> command_in_;
  std::unique_ptr<dds::Writer<msg::InstructionPubSubType>> instruction_out_;
  // Last, so destroyed first: its listener (on_live_state) uses the endpoints above.
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> state_in_;
};

}  // namespace coteach::policy_server
