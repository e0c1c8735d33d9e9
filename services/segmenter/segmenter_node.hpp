#pragma once
// Segmenter: fits the action-primitive segmentation on a dataset manifest and publishes the
// model and every demonstration's segments (durable, so a late viewer gets them all). Refits when
// the manifest changes.
//
// Threading: one thread (run()); it has no readers.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/segmentation.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/SegmentsPubSubTypes.h"

namespace coteach::segmenter {

struct SegmenterConfig {
  app::CommonConfig common;
  std::filesystem::path manifest;  ///< dataset (required)
  std::filesystem::path params;    ///< training parameters file (its segmentation part is used)
  int watch_period_ms = 2000;      ///< [ms] manifest change polling; 0 = never refit
  int status_period_ms = 1000;     ///< [ms]
};

SegmenterConfig load_segmenter_config(const app::LaunchOptions& options);

/// Wire form of a fitted model.
msg::SegmentationModel model_message(const SegmentationModel& model, const RobotModel& robot,
                                     const std::string& dataset, std::uint64_t revision);
/// Wire form of one demo's segments.
msg::DemoSegments segments_message(const std::vector<Segment>& segments, std::size_t dof,
                                   const std::string& dataset, const std::string& demo_id,
                                   std::uint64_t revision);

class SegmenterNode : public app::Application {
 public:
  explicit SegmenterNode(SegmenterConfig config);
  ~SegmenterNode() override;
  void run() override;

 private:
  void segment_and_publish();

  SegmenterConfig config_;
  PolicyParams params_;
  std::optional<std::filesystem::file_time_type> manifest_time_;
  std::uint64_t revision_ = 0;
  std::map<std::string, std::uint64_t> counters_;
  std::string last_error_;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::SegmentationModelPubSubType>> model_out_;
  std::unique_ptr<dds::Writer<msg::DemoSegmentsPubSubType>> segments_out_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::segmenter
