#pragma once
// Trainer: trains an instruction policy from a dataset manifest, stores every new version in the
// model store (atomic, never overwritten) and publishes it on rt/coteach/policy/model (durable,
// so a policy server that starts later still gets it). Retrains when the manifest changes.
//
// Threading: one thread (run()); training runs on it, so a stop request is honoured once the
// training in progress has finished (seconds for the datasets of one site).
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "coteach/app/application.hpp"
#include "coteach/app/model_store.hpp"
#include "coteach/app/status.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/PolicyModelPubSubTypes.h"

namespace coteach::trainer {

struct TrainerConfig {
  app::CommonConfig common;
  std::filesystem::path manifest;     ///< dataset to train on (required)
  std::filesystem::path params;       ///< training parameters file; empty = defaults
  std::filesystem::path model_store;  ///< where every version is kept (required)
  bool train_on_start = true;
  bool republish_newest = true;       ///< publish the newest stored version at start
  int watch_period_ms = 2000;         ///< [ms] manifest change polling; 0 = never retrain
  int status_period_ms = 1000;        ///< [ms]
};

TrainerConfig load_trainer_config(const app::LaunchOptions& options);

/// A trained policy as the text of a policy file.
struct TrainedText {
  std::string robot_name;
  std::string text;
  std::string content_hash;
  TrainingSummary summary;
};

/// Loads the dataset and trains (the same code as `coteach train`). Throws io::InputError for
/// bad input files.
TrainedText train_from_manifest(const std::filesystem::path& manifest, const PolicyParams& params);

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
  void train_and_publish();
  void publish(const app::StoreEntry& entry, const std::string& robot_name,
               const std::string& text);
  void publish_status(msg::ServiceState state);

  TrainerConfig config_;
  PolicyParams params_;
  std::optional<std::filesystem::file_time_type> manifest_time_;
  std::uint64_t published_version_ = 0;
  std::map<std::string, std::uint64_t> counters_;
  std::string last_error_;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::PolicyModelPubSubType>> model_out_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::trainer
