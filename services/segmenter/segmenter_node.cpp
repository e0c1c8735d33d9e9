#include "segmenter_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "coteach/dds/qos.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/params_yaml.hpp"

namespace coteach::segmenter {
namespace {

using namespace std::chrono_literals;

}  // namespace

SegmenterConfig load_segmenter_config(const app::LaunchOptions& options) {
  SegmenterConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "segmenter");
  m.required_path("manifest", c.manifest, "dataset manifest");
  m.optional_path("params", c.params);
  m.optional("watch_period_ms", c.watch_period_ms);
  if (c.watch_period_ms < 0) m.fail("watch_period_ms", "must be >= 0");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.finish();
  return c;
}

msg::SegmentationModel model_message(const SegmentationModel& model, const RobotModel& robot,
                                     const std::string& dataset, std::uint64_t revision) {
  msg::SegmentationModel m;
  m.dataset(dataset);
  m.revision(revision);
  m.robot_name(robot.name);
  m.eta(model.params.eta);
  m.min_duration(model.params.min_duration);
  m.min_motion_fraction(model.params.min_motion_fraction);
  std::vector<msg::JointClasses> joints(model.dof());
  for (std::size_t j = 0; j < model.dof(); ++j) {
    joints[j].joint(j < robot.dof() ? robot.joints[j].name : std::to_string(j));
    for (std::size_t k = 0; k < 3; ++k) {
      joints[j].mean()[k] = model.joints[j].classes[k].mean;
      joints[j].variance()[k] = model.joints[j].classes[k].variance;
      joints[j].weight()[k] = model.joints[j].classes[k].weight;
      joints[j].synthetic()[k] = model.joints[j].synthetic[k];
    }
  }
  m.joints(std::move(joints));
  return m;
}

msg::DemoSegments segments_message(const std::vector<Segment>& segments, std::size_t dof,
                                   const std::string& dataset, const std::string& demo_id,
                                   std::uint64_t revision) {
  msg::DemoSegments m;
  m.dataset(dataset);
  m.demo_id(demo_id);
  m.revision(revision);
  std::vector<msg::Segment> out;
  for (const Segment& s : segments) {
    msg::Segment w;
    w.begin(static_cast<std::uint32_t>(s.begin));
    w.end(static_cast<std::uint32_t>(s.end));
    w.start_time(s.start_time);
    w.end_time(s.end_time);
    w.primitive(primitive_to_string(s.primitive, dof));
    w.start_pose().x(s.start_pose[0]);
    w.start_pose().y(s.start_pose[1]);
    w.start_pose().z(s.start_pose[2]);
    w.start_pose().pitch(s.start_pose[3]);
    out.push_back(std::move(w));
  }
  m.segments(std::move(out));
  return m;
}

SegmenterNode::SegmenterNode(SegmenterConfig config) : config_(std::move(config)) {
  if (!config_.params.empty()) params_ = io::load_policy_params(config_.params);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  model_out_ = std::make_unique<dds::Writer<msg::SegmentationModelPubSubType>>(
      *participant_, dds::topics::kSegmentationModel, dds::qos::latest_writer());
  segments_out_ = std::make_unique<dds::Writer<msg::DemoSegmentsPubSubType>>(
      // KEEP_LAST 1 per instance, and one instance per demo: late joiners get every demo.
      *participant_, dds::topics::kSegments, dds::qos::latest_writer());
  status_ = std::make_unique<app::StatusReporter>(*participant_, config_.common.name);
}

SegmenterNode::~SegmenterNode() {
  model_out_.reset();
  segments_out_.reset();
  status_.reset();
  participant_.reset();
}

void SegmenterNode::segment_and_publish() {
  manifest_time_ = io::last_modified(config_.manifest);
  try {
    const io::Dataset ds = io::load_dataset(config_.manifest);
    const SegmentationModel model = fit_segmentation(ds.robot, ds.demos, params_.segmentation);
    const std::string dataset = config_.manifest.string();
    ++revision_;
    if (!model_out_->write_reliably(model_message(model, ds.robot, dataset, revision_), 5s)) {
      throw std::runtime_error("segmentation model not accepted by DDS");
    }
    std::size_t count = 0;
    for (std::size_t d = 0; d < ds.demos.size(); ++d) {
      const auto segments = segment_demo(model, ds.demos[d], d);
      count += segments.size();
      if (!segments_out_->write_reliably(
              segments_message(segments, ds.robot.dof(), dataset, ds.demos[d].name, revision_),
              5s)) {
        throw std::runtime_error("segments of " + ds.demos[d].name + " not accepted by DDS");
      }
    }
    counters_["revisions"] = revision_;
    counters_["segments"] = count;
    last_error_.clear();
    spdlog::info("revision {}: {} demos, {} segments", revision_, ds.demos.size(), count);
  } catch (const std::exception& e) {
    ++counters_["failures"];
    last_error_ = std::string("segmentation failed: ") + e.what();
    spdlog::error("{}", last_error_);
  }
}

void SegmenterNode::run() {
  status_->publish(msg::SERVICE_STARTING, 0, counters_, last_error_);
  segment_and_publish();
  const auto status_period = std::chrono::milliseconds(config_.status_period_ms);
  const auto watch_period = std::chrono::milliseconds(config_.watch_period_ms);
  const auto tick = watch_period.count() > 0 ? std::min(status_period, watch_period)
                                             : status_period;
  while (!stop_requested()) {
    status_->publish(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED, 0,
                     counters_, last_error_);
    if (wait_for_stop(tick)) break;
    if (watch_period.count() > 0) {
      const auto t = io::last_modified(config_.manifest);
      if (t && t != manifest_time_) {
        spdlog::info("manifest changed, segmenting again");
        segment_and_publish();
      }
    }
  }
  status_->publish(msg::SERVICE_STOPPING, 0, counters_, last_error_);
  status_->flush(200ms);
  segments_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::segmenter
