#pragma once
// Trainer: collects the segments of each announced dataset (rt/coteach/dataset,
// rt/coteach/segmentation/model, rt/coteach/segmentation/segments, all durable), and once it holds
// the model and every demo's segments of a revision, trains DPMIRL and the instruction policy,
// stores the new version in the policy store (atomic, never overwritten) and, if it passes the
// publish gate (publish_gate.hpp: a rehearsal in a simulated world), publishes it on
// rt/coteach/policy/model (durable, so a policy server that starts later still gets it). A
// version held back is reported in the status (last_error) with the threshold it failed.
//
// Threading: listener threads only copy into the readers' queues; run() does the rest, training
// and the gate's rehearsal included (a stop request is honoured once a training in progress has
// finished, well under a second for the datasets of one site, and between two placements of a
// rehearsal).
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/policy_store.hpp"
#include "coteach/app/service_loop.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/SegmentsPubSubTypes.h"
#include "publish_gate.hpp"
#include "segment_collector.hpp"

namespace coteach::trainer {

struct TrainerConfig {
  app::CommonConfig common;
  std::vector<std::string> datasets;  ///< dataset names to train on; empty = every announced one
  std::filesystem::path params;       ///< training parameters file; empty = defaults
  std::filesystem::path model_store;  ///< where every version is kept (required)
  bool retrain = true;                ///< train again on every new revision of a dataset
  bool republish_newest = true;       ///< publish the newest stored version at start
  int status_period_ms = 1000;        ///< [ms]
  PublishGateConfig publish_gate;     ///< a version is published only if its rehearsal passes
};

TrainerConfig load_trainer_config(const app::LaunchOptions& options);

class TrainerNode : public app::Application {
 public:
  explicit TrainerNode(TrainerConfig config);
  ~TrainerNode() override;
  void run() override;

 private:
  struct Dataset {
    SegmentCollector collector;
    std::uint64_t trained_revision = 0;
    std::string trained_model_hash;
  };

  void on_stop() override { loop_->wake(); }
  void step();  // one pass of the loop: take what arrived, train what is complete
  void train_and_publish(const std::string& name, Dataset& d);
  void publish(const app::StoreEntry& entry, const std::string& robot_name,
               const std::string& text);
  /// Rehearses a stored version (publish gate) and publishes it if it passes; logs the figures
  /// either way. Returns whether it was published; held_back_ says why not. Throws GateStopped.
  bool gate_and_publish(const app::StoreEntry& entry, const InstructionPolicy& policy,
                        const RobotModel* robot, const std::string& text);
  /// republish_newest with the gate on: the newest stored version that passes, once the robot
  /// it was trained for is known (the gate's world robot, or a dataset announcing it).
  void republish_stored();

  TrainerConfig config_;
  PolicyParams params_;
  std::map<std::string, Dataset> datasets_;
  std::uint64_t published_version_ = 0;
  PublishGate gate_;
  std::map<std::uint64_t, std::pair<bool, std::string>> verdicts_;  // version -> passed, why not
  std::map<std::string, RobotModel> robots_;  // announced robots by robot hash
  std::vector<app::StoreEntry> republish_candidates_;  // newest first
  bool republish_retry_ = false;  // something changed that republish_stored() waits for
  bool republish_waiting_logged_ = false;
  bool gate_stopped_ = false;  // a rehearsal saw the stop request: leave the loop
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::DatasetAnnouncementPubSubType>> dataset_in_;
  std::unique_ptr<dds::Reader<msg::SegmentationModelPubSubType>> segmentation_in_;
  std::unique_ptr<dds::Reader<msg::DemoSegmentsPubSubType>> segments_in_;
  std::unique_ptr<dds::Writer<msg::PolicyModelPubSubType>> policy_out_;
  std::unique_ptr<app::ServiceLoop> loop_;  // the wake-up, heartbeat, counters, last error
};

}  // namespace coteach::trainer
