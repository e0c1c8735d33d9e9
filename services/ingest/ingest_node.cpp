#include "ingest_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

#include "coteach/app/status.hpp"
#include "coteach/wire/training.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::ingest {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

}  // namespace

IngestNode::IngestNode(IngestConfig config)
    : config_(std::move(config)),
      keeper_({config_.dataset_dir, config_.dataset, config_.robot, config_.journal}),
      assembler_(std::make_unique<wire::DemoAssembler>(keeper_.robot())) {
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name,
                                                  dds::Role::kIngest);
  auto& p = *participant_;
  app::ServiceLoopOptions loop;
  loop.status_period = std::chrono::milliseconds(config_.status_period_ms);
  loop_ = std::make_unique<app::ServiceLoop>(p, config_.common.name, loop);
  if (config_.record) {
    recording_in_ = std::make_unique<dds::Reader<msg::DemoEventPubSubType>>(
        p, dds::topics::kDemoState, 200000);
    recording_in_->set_notify(loop_->notifier());
  }
  request_in_ = std::make_unique<dds::Reader<msg::DatasetRequestPubSubType>>(
      p, dds::topics::kDatasetRequest, 256);
  request_in_->set_notify(loop_->notifier());
  dataset_out_ = std::make_unique<dds::Writer<msg::DatasetAnnouncementPubSubType>>(
      p, dds::topics::kDataset);
  demo_out_ = std::make_unique<dds::Writer<msg::DemoEventPubSubType>>(p, dds::topics::kDatasetDemo);
  spdlog::info("dataset '{}' in {}: revision {}, {} demos; journal {}", config_.dataset,
               config_.dataset_dir.string(), keeper_.revision(), keeper_.listed().size(),
               config_.journal.string());
}

void IngestNode::announce() {
  if (!keeper_.announceable()) return;
  const io::Dataset& data = *keeper_.data();
  const std::vector<JournalDemo>& listed = keeper_.listed();
  msg::DatasetAnnouncement a;
  a.dataset(config_.dataset);
  a.revision(keeper_.revision());
  a.stamp(app::wall_time());
  a.producer(config_.common.name);
  a.robot_name(data.robot.name);
  a.robot_description(io::robot_to_yaml(data.robot));
  a.robot_hash(io::robot_hash(data.robot));
  std::vector<msg::DatasetDemo> demos;
  for (std::size_t i = 0; i < listed.size(); ++i) {
    msg::DatasetDemo d;
    d.demo_id(listed[i].id);
    d.sample_count(listed[i].samples);
    d.content_hash(listed[i].sha256);
    d.objects(wire::objects_message(data.demos[i].objects));
    demos.push_back(std::move(d));
  }
  a.demos(std::move(demos));
  if (!dataset_out_->write_reliably(a, 5s)) {
    loop_->error("announcement of revision " + std::to_string(keeper_.revision()) +
                 " not accepted by DDS");
    return;
  }
  ++loop_->counter("announcements");
  loop_->counter("revision") = keeper_.revision();
  loop_->counter("demos") = listed.size();
  spdlog::info("announced dataset '{}' revision {}: {} demos", config_.dataset,
               keeper_.revision(), listed.size());
}

