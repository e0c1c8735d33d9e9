#pragma once
// Ingest: owns one dataset directory (demonstration CSVs, robot.yaml, manifest.yaml; docs/
// formats.md) and serves it over DDS: it announces the dataset (rt/coteach/dataset, durable) and
// publishes its demonstrations on the lossless rt/coteach/dataset/demo stream, again whenever a
// consumer asks (rt/coteach/dataset/request). It also records: complete recordings that robots
// publish on rt/coteach/state/demo are written to the dataset (atomically: CSV first, then the
// manifest) before they are announced, so nothing recorded is lost. Everything announced and
// published is journaled (journal.hpp).
//
// A thin adapter: what to store, announce and publish is DatasetKeeper's (dataset_keeper.hpp);
// the node turns its decisions into messages, paces the demo stream, and runs on
// app::ServiceLoop.
//
// Threading: listener threads only copy into the readers' queues; run() does the rest.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/app/service_loop.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "dataset_keeper.hpp"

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
  ~IngestNode() override = default;  // members in order: readers before what they call
  void run() override;

 private:
  void on_stop() override { loop_->wake(); }
  void step(dds::Clock::time_point now);
  void take_recordings();
  void take_requests();
  void announce();
  /// Publishes queued demos (bounded by publish_rate and a time slice); returns when done or
  /// the slice is used up.
  void serve_some();
  std::chrono::milliseconds serve_again_{0};  // how soon serve_some() wants the next tick

  IngestConfig config_;
  DatasetKeeper keeper_;
  std::unique_ptr<wire::DemoAssembler> assembler_;

  dds::Clock::time_point started_{};  // run() began: the stream's wait for a first reader
  std::optional<dds::Clock::time_point> first_match_;  // a demo reader first matched
  dds::Clock::time_point next_watch_{};                // the manifest is looked at again then
  std::vector<msg::DemoEvent> in_flight_;  // events of the front job still to write
  std::uint64_t in_flight_job_ = 0;        // that job's serial (0: none)
  std::size_t in_flight_next_ = 0;
  double rate_credit_ = 0.0;
  dds::Clock::time_point rate_time_{};

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<app::ServiceLoop> loop_;  // the wake-up, heartbeat, counters, last error
  std::unique_ptr<dds::Reader<msg::DemoEventPubSubType>> recording_in_;
  std::unique_ptr<dds::Reader<msg::DatasetRequestPubSubType>> request_in_;
  std::unique_ptr<dds::Writer<msg::DatasetAnnouncementPubSubType>> dataset_out_;
  std::unique_ptr<dds::Writer<msg::DemoEventPubSubType>> demo_out_;
};

}  // namespace coteach::ingest
