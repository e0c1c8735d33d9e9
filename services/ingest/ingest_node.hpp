#pragma once
// Ingest: owns one dataset directory (demonstration CSVs, robot.yaml, manifest.yaml; docs/
// formats.md) and serves it over DDS: it announces the dataset (rt/coteach/dataset, durable) and
// publishes its demonstrations on the lossless rt/coteach/dataset/demo stream, again whenever a
// consumer asks (rt/coteach/dataset/request). It also records: complete recordings that robots
// publish on rt/coteach/state/demo are written to the dataset (atomically: CSV first, then the
// manifest) before they are announced, so nothing recorded is lost. Everything announced and
// published is journaled (journal.hpp).
//
// Threading: listener threads only copy into the readers' queues; run() does the rest.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/demo_stream.hpp"
#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "journal.hpp"

namespace coteach::ingest {

struct IngestConfig {
  app::CommonConfig common;
  std::filesystem::path dataset_dir;  ///< CSVs, robot.yaml and manifest.yaml (required)
  std::string dataset;                ///< name on the wire; default: dataset_dir's last component
  std::filesystem::path robot;        ///< robot description; required for a new dataset
  bool record = true;                 ///< store robots' recordings into the dataset
  std::vector<std::string> robot_ids; ///< robots to record; empty = all
  std::filesystem::path journal;      ///< default: <dataset_dir>/journal.jsonl
  int watch_period_ms = 1000;         ///< [ms] re-read a manifest changed on disk; 0 = never
  double publish_rate = 0.0;          ///< [samples/s] cap while serving demos; 0 = no cap
  int status_period_ms = 1000;        ///< [ms]
};

IngestConfig load_ingest_config(const app::LaunchOptions& options);

class IngestNode : public app::Application {
 public:
  explicit IngestNode(IngestConfig config);
  ~IngestNode() override;
  void run() override;

 private:
  void on_stop() override { wakeup_.notify(); }
  /// Reads the dataset from disk; a changed demo list starts a new revision (journaled).
  void load_dataset();
  void announce();
  void queue_all(const std::string& reason);
  void store(app::AssembledDemo& demo);
  /// Publishes queued demos (bounded by publish_rate and a time slice); returns when done or
  /// the slice is used up.
  void serve_some();
  void publish_status(msg::ServiceState state);

  IngestConfig config_;
  std::optional<RobotModel> robot_;
  std::unique_ptr<app::DemoAssembler> assembler_;
  std::optional<io::Dataset> data_;
  std::vector<JournalDemo> listed_;                 // current revision's demos
  std::vector<io::ManifestDemo> entries_;           // manifest entries, relative file names
  std::optional<std::filesystem::file_time_type> manifest_time_;
  std::uint64_t revision_ = 0;
  Journal journal_;

  struct Job {
    std::size_t demo = 0;     // index into data_->demos
    std::string reason;       // "announce" or "request <requester> #n"
  };
  std::vector<Job> queue_;
  std::vector<msg::DemoEvent> in_flight_;  // events of queue_.front() still to write
  std::size_t in_flight_next_ = 0;
  double rate_credit_ = 0.0;
  dds::Clock::time_point rate_time_{};

  std::map<std::string, std::uint64_t> counters_;
  std::string last_error_;

  dds::Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::DemoEventPubSubType>> recording_in_;
  std::unique_ptr<dds::Reader<msg::DatasetRequestPubSubType>> request_in_;
  std::unique_ptr<dds::Writer<msg::DatasetAnnouncementPubSubType>> dataset_out_;
  std::unique_ptr<dds::Writer<msg::DemoEventPubSubType>> demo_out_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::ingest
