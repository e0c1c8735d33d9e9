#include "segmenter_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "coteach/app/wire.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::segmenter {
namespace {

using namespace std::chrono_literals;

// Durable writers keep one sample per instance: one instance per dataset (model) and per demo
// (segments).
constexpr int kMaxDatasets = 256;
constexpr int kMaxDemoInstances = 8192;

}  // namespace

SegmenterConfig load_segmenter_config(const app::LaunchOptions& options) {
  SegmenterConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "segmenter");
  m.optional("datasets", c.datasets);
  m.optional_path("params", c.params);
  m.optional("request_period_ms", c.request_period_ms);
  if (c.request_period_ms < 50) m.fail("request_period_ms", "must be >= 50");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.finish();
  return c;
}

// ---------------------------------------------------------------------------------------------
// DatasetCollector

bool DatasetCollector::announce(const msg::DatasetAnnouncement& a) {
  if (announcement_ && a.revision() <= announcement_->revision()) return false;
  RobotModel robot = io::parse_robot(a.robot_description(), "dataset '" + a.dataset() + "' robot");
  if (io::robot_hash(robot) != a.robot_hash()) {
    throw std::invalid_argument("dataset '" + a.dataset() +
                                "': robot description does not match its robot_hash");
  }
  robot_ = std::move(robot);
  announcement_ = a;
  demos_.clear();
  return true;
}

