#pragma once
// Ingest: recorded demonstrations from rt/coteach/state/demo (lossless; the BEGIN marker carries
// the task configuration) -> demonstration CSV files and the dataset manifest (docs/formats.md),
// each written atomically, so a trainer watching the manifest never reads a half-written dataset.
//
// Threading: listener threads only copy into the readers' queues; run() does the rest.
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "demo_assembler.hpp"

namespace coteach::ingest {

struct IngestConfig {
  app::CommonConfig common;
  std::filesystem::path robot;        ///< robot description of the recorded robots (required)
  std::filesystem::path dataset_dir;  ///< CSVs, robot.yaml and manifest.yaml go here (required)
  std::vector<std::string> robot_ids; ///< robots to record; empty = all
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
  void store(AssembledDemo& demo);
  void publish_status(msg::ServiceState state);

  IngestConfig config_;
  RobotModel robot_;
  DemoAssembler assembler_;
  std::vector<io::ManifestDemo> entries_;          // manifest so far, relative file names
  std::map<std::string, std::uint64_t> counters_;
  std::string last_error_;

  dds::Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::DemoEventPubSubType>> demo_in_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::ingest
