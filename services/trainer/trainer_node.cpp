#include "trainer_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "coteach/dds/qos.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::trainer {
namespace {

using namespace std::chrono_literals;

}  // namespace

TrainerConfig load_trainer_config(const app::LaunchOptions& options) {
  TrainerConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "trainer");
  m.required_path("manifest", c.manifest, "dataset manifest");
  m.optional_path("params", c.params);
  m.required_path("model_store", c.model_store, "model store directory");
  m.optional("train_on_start", c.train_on_start);
  m.optional("republish_newest", c.republish_newest);
  m.optional("watch_period_ms", c.watch_period_ms);
  if (c.watch_period_ms < 0) m.fail("watch_period_ms", "must be >= 0");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.finish();
  return c;
}

std::string text_content_hash(const std::string& text) {
  const auto pos = text.rfind("content_hash:");
  return io::policy_content_hash(pos == std::string::npos ? text : text.substr(0, pos));
}

TrainedText train_from_manifest(const std::filesystem::path& manifest, const PolicyParams& params) {
  const io::Dataset ds = io::load_dataset(manifest);
  InstructionPolicy policy = train_policy(ds.robot, ds.demos, params);
  policy.robot_hash = io::robot_hash(ds.robot);
  TrainedText out;
  out.robot_name = policy.robot_name;
  out.text = io::policy_to_yaml(policy);
  out.content_hash = text_content_hash(out.text);
  out.summary = policy.summary;
  return out;
}

std::pair<app::StoreEntry, bool> store_if_new(const std::filesystem::path& store,
                                              const std::string& text) {
  const auto entries = app::scan_store(store);
  if (!entries.empty()) {
    std::string newest;
    try {
      newest = io::read_text_file(entries.back().path);
    } catch (const io::InputError&) {
      newest.clear();  // unreadable: store the new version after it
    }
    if (!newest.empty() && text_content_hash(newest) == text_content_hash(text)) {
      return {entries.back(), false};
    }
  }
  return {app::store_new_version(store, text), true};
}

TrainerNode::TrainerNode(TrainerConfig config) : config_(std::move(config)) {
  if (!config_.params.empty()) params_ = io::load_policy_params(config_.params);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  model_out_ = std::make_unique<dds::Writer<msg::PolicyModelPubSubType>>(
      *participant_, dds::topics::kPolicyModel, dds::qos::latest_writer());
  status_ = std::make_unique<app::StatusReporter>(*participant_, config_.common.name);
  spdlog::info("trainer '{}' on domain {} ({}): {} -> {}", config_.common.name,
               config_.common.network.domain, dds::to_string(config_.common.network.mode),
               config_.manifest.string(), config_.model_store.string());
}

TrainerNode::~TrainerNode() {
  model_out_.reset();
  status_.reset();
  participant_.reset();
}

void TrainerNode::publish(const app::StoreEntry& entry, const std::string& robot_name,
                          const std::string& text) {
  msg::PolicyModel m;
  m.robot_name(robot_name);
  m.version(entry.version);
  m.content_hash(text_content_hash(text));
  m.stamp(app::wall_time());
  m.producer(config_.common.name);
  m.text(text);
  if (!model_out_->write_reliably(m, 5s)) {
    last_error_ = "version " + std::to_string(entry.version) + " not accepted by DDS";
    spdlog::error("{}", last_error_);
    return;
  }
  published_version_ = entry.version;
  ++counters_["versions_published"];
  spdlog::info("published policy version {} ({}) for robot '{}'", entry.version,
               m.content_hash().substr(0, 12), robot_name);
}

void TrainerNode::train_and_publish() {
  manifest_time_ = io::last_modified(config_.manifest);
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const TrainedText trained = train_from_manifest(config_.manifest, params_);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++counters_["trainings"];
    spdlog::info("trained on {} demos, {} samples in {:.2f} s", trained.summary.demos,
                 trained.summary.samples, seconds);
    const auto [entry, written] = store_if_new(config_.model_store, trained.text);
    if (written) {
      ++counters_["versions_stored"];
      spdlog::info("stored version {} as {}", entry.version, entry.path.string());
    } else {
      spdlog::info("unchanged policy: already stored as version {}", entry.version);
    }
    if (entry.version != published_version_) publish(entry, trained.robot_name, trained.text);
    last_error_.clear();
  } catch (const std::exception& e) {
    // The previous version stays published; the error is reported until a training succeeds.
    ++counters_["trainings_failed"];
    last_error_ = std::string("training failed: ") + e.what();
    spdlog::error("{}", last_error_);
  }
}

void TrainerNode::publish_status(msg::ServiceState state) {
  status_->publish(state, published_version_, counters_, last_error_);
}

void TrainerNode::run() {
  publish_status(msg::SERVICE_STARTING);
  if (config_.republish_newest) {
    const auto entries = app::scan_store(config_.model_store);
    if (!entries.empty()) {
      try {
        const std::string text = io::read_text_file(entries.back().path);
        const InstructionPolicy p = io::parse_policy(text, entries.back().path.string(), nullptr);
        publish(entries.back(), p.robot_name, text);
      } catch (const std::exception& e) {
        last_error_ = std::string("newest stored version unusable: ") + e.what();
        spdlog::error("{}", last_error_);
      }
    }
  }
  if (config_.train_on_start) train_and_publish();
  manifest_time_ = io::last_modified(config_.manifest);
  const auto status_period = std::chrono::milliseconds(config_.status_period_ms);
  const auto watch_period = std::chrono::milliseconds(config_.watch_period_ms);
  auto next_watch = dds::Clock::now() + watch_period;
  while (!stop_requested()) {
    publish_status(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED);
    if (wait_for_stop(status_period < watch_period || watch_period.count() == 0 ? status_period
                                                                               : watch_period)) {
      break;
    }
    if (watch_period.count() > 0 && dds::Clock::now() >= next_watch) {
      next_watch = dds::Clock::now() + watch_period;
      const auto t = io::last_modified(config_.manifest);
      if (t && t != manifest_time_) {
        spdlog::info("manifest changed, retraining");
        train_and_publish();
      }
    }
  }
  publish_status(msg::SERVICE_STOPPING);
  status_->flush(200ms);
  model_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::trainer