bool DatasetCollector::add(app::AssembledDemo demo, std::uint64_t revision, std::string* why) {
  auto fail = [&](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (!announcement_) return fail("no announcement of the dataset yet");
  if (revision != announcement_->revision()) {
    return fail("revision " + std::to_string(revision) + ", current " +
                std::to_string(announcement_->revision()));
  }
  const auto& list = announcement_->demos();
  const auto it = std::find_if(list.begin(), list.end(),
                               [&](const msg::DatasetDemo& d) { return d.demo_id() == demo.demo_id; });
  if (it == list.end()) return fail("not in the dataset's announcement");
  if (!demo.complete) return fail(demo.problem);
  if (demo.demo.size() != it->sample_count()) {
    return fail("announced " + std::to_string(it->sample_count()) + " samples, received " +
                std::to_string(demo.demo.size()));
  }
  demos_[demo.demo_id] = std::move(demo.demo);
  return true;
}

std::vector<std::string> DatasetCollector::missing() const {
  std::vector<std::string> out;
  if (!announcement_) return out;
  for (const auto& d : announcement_->demos()) {
    if (!demos_.count(d.demo_id())) out.push_back(d.demo_id());
  }
  return out;
}

std::vector<Demonstration> DatasetCollector::take_demos() {
  std::vector<Demonstration> out;
  for (const auto& d : announcement_->demos()) {
    Demonstration demo = std::move(demos_.at(d.demo_id()));
    demo.name = d.demo_id();
    out.push_back(std::move(demo));
  }
  demos_.clear();
  return out;
}

// ---------------------------------------------------------------------------------------------
// SegmenterNode

SegmenterNode::SegmenterNode(SegmenterConfig config) : config_(std::move(config)) {
  if (!config_.params.empty()) params_ = io::load_policy_params(config_.params);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  auto& p = *participant_;
  dataset_in_ = std::make_unique<dds::Reader<msg::DatasetAnnouncementPubSubType>>(
      p, dds::topics::kDataset, dds::qos::latest_reader(kMaxDatasets), 1024);
  demo_in_ = std::make_unique<dds::Reader<msg::DemoEventPubSubType>>(
      p, dds::topics::kDatasetDemo, dds::qos::lossless_reader(), 400000);
  request_out_ = std::make_unique<dds::Writer<msg::DatasetRequestPubSubType>>(
      p, dds::topics::kDatasetRequest, dds::qos::event_writer(16));
  model_out_ = std::make_unique<dds::Writer<msg::SegmentationModelPubSubType>>(
      p, dds::topics::kSegmentationModel, dds::qos::latest_writer(kMaxDatasets));
  segments_out_ = std::make_unique<dds::Writer<msg::DemoSegmentsPubSubType>>(
      p, dds::topics::kSegments, dds::qos::latest_writer(kMaxDemoInstances));
  status_ = std::make_unique<app::StatusReporter>(p, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  dataset_in_->set_notify(notify);
  demo_in_->set_notify(notify);
}

SegmenterNode::~SegmenterNode() {
  dataset_in_.reset();
  demo_in_.reset();
  request_out_.reset();
  model_out_.reset();
  segments_out_.reset();
  status_.reset();
  participant_.reset();
}

bool SegmenterNode::wanted(const std::string& dataset) const {
  return config_.datasets.empty() ||
         std::find(config_.datasets.begin(), config_.datasets.end(), dataset) !=
             config_.datasets.end();
}

void SegmenterNode::on_announcement(const msg::DatasetAnnouncement& a) {
  if (!wanted(a.dataset())) return;
  Dataset& d = datasets_[a.dataset()];
  try {
    if (!d.collector.announce(a)) return;
  } catch (const std::exception& e) {
    ++counters_["announcements_rejected"];
    last_error_ = e.what();
    spdlog::error("{}", last_error_);
    return;
  }
  d.assembler = std::make_unique<app::DemoAssembler>(d.collector.robot());
  d.last_activity = dds::Clock::now();
  spdlog::info("dataset '{}' revision {}: {} demos announced", a.dataset(), a.revision(),
               a.demos().size());
}

void SegmenterNode::on_event(const msg::DemoEvent& e) {
  const auto it = datasets_.find(e.dataset());
  if (it == datasets_.end() || !it->second.assembler) return;  // not (yet) announced
  Dataset& d = it->second;
  d.last_activity = dds::Clock::now();
  if (e.kind() == msg::DEMO_SAMPLE) ++counters_["samples_received"];
  for (app::AssembledDemo& a : d.assembler->feed(e)) {
    const std::string id = a.demo_id;
    std::string why;
    if (d.collector.add(std::move(a), e.dataset_revision(), &why)) {
      ++counters_["demos_received"];
    } else {
      ++counters_["demos_ignored"];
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
    ++revision_;
    const msg::SegmentationModel wire =
        app::model_message(model, robot, name, a.revision(), revision_);
    std::size_t count = 0;
    // Segments first, model last: a trainer that has the model of a revision then finds every
    // demo's segments already on their way.
    for (std::size_t i = 0; i < demos.size(); ++i) {
      const SegmentedDemo s = segment_for_training(model, demos[i], i);
      count += s.segments.size();
      if (!segments_out_->write_reliably(app::segments_message(s, robot.dof(), name, a.revision(),
                                                               revision_, wire.model_hash(), i),
                                         5s)) {
        throw std::runtime_error("segments of " + demos[i].name + " not accepted by DDS");
      }
    }
    if (!model_out_->write_reliably(wire, 5s)) {
      throw std::runtime_error("segmentation model not accepted by DDS");
    }
    d.done_revision = a.revision();
    counters_["revisions"] = revision_;
    counters_["segments"] = count;
    ++counters_["datasets_segmented"];
    last_error_.clear();
    spdlog::info("dataset '{}' revision {}: {} demos, {} segments in {:.0f} ms (model {})", name,
                 a.revision(), demos.size(), count,
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count(),
                 wire.model_hash().substr(0, 12));
  } catch (const std::exception& e) {
    ++counters_["failures"];
    d.done_revision = a.revision();  // the same data would fail again; wait for a new revision
    last_error_ = "dataset '" + name + "' revision " + std::to_string(a.revision()) +
                  ": segmentation failed: " + e.what();
    spdlog::error("{}", last_error_);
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
  ++counters_["requests_sent"];
  d.last_activity = dds::Clock::now();
  spdlog::info("dataset '{}' revision {}: asked for {} missing demos (request {})", name,
               r.revision(), missing.size(), requests_);
}

void SegmenterNode::run() {
  const auto status_period = std::chrono::milliseconds(config_.status_period_ms);
  const auto request_period = std::chrono::milliseconds(config_.request_period_ms);
  auto next_status = dds::Clock::now();
  while (!stop_requested()) {
    wakeup_.wait(50ms);
    while (auto a = dataset_in_->try_take()) on_announcement(*a);
    // Bounded batch, so announcements and stop requests are seen during a long stream.
    for (int i = 0; i < 20000; ++i) {
      auto e = demo_in_->try_take();
      if (!e) break;
      on_event(*e);
    }
    const auto now = dds::Clock::now();
    for (auto& [name, d] : datasets_) {
      if (!d.collector.has_announcement() || d.done_revision == d.collector.announcement().revision()) {
        continue;
      }
      if (d.collector.complete()) {
        segment_and_publish(name, d);
      } else if (now - d.last_activity >= request_period) {
        request_missing(name, d);
      }
    }
    if (demo_in_->counters().dropped > 0 && counters_["queue_dropped"] == 0) {
      last_error_ = "demo queue overflowed: samples lost (they are asked for again)";
      spdlog::error("{}", last_error_);
    }
    counters_["queue_dropped"] = demo_in_->counters().dropped;
    if (now >= next_status) {
      status_->publish(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED, 0,
                       counters_, last_error_);
      next_status = now + status_period;
    }
  }
  status_->publish(msg::SERVICE_STOPPING, 0, counters_, last_error_);
  status_->flush(200ms);
  segments_out_->wait_for_acknowledgments(500ms);
  model_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::segmenter
