#include "segmenter_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "coteach/wire/training.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::segmenter {

using namespace std::chrono_literals;

// ---------------------------------------------------------------------------------------------
// SegmenterNode

SegmenterNode::SegmenterNode(SegmenterConfig config) : config_(std::move(config)) {
  if (!config_.params.empty()) params_ = io::load_policy_params(config_.params);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name,
                                                  dds::Role::kSegmenter);
  auto& p = *participant_;
  dataset_in_ = std::make_unique<dds::Reader<msg::DatasetAnnouncementPubSubType>>(
      p, dds::topics::kDataset, 1024);
  demo_in_ = std::make_unique<dds::Reader<msg::DemoEventPubSubType>>(
      p, dds::topics::kDatasetDemo, 400000);
  request_out_ = std::make_unique<dds::Writer<msg::DatasetRequestPubSubType>>(
      p, dds::topics::kDatasetRequest);
  segmentation_out_ = std::make_unique<dds::Writer<msg::SegmentationModelPubSubType>>(
      p, dds::topics::kSegmentationModel);
  segments_out_ = std::make_unique<dds::Writer<msg::DemoSegmentsPubSubType>>(
      p, dds::topics::kSegments);
  app::ServiceLoopOptions loop;
  loop.status_period = std::chrono::milliseconds(config_.status_period_ms);
  loop_ = std::make_unique<app::ServiceLoop>(p, config_.common.name, loop);
  dataset_in_->set_notify(loop_->notifier());
  demo_in_->set_notify(loop_->notifier());
}

SegmenterNode::~SegmenterNode() {
  dataset_in_.reset();
  demo_in_.reset();
  request_out_.reset();
  segmentation_out_.reset();
  segments_out_.reset();
  loop_.reset();
  participant_.reset();
}

void SegmenterNode::on_announcement(const msg::DatasetAnnouncement& a) {
  if (!app::selects(config_.datasets, a.dataset())) return;
  Dataset& d = datasets_[a.dataset()];
  try {
    if (!d.collector.announce(a)) return;
  } catch (const std::exception& e) {
    ++loop_->counter("announcements_rejected");
    loop_->error(e.what());
    return;
  }
  d.assembler = std::make_unique<wire::DemoAssembler>(d.collector.robot());
  d.last_activity = dds::Clock::now();
  spdlog::info("dataset '{}' revision {}: {} demos announced", a.dataset(), a.revision(),
               a.demos().size());
}

void SegmenterNode::on_event(const msg::DemoEvent& e) {
  const auto it = datasets_.find(e.dataset());
  if (it == datasets_.end() || !it->second.assembler) return;  // not (yet) announced
  Dataset& d = it->second;
  d.last_activity = dds::Clock::now();
  if (e.kind() == msg::DEMO_SAMPLE) ++loop_->counter("samples_received");
  for (wire::AssembledDemo& a : d.assembler->feed(e)) {
    const std::string id = a.demo_id;
    std::string why;
    if (d.collector.add(std::move(a), e.dataset_revision(), &why)) {
      ++loop_->counter("demos_received");
    } else {
      ++loop_->counter("demos_ignored");
      spdlog::warn("dataset '{}' demo '{}' ignored: {}", e.dataset(), id, why);
    }
  }
}

void SegmenterNode::segment_and_publish(const std::string& name, Dataset& d) {
  const msg::DatasetAnnouncement& a = d.collector.announcement();
  const RobotModel& robot = d.collector.robot();
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<Demonstration> demos = d.collector.take_demos();
    const SegmentationModel model = fit_segmentation(robot, demos, params_.segmentation);
    spdlog::info("dataset '{}': segmentation class fit {}", name,
                 describe_class_fit(model, params_.segmentation.class_fit));
    for (std::size_t j = 0; j < model.dof(); ++j) {
      if (!model.joints[j].em_converged) {
        spdlog::warn("dataset '{}': EM on joint '{}' stopped unconverged after {} iterations; "
                     "its last iterate is used (docs/algorithms.md §1)",
                     name, robot.joints[j].name, model.joints[j].em_iterations);
      }
    }
    ++revision_;
    const msg::SegmentationModel wire =
        wire::model_message(model, robot, name, a.revision(), revision_);
    std::size_t count = 0;
    // Segments first, model last: a trainer that has the model of a revision then finds every
    // demo's segments already on their way.
    for (std::size_t i = 0; i < demos.size(); ++i) {
      const SegmentedDemo s = segment_for_training(model, demos[i], i);
      count += s.segments.size();
      if (!segments_out_->write_reliably(wire::segments_message(s, robot.dof(), name, a.revision(),
                                                               revision_, wire.model_hash(), i),
                                         5s)) {
        throw std::runtime_error("segments of " + demos[i].name + " not accepted by DDS");
      }
    }
    if (!segmentation_out_->write_reliably(wire, 5s)) {
      throw std::runtime_error("segmentation model not accepted by DDS");
    }
    d.done_revision = a.revision();
    loop_->counter("revisions") = revision_;
    loop_->counter("segments") = count;
    ++loop_->counter("datasets_segmented");
    loop_->clear_error();
    spdlog::info("dataset '{}' revision {}: {} demos, {} segments in {:.0f} ms (model {})", name,
                 a.revision(), demos.size(), count,
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count(),
                 wire.model_hash().substr(0, 12));
  } catch (const std::exception& e) {
    ++loop_->counter("failures");
    d.done_revision = a.revision();  // the same data would fail again; wait for a new revision
    loop_->error("dataset '" + name + "' revision " + std::to_string(a.revision()) +
                 ": segmentation failed: " + e.what());
  }
}

void SegmenterNode::request_missing(const std::string& name, Dataset& d) {
  msg::DatasetRequest r;
  r.dataset(name);
  r.revision(d.collector.announcement().revision());
  r.requester(config_.common.name);
  const auto missing = d.collector.missing();
  // Everything missing: ask for all (the usual case after a restart).
  if (missing.size() < d.collector.announcement().demos().size()) r.demo_ids(missing);
  r.request_number(++requests_);
  request_out_->write(r);
  ++loop_->counter("requests_sent");
  d.last_activity = dds::Clock::now();
  spdlog::info("dataset '{}' revision {}: asked for {} missing demos (request {})", name,
               r.revision(), missing.size(), requests_);
}

void SegmenterNode::step(dds::Clock::time_point now) {
  while (auto a = dataset_in_->try_take()) on_announcement(*a);
  // Bounded batch, so announcements and stop requests are seen during a long stream.
  for (int i = 0; i < 20000; ++i) {
    auto e = demo_in_->try_take();
    if (!e) break;
    on_event(*e);
  }
  const auto request_period = std::chrono::milliseconds(config_.request_period_ms);
  for (auto& [name, d] : datasets_) {
    if (!d.collector.has_announcement() ||
        d.done_revision == d.collector.announcement().revision()) {
      continue;
    }
    if (d.collector.complete()) {
      segment_and_publish(name, d);
    } else if (now - d.last_activity >= request_period) {
      request_missing(name, d);
    }
  }
  std::uint64_t& dropped = loop_->counter("queue_dropped");
  if (demo_in_->counters().dropped > 0 && dropped == 0) {
    loop_->error("demo queue overflowed: samples lost (they are asked for again)");
  }
  dropped = demo_in_->counters().dropped;
}

void SegmenterNode::run() {
  loop_->run([this] { return stop_requested(); }, 50ms, [this](auto now) { step(now); });
  segments_out_->wait_for_acknowledgments(500ms);
  segmentation_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::segmenter
