#pragma once
// Segmenter: consumes the demonstrations of each announced dataset (rt/coteach/dataset +
// rt/coteach/dataset/demo), and once it holds every demonstration of a revision, fits the
// action-primitive segmentation and publishes the model and every demonstration's segments
// (durable, so a trainer that starts later gets them all). What it lacks it asks ingest for
// (rt/coteach/dataset/request), so a restarted segmenter is served again.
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
#include "dataset_collector.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/SegmentsPubSubTypes.h"

namespace coteach::segmenter {

struct SegmenterConfig {
  app::CommonConfig common;
  std::vector<std::string> datasets;  ///< dataset names to segment; empty = every announced one
  std::filesystem::path params;       ///< training parameters file (its segmentation part)
  int request_period_ms = 1000;       ///< [ms] ask again for what is missing after this silence
  int status_period_ms = 1000;        ///< [ms]
};

SegmenterConfig load_segmenter_config(const app::LaunchOptions& options);

class SegmenterNode : public app::Application {
 public:
  explicit SegmenterNode(SegmenterConfig config);
  ~SegmenterNode() override;
  void run() override;

 private:
  struct Dataset {
    DatasetCollector collector;
    std::unique_ptr<wire::DemoAssembler> assembler;
    std::uint64_t done_revision = 0;  ///< published for this revision
    dds::Clock::time_point last_activity{};
  };

  void on_stop() override { loop_->wake(); }
  void step(dds::Clock::time_point now);
  void on_announcement(const msg::DatasetAnnouncement& a);
  void on_event(const msg::DemoEvent& e);
  void segment_and_publish(const std::string& name, Dataset& d);
  void request_missing(const std::string& name, Dataset& d);

  SegmenterConfig config_;
  PolicyParams params_;
  std::map<std::string, Dataset> datasets_;
  std::uint64_t revision_ = 0;
  std::uint64_t requests_ = 0;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::DatasetAnnouncementPubSubType>> dataset_in_;
  std::unique_ptr<dds::Reader<msg::DemoEventPubSubType>> demo_in_;
  std::unique_ptr<dds::Writer<msg::DatasetRequestPubSubType>> request_out_;
  std::unique_ptr<dds::Writer<msg::SegmentationModelPubSubType>> segmentation_out_;
  std::unique_ptr<dds::Writer<msg::DemoSegmentsPubSubType>> segments_out_;
  std::unique_ptr<app::ServiceLoop> loop_;  // the wake-up, heartbeat, counters, last error
};

}  // namespace coteach::segmenter
