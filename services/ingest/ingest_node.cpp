#include "ingest_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "coteach/dds/qos.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::ingest {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;


}  // namespace

IngestConfig load_ingest_config(const app::LaunchOptions& options) {
  IngestConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "ingest");
  m.required_path("robot", c.robot, "robot description file");
  m.required_path("dataset_dir", c.dataset_dir, "dataset directory");
  m.optional("robot_ids", c.robot_ids);
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.finish();
  return c;
}

IngestNode::IngestNode(IngestConfig config)
    : config_(std::move(config)), robot_(io::load_robot(config_.robot)), assembler_(robot_) {
  fs::create_directories(config_.dataset_dir);
  // The dataset carries its own copy of the robot description, so it stays valid when moved.
  const fs::path robot_copy = config_.dataset_dir / "robot.yaml";
  if (fs::exists(robot_copy)) {
    if (io::robot_hash(io::load_robot(robot_copy)) != io::robot_hash(robot_)) {
      throw std::invalid_argument("robot: " + config_.robot.string() + " differs from " +
                                  robot_copy.string() + " of the existing dataset");
    }
  } else {
    io::write_file_new(robot_copy, io::read_text_file(config_.robot));
  }
  const fs::path manifest = config_.dataset_dir / "manifest.yaml";
  if (fs::exists(manifest)) {
    for (io::ManifestDemo d : io::load_manifest(manifest).demos) {
      d.file = fs::relative(d.file, config_.dataset_dir);
      entries_.push_back(std::move(d));
    }
    spdlog::info("continuing dataset {} ({} demos)", manifest.string(), entries_.size());
  }
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  demo_in_ = std::make_unique<dds::Reader<msg::DemoEventPubSubType>>(
      *participant_, dds::topics::kDemoState, dds::qos::lossless_reader(), 200000);
  status_ = std::make_unique<app::StatusReporter>(*participant_, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  demo_in_->set_notify(notify);
}

IngestNode::~IngestNode() {
  demo_in_.reset();
  status_.reset();
  participant_.reset();
}

void IngestNode::store(AssembledDemo& a) {
  if (!a.complete) {
    ++counters_["demos_rejected"];
    last_error_ = "demo '" + a.demo_id + "' of robot '" + a.robot_id + "' rejected: " + a.problem;
    spdlog::error("{}", last_error_);
    return;
  }
  io::ManifestDemo entry;
  entry.objects = a.demo.objects;
  // Never replace a recording: a repeated demo id gets a numbered file.
  const std::string stem = safe_file_stem(a.robot_id + "_" + a.demo_id);
  fs::path file = stem + ".csv";
  for (int n = 1; fs::exists(config_.dataset_dir / file); ++n) {
    file = stem + "-" + std::to_string(n) + ".csv";
  }
  io::write_demo_csv(config_.dataset_dir / file, a.demo, robot_);
  entry.file = file;
  entries_.push_back(entry);
  io::write_file_atomic(config_.dataset_dir / "manifest.yaml",
                        io::manifest_to_yaml("robot.yaml", entries_));
  ++counters_["demos_stored"];
  counters_["samples_stored"] += a.demo.size();
  spdlog::info("stored demo '{}' ({} samples) as {}; dataset has {} demos", a.demo_id,
               a.demo.size(), file.string(), entries_.size());
}

void IngestNode::publish_status(msg::ServiceState state) {
  status_->publish(state, 0, counters_, last_error_);
}

void IngestNode::run() {
  publish_status(msg::SERVICE_RUNNING);
  const auto period = std::chrono::milliseconds(config_.status_period_ms);
  auto next_status = dds::Clock::now() + period;
  auto serves = [&](const std::string& id) {
    return config_.robot_ids.empty() ||
           std::find(config_.robot_ids.begin(), config_.robot_ids.end(), id) !=
               config_.robot_ids.end();
  };
  while (!stop_requested()) {
    wakeup_.wait(100ms);
    while (auto e = demo_in_->try_take()) {
      if (!serves(e->robot_id())) continue;
      for (AssembledDemo& a : assembler_.feed(*e)) {
        try {
          store(a);
        } catch (const std::exception& ex) {
          ++counters_["demos_failed"];
          last_error_ = "demo '" + a.demo_id + "': " + ex.what();
          spdlog::error("{}", last_error_);
        }
      }
    }
    if (demo_in_->counters().dropped > 0 && counters_["queue_dropped"] == 0) {
      last_error_ = "demo queue overflowed: samples lost";
      spdlog::error("{}", last_error_);
    }
    counters_["queue_dropped"] = demo_in_->counters().dropped;
    if (dds::Clock::now() >= next_status) {
      publish_status(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED);
      next_status = dds::Clock::now() + period;
    }
  }
  publish_status(msg::SERVICE_STOPPING);
  status_->flush(200ms);
}

}  // namespace coteach::ingest
