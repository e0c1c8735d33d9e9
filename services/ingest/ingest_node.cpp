#include "ingest_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/hash.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/app/wire.hpp"

namespace coteach::ingest {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

/// The journal is in the dataset directory by default: that directory must exist first.
fs::path prepared_journal(const IngestConfig& c) {
  fs::create_directories(c.dataset_dir);
  return c.journal;
}

std::string default_dataset_name(const fs::path& dir) {
  fs::path p = dir.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace

IngestConfig load_ingest_config(const app::LaunchOptions& options) {
  IngestConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "ingest");
  m.required_path("dataset_dir", c.dataset_dir, "dataset directory");
  m.optional("dataset", c.dataset);
  m.optional_path("robot", c.robot);
  m.optional("record", c.record);
  m.optional("robot_ids", c.robot_ids);
  m.optional_path("journal", c.journal);
  m.optional("watch_period_ms", c.watch_period_ms);
  if (c.watch_period_ms < 0) m.fail("watch_period_ms", "must be >= 0");
  m.optional("publish_rate", c.publish_rate);
  if (!(c.publish_rate >= 0.0)) m.fail("publish_rate", "must be >= 0 (0 = no cap)");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  if (c.dataset.empty()) c.dataset = default_dataset_name(c.dataset_dir);
  if (c.dataset.empty()) m.fail("dataset", "empty, and dataset_dir has no name to use");
  if (c.journal.empty()) c.journal = c.dataset_dir / "journal.jsonl";
  m.finish();
  return c;
}

IngestNode::IngestNode(IngestConfig config)
    : config_(std::move(config)),
      journal_(prepared_journal(config_)) {
  const fs::path robot_copy = config_.dataset_dir / "robot.yaml";
  if (!config_.robot.empty()) {
    robot_ = io::load_robot(config_.robot);
    // The dataset carries its own copy of the robot description, so it stays valid when moved.
    if (fs::exists(robot_copy)) {
      if (io::robot_hash(io::load_robot(robot_copy)) != io::robot_hash(*robot_)) {
        throw std::invalid_argument("robot: " + config_.robot.string() + " differs from " +
                                    robot_copy.string() + " of the existing dataset");
      }
    } else {
      io::write_file_new(robot_copy, io::read_text_file(config_.robot));
    }
  }
  load_dataset();
  if (!robot_) {
    throw std::invalid_argument("robot: required, " + config_.dataset_dir.string() +
                                " holds no dataset yet");
  }
  assembler_ = std::make_unique<app::DemoAssembler>(*robot_);

  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  auto& p = *participant_;
  if (config_.record) {
    recording_in_ = std::make_unique<dds::Reader<msg::DemoEventPubSubType>>(
        p, dds::topics::kDemoState, dds::qos::lossless_reader(), 200000);
  }
  request_in_ = std::make_unique<dds::Reader<msg::DatasetRequestPubSubType>>(
      p, dds::topics::kDatasetRequest, dds::qos::event_reader(64), 256);
  dataset_out_ = std::make_unique<dds::Writer<msg::DatasetAnnouncementPubSubType>>(
      p, dds::topics::kDataset, dds::qos::latest_writer());
  demo_out_ = std::make_unique<dds::Writer<msg::DemoEventPubSubType>>(
      p, dds::topics::kDatasetDemo, dds::qos::lossless_writer(200ms));
  status_ = std::make_unique<app::StatusReporter>(p, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  if (recording_in_) recording_in_->set_notify(notify);
  request_in_->set_notify(notify);
  spdlog::info("dataset '{}' in {}: revision {}, {} demos; journal {}", config_.dataset,
               config_.dataset_dir.string(), revision_, listed_.size(),
               config_.journal.string());
}

IngestNode::~IngestNode() {
  recording_in_.reset();
  request_in_.reset();
  dataset_out_.reset();
  demo_out_.reset();
  status_.reset();
  participant_.reset();
}

void IngestNode::load_dataset() {
  const fs::path manifest = config_.dataset_dir / "manifest.yaml";
  manifest_time_ = io::last_modified(manifest);
  if (!fs::exists(manifest)) return;
  io::Dataset ds = io::load_dataset(manifest);
  if (robot_ && io::robot_hash(ds.robot) != io::robot_hash(*robot_)) {
    throw std::invalid_argument("dataset " + manifest.string() +
                                " names a robot that differs from the configured one");
  }
  std::vector<JournalDemo> listed;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < ds.demos.size(); ++i) {
    const fs::path file = ds.manifest.demos[i].file;
    JournalDemo d;
    d.id = ds.demos[i].name;
    if (!ids.insert(d.id).second) {
      throw io::InputError(manifest.string(), ds.manifest.demos[i].line, "file",
                           "a second demonstration named '" + d.id + "'");
    }
    d.file = fs::relative(file, config_.dataset_dir).string();
    d.samples = ds.demos[i].size();
    d.sha256 = io::sha256_hex(io::read_text_file(file));
    listed.push_back(std::move(d));
  }
  entries_.clear();
  for (io::ManifestDemo e : ds.manifest.demos) {
    e.file = fs::relative(e.file, config_.dataset_dir);
    entries_.push_back(std::move(e));
  }
  if (!robot_) robot_ = ds.robot;
  data_ = std::move(ds);
  listed_ = std::move(listed);
  const std::uint64_t journaled = journal_.revision(config_.dataset);
  if (journaled > 0 && journal_.announced(config_.dataset) == listed_) {
    revision_ = journaled;
  } else {
    revision_ = journaled + 1;
    journal_.record_announcement(config_.dataset, revision_, listed_, app::wall_time());
  }
}

void IngestNode::announce() {
  if (!data_ || listed_.empty()) return;
  msg::DatasetAnnouncement a;
  a.dataset(config_.dataset);
  a.revision(revision_);
  a.stamp(app::wall_time());
  a.producer(config_.common.name);
  a.robot_name(data_->robot.name);
  a.robot_description(io::robot_to_yaml(data_->robot));
  a.robot_hash(io::robot_hash(data_->robot));
  std::vector<msg::DatasetDemo> demos;
  for (std::size_t i = 0; i < listed_.size(); ++i) {
    msg::DatasetDemo d;
    d.demo_id(listed_[i].id);
    d.sample_count(listed_[i].samples);
    d.content_hash(listed_[i].sha256);
    d.objects(app::objects_message(data_->demos[i].objects));
    demos.push_back(std::move(d));
  }
  a.demos(std::move(demos));
  if (!dataset_out_->write_reliably(a, 5s)) {
    last_error_ = "announcement of revision " + std::to_string(revision_) + " not accepted by DDS";
    spdlog::error("{}", last_error_);
    return;
  }
  ++counters_["announcements"];
  counters_["revision"] = revision_;
  counters_["demos"] = listed_.size();
  spdlog::info("announced dataset '{}' revision {}: {} demos", config_.dataset, revision_,
               listed_.size());
}

void IngestNode::queue_all(const std::string& reason) {
  // A new revision supersedes whatever was being sent.
  queue_.clear();
  in_flight_.clear();
  in_flight_next_ = 0;
  if (!data_) return;
  for (std::size_t i = 0; i < data_->demos.size(); ++i) queue_.push_back({i, reason});
}

void IngestNode::store(app::AssembledDemo& a) {
  if (!a.complete) {
    ++counters_["recordings_rejected"];
    last_error_ = "recording '" + a.demo_id + "' of robot '" + a.robot_id + "' rejected: " +
                  a.problem;
    spdlog::error("{}", last_error_);
    return;
  }
  io::ManifestDemo entry;
  entry.objects = a.demo.objects;
  // Never replace a recording: a repeated demo id gets a numbered file.
  const std::string stem = app::safe_file_stem(a.robot_id + "_" + a.demo_id);
  fs::path file = stem + ".csv";
  for (int n = 1; fs::exists(config_.dataset_dir / file); ++n) {
    file = stem + "-" + std::to_string(n) + ".csv";
  }
  io::write_demo_csv(config_.dataset_dir / file, a.demo, *robot_);
  entry.file = file;
  entries_.push_back(entry);
  io::write_file_atomic(config_.dataset_dir / "manifest.yaml",
                        io::manifest_to_yaml("robot.yaml", entries_));
  ++counters_["recordings_stored"];
  counters_["samples_stored"] += a.demo.size();
  spdlog::info("stored recording '{}' ({} samples) as {}; dataset has {} demos", a.demo_id,
               a.demo.size(), file.string(), entries_.size());
  load_dataset();
  announce();
  queue_all("new revision");
}

void IngestNode::serve_some() {
  const auto slice_end = dds::Clock::now() + 20ms;
  const auto now = dds::Clock::now();
  if (config_.publish_rate > 0.0) {
    if (rate_time_ == dds::Clock::time_point{}) rate_time_ = now;
    rate_credit_ = std::min(rate_credit_ + config_.publish_rate *
                                               std::chrono::duration<double>(now - rate_time_)
                                                   .count(),
                            std::max(1.0, config_.publish_rate * 0.05));
    rate_time_ = now;
  }
  while (!queue_.empty() && dds::Clock::now() < slice_end && !stop_requested()) {
    const Job& job = queue_.front();
    const Demonstration& demo = data_->demos[job.demo];
    if (in_flight_.empty()) {
      in_flight_ = app::demo_events(config_.dataset, data_->robot.name, demo.name, demo);
      for (auto& e : in_flight_) e.dataset_revision(revision_);
      in_flight_next_ = 0;
    }
    while (in_flight_next_ < in_flight_.size() && dds::Clock::now() < slice_end) {
      if (config_.publish_rate > 0.0) {
        if (rate_credit_ < 1.0) return;
        rate_credit_ -= 1.0;
      }
      // Bounded blocking, so a stop request is honoured while a reader lags (or died and is
      // still matched until its lease expires); the same sample is written again next time.
      if (demo_out_->write(in_flight_[in_flight_next_]) != ReturnCode_t::RETCODE_OK) {
        ++counters_["writes_blocked"];
        return;
      }
      ++in_flight_next_;
    }
    if (in_flight_next_ < in_flight_.size()) return;
    journal_.record_publication(config_.dataset, revision_, demo.name, demo.size(), job.reason,
                                app::wall_time());
    ++counters_["demos_published"];
    counters_["samples_published"] += demo.size();
    spdlog::info("published demo '{}' ({} samples, revision {}, {})", demo.name, demo.size(),
                 revision_, job.reason);
    in_flight_.clear();
    queue_.erase(queue_.begin());
  }
}

void IngestNode::publish_status(msg::ServiceState state) {
  counters_["queued_demos"] = queue_.size();
  status_->publish(state, 0, counters_, last_error_);
}

void IngestNode::run() {
  publish_status(msg::SERVICE_RUNNING);
  announce();
  queue_all("announce");
  const auto period = std::chrono::milliseconds(config_.status_period_ms);
  const auto watch_period = std::chrono::milliseconds(config_.watch_period_ms);
  auto next_status = dds::Clock::now() + period;
  auto next_watch = dds::Clock::now() + watch_period;
  auto records = [&](const std::string& id) {
    return config_.robot_ids.empty() ||
           std::find(config_.robot_ids.begin(), config_.robot_ids.end(), id) !=
               config_.robot_ids.end();
  };
  while (!stop_requested()) {
    if (queue_.empty()) wakeup_.wait(100ms);
    while (recording_in_) {
      auto e = recording_in_->try_take();
      if (!e) break;
      if (!records(e->robot_id())) continue;
      for (app::AssembledDemo& a : assembler_->feed(*e)) {
        try {
          store(a);
        } catch (const std::exception& ex) {
          ++counters_["recordings_failed"];
          last_error_ = "recording '" + a.demo_id + "': " + ex.what();
          spdlog::error("{}", last_error_);
        }
      }
    }
    while (auto r = request_in_->try_take()) {
      if (r->dataset() != config_.dataset || !data_) continue;
      ++counters_["requests"];
      const std::string reason =
          "request " + r->requester() + " #" + std::to_string(r->request_number());
      std::size_t added = 0;
      for (std::size_t i = 0; i < data_->demos.size(); ++i) {
        const std::string& id = data_->demos[i].name;
        const bool asked = r->demo_ids().empty() ||
                           std::find(r->demo_ids().begin(), r->demo_ids().end(), id) !=
                               r->demo_ids().end();
        const bool queued = std::any_of(queue_.begin(), queue_.end(),
                                        [&](const Job& j) { return j.demo == i; });
        if (asked && !queued) {
          queue_.push_back({i, reason});
          ++added;
        }
      }
      spdlog::info("{} for dataset '{}' revision {}: {} demos queued", reason, r->dataset(),
                   r->revision(), added);
      // The requester may have missed the announcement of the current revision too.
      if (r->revision() != revision_) announce();
    }
    serve_some();
    if (recording_in_ && recording_in_->counters().dropped > 0 &&
        counters_["queue_dropped"] == 0) {
      last_error_ = "recording queue overflowed: samples lost";
      spdlog::error("{}", last_error_);
    }
    if (recording_in_) counters_["queue_dropped"] = recording_in_->counters().dropped;
    const auto now = dds::Clock::now();
    if (watch_period.count() > 0 && now >= next_watch) {
      next_watch = now + watch_period;
      const auto t = io::last_modified(config_.dataset_dir / "manifest.yaml");
      if (t && t != manifest_time_) {
        const std::uint64_t before = revision_;
        try {
          load_dataset();
          if (revision_ != before) {
            spdlog::info("manifest changed on disk: revision {}", revision_);
            announce();
            queue_all("new revision");
          }
        } catch (const std::exception& e) {
          ++counters_["reloads_failed"];
          last_error_ = std::string("manifest changed but cannot be read (still serving revision ") +
                        std::to_string(revision_) + "): " + e.what();
          spdlog::error("{}", last_error_);
        }
      }
    }
    if (now >= next_status) {
      publish_status(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED);
      next_status = now + period;
    }
  }
  publish_status(msg::SERVICE_STOPPING);
  status_->flush(200ms);
  demo_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::ingest
