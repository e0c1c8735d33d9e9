#pragma once
// Trainer: collects the segments of each announced dataset (rt/coteach/dataset,
// rt/coteach/segmentation/model, rt/coteach/segmentation/segments, all durable), and once it holds
// the model and every demo's segments of a revision, trains DPMIRL and the instruction policy,
// stores the new version in the model store (atomic, never overwritten) and, if it passes the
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
#include "coteach/app/model_store.hpp"
#include "coteach/app/status.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/SegmentsPubSubTypes.h"
#include "publish_gate.hpp"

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

/// A trained policy as the text of a policy file.
struct TrainedText {
  InstructionPolicy policy;  ///< what text holds, for the publish gate
  RobotModel robot;          ///< the announced robot it was trained for
  std::string robot_name;
  std::string text;
  std::string content_hash;
  TrainingSummary summary;
};

/// What the trainer holds of one dataset; pure bookkeeping on the messages (no DDS).
class SegmentCollector {
 public:
  /// Each keeps the newest message (by revision) and returns true if it changed what is held.
  bool announce(const msg::DatasetAnnouncement& a);
  bool add(const msg::SegmentationModel& m);
  bool add(const msg::DemoSegments& s);
  /// Model and every announced demo's segments of the current revision, all from that model.
  bool complete() const;
  std::uint64_t revision() const { return announcement_ ? announcement_->revision() : 0; }
  std::string model_hash() const { return model_ ? model_->model_hash() : std::string(); }
  std::size_t segments_held() const { return segments_.size(); }
  /// Trains from what is held (complete() must be true). Throws std::invalid_argument for data
  /// that does not fit the announced robot.
  TrainedText train(const PolicyParams& params) const;

 private:
  std::optional<msg::DatasetAnnouncement> announcement_;
  std::optional<msg::SegmentationModel> model_;
  std::map<std::string, msg::DemoSegments> segments_;  // per demo id
};

/// Stores text as a new version unless the newest stored version has the same content (training
/// is deterministic: unchanged data must not produce a new version). Returns the entry that
/// holds this content and whether it was written now.
std::pair<app::StoreEntry, bool> store_if_new(const std::filesystem::path& store,
                                              const std::string& text);

/// sha256 of a policy text up to its content_hash line.
std::string text_content_hash(const std::string& text);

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

  void on_stop() override { wakeup_.notify(); }
  bool wanted(const std::string& dataset) const;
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
  void publish_status(msg::ServiceState state);

  TrainerConfig config_;
  PolicyParams params_;
  std::map<std::string, Dataset> datasets_;
  std::uint64_t published_version_ = 0;
  std::map<std::string, std::uint64_t> counters_;
  std::string last_error_;
  PublishGate gate_;
  std::map<std::uint64_t, std::pair<bool, std::string>> verdicts_;  // version -> passed, why not
  std::map<std::string, RobotModel> robots_;  // announced robots by robot hash
  std::vector<app::StoreEntry> republish_candidates_;  // newest first
  bool republish_retry_ = false;  // something changed that republish_stored() waits for
  bool republish_waiting_logged_ = false;

  dds::Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::DatasetAnnouncementPubSubType>> dataset_in_;
  std::unique_ptr<dds::Reader<msg::SegmentationModelPubSubType>> model_in_;
  std::unique_ptr<dds::Reader<msg::DemoSegmentsPubSubType>> segments_in_;
  std::unique_ptr<dds::Writer<msg::PolicyModelPubSubType>> model_out_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::trainer