void IngestNode::serve_some() {
  const auto now = dds::Clock::now();
  // The demo stream is volatile: what is written before a reader has matched never reaches it,
  // and the writer sees the match before the reader does (what arrives in between is dropped by
  // the reader). So the stream at start waits for a first reader plus 250 ms for its side of
  // the match, for at most 5 s in all (discovery of a restarted participant was measured to take
  // up to 2.7 s, one participant announcement period): a restarted ingest then reaches a running
  // segmenter. A reader that matches later asks for what it lacks (rt/coteach/dataset/request).
  if (!first_match_ && demo_out_->matched() > 0) {
    first_match_ = now;
    spdlog::info("demo stream: first reader matched {} ms after start",
                 std::chrono::duration_cast<std::chrono::milliseconds>(now - started_).count());
  }
  if (now < started_ + 5s && (!first_match_ || now < *first_match_ + 250ms)) {
    serve_again_ = 20ms;  // look again soon, without spinning
    return;
  }
  serve_again_ = 0ms;
  const auto slice_end = now + 20ms;
  if (config_.publish_rate > 0.0) {
    if (rate_time_ == dds::Clock::time_point{}) rate_time_ = now;
    rate_credit_ = std::min(rate_credit_ + config_.publish_rate *
                                               std::chrono::duration<double>(now - rate_time_)
                                                   .count(),
                            std::max(1.0, config_.publish_rate * 0.05));
    rate_time_ = now;
  }
  while (!keeper_.queue().empty() && dds::Clock::now() < slice_end && !stop_requested()) {
    const PublishJob& job = keeper_.queue().front();
    if (in_flight_job_ != job.serial) {  // a new job (a new revision supersedes the old one's)
      const Demonstration& demo = keeper_.data()->demos[job.demo];
      in_flight_ = wire::demo_events(config_.dataset, keeper_.data()->robot.name, demo.name, demo);
      for (auto& e : in_flight_) e.dataset_revision(keeper_.revision());
      in_flight_job_ = job.serial;
      in_flight_next_ = 0;
    }
    while (in_flight_next_ < in_flight_.size() && dds::Clock::now() < slice_end) {
      if (config_.publish_rate > 0.0) {
        if (rate_credit_ < 1.0) {
          // The next sample's credit: 1 / publish_rate s from now at most.
          serve_again_ =
              std::chrono::milliseconds(1 + static_cast<long>(1000.0 / config_.publish_rate));
          return;
        }
        rate_credit_ -= 1.0;
      }
      // Bounded blocking, so a stop request is honoured while a reader lags (or died and is
      // still matched until its lease expires); the same sample is written again next time.
      if (demo_out_->write(in_flight_[in_flight_next_]) != ReturnCode_t::RETCODE_OK) {
        ++loop_->counter("writes_blocked");
        serve_again_ = 10ms;
        return;
      }
      ++in_flight_next_;
    }
    if (in_flight_next_ < in_flight_.size()) return;
    keeper_.published(app::wall_time());
    in_flight_.clear();
    in_flight_job_ = 0;
  }
}

void IngestNode::take_recordings() {
  while (recording_in_) {
    auto e = recording_in_->try_take();
    if (!e) break;
    if (!app::selects(config_.robot_ids, e->robot_id())) continue;
    for (wire::AssembledDemo& a : assembler_->feed(*e)) {
      try {
        if (const auto refused = keeper_.store(a)) {
          loop_->error(*refused);
        } else {
          announce();
        }
      } catch (const std::exception& ex) {
        ++loop_->counter("recordings_failed");
        loop_->error("recording '" + io::excerpt(a.demo_id) + "': " + ex.what());
      }
    }
  }
}

void IngestNode::take_requests() {
  while (auto r = request_in_->try_take()) {
    // Journaled and logged: the requester's name is cut to a bounded length.
    const std::string reason =
        "request " + io::excerpt(r->requester()) + " #" + std::to_string(r->request_number());
    const std::optional<std::size_t> added = keeper_.request(r->dataset(), r->demo_ids(), reason);
    if (!added) continue;
    spdlog::info("{} for dataset '{}' revision {}: {} demos queued", reason, config_.dataset,
                 r->revision(), *added);
    // The requester may have missed the announcement of the current revision too.
    if (r->revision() != keeper_.revision()) announce();
  }
}

void IngestNode::step(dds::Clock::time_point) {
  take_recordings();
  take_requests();
  serve_some();
  std::uint64_t& dropped = loop_->counter("queue_dropped");
  if (recording_in_ && recording_in_->counters().dropped > 0 && dropped == 0) {
    loop_->error("recording queue overflowed: samples lost");
  }
  if (recording_in_) dropped = recording_in_->counters().dropped;
  const auto now = dds::Clock::now();
  const auto watch_period = std::chrono::milliseconds(config_.watch_period_ms);
  if (watch_period.count() > 0 && now >= next_watch_) {
    next_watch_ = now + watch_period;
    try {
      if (keeper_.reload_if_changed()) announce();
    } catch (const std::exception& e) {
      ++loop_->counter("reloads_failed");
      loop_->error("manifest changed but cannot be read (still serving revision " +
                   std::to_string(keeper_.revision()) + "): " + e.what());
    }
  }
  for (const auto& [name, value] : keeper_.counters()) loop_->counter(name) = value;
  loop_->counter("queued_demos") = keeper_.queue().size();
  // While there is work: again at once, or when serve_some() said (waiting for a reader, the
  // rate cap, a blocked write).
  if (!keeper_.queue().empty()) loop_->wake_within(serve_again_);
}

void IngestNode::run() {
  started_ = dds::Clock::now();
  next_watch_ = started_ + std::chrono::milliseconds(config_.watch_period_ms);
  bool first = true;
  loop_->wake_within(0ms);  // the first tick at once, after the first status
  loop_->run([this] { return stop_requested(); }, 100ms, [&](dds::Clock::time_point now) {
    if (std::exchange(first, false)) {
      announce();
      keeper_.queue_all("announce");
    }
    step(now);
  });
  demo_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::ingest
