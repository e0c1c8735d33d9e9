#include "trainer_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>

#include "coteach/app/wire.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/policy_yaml.hpp"

namespace coteach::trainer {
namespace {

using namespace std::chrono_literals;

constexpr int kMaxDatasets = 256;
constexpr int kMaxDemoInstances = 8192;

}  // namespace

TrainerConfig load_trainer_config(const app::LaunchOptions& options) {
  TrainerConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "trainer");
  m.optional("datasets", c.datasets);
  m.optional_path("params", c.params);
  m.required_path("model_store", c.model_store, "model store directory");
  m.optional("retrain", c.retrain);
  m.optional("republish_newest", c.republish_newest);
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  read_publish_gate(m.child("publish_gate"), c.publish_gate);
  m.finish();
  return c;
}

std::string text_content_hash(const std::string& text) {
  const auto pos = text.rfind("content_hash:");
  return io::policy_content_hash(pos == std::string::npos ? text : text.substr(0, pos));
}

// ---------------------------------------------------------------------------------------------
// SegmentCollector

bool SegmentCollector::announce(const msg::DatasetAnnouncement& a) {
  if (announcement_ && a.revision() <= announcement_->revision()) return false;
  announcement_ = a;
  return true;
}

bool SegmentCollector::add(const msg::SegmentationModel& m) {
  if (model_ && m.dataset_revision() < model_->dataset_revision()) return false;
  if (model_ && m.dataset_revision() == model_->dataset_revision() &&
      m.model_hash() == model_->model_hash()) {
    return false;
  }
  model_ = m;
  return true;
}

bool SegmentCollector::add(const msg::DemoSegments& s) {
  auto it = segments_.find(s.demo_id());
  if (it != segments_.end() && s.dataset_revision() < it->second.dataset_revision()) return false;
  segments_[s.demo_id()] = s;
  return true;
}

bool SegmentCollector::complete() const {
  if (!announcement_ || !model_ || model_->dataset_revision() != announcement_->revision()) {
    return false;
  }
  for (const auto& d : announcement_->demos()) {
    const auto it = segments_.find(d.demo_id());
    if (it == segments_.end() || it->second.dataset_revision() != announcement_->revision() ||
        it->second.model_hash() != model_->model_hash()) {
      return false;
    }
  }
  return !announcement_->demos().empty();
}

TrainedText SegmentCollector::train(const PolicyParams& params) const {
  const RobotModel robot = io::parse_robot(announcement_->robot_description(),
                                           "dataset '" + announcement_->dataset() + "' robot");
  const std::string hash = io::robot_hash(robot);
  if (hash != announcement_->robot_hash()) {
    throw std::invalid_argument("robot description does not match its robot_hash");
  }
  const SegmentationModel model = app::model_from_message(*model_, robot);
  std::vector<SegmentedDemo> demos;
  for (const auto& d : announcement_->demos()) {
    const msg::DemoSegments& m = segments_.at(d.demo_id());
    if (m.sample_count() != d.sample_count()) {
      throw std::invalid_argument("segments of demo '" + d.demo_id() + "' cover " +
                                  std::to_string(m.sample_count()) + " samples, the dataset " +
                                  std::to_string(d.sample_count()));
    }
    demos.push_back(app::segmented_from_message(m, robot.dof()));
  }
  InstructionPolicy policy = train_policy_from_segments(robot, model, demos, params);
  policy.robot_hash = hash;
  TrainedText out;
  out.robot_name = policy.robot_name;
  out.text = io::policy_to_yaml(policy);
  out.content_hash = text_content_hash(out.text);
  out.summary = policy.summary;
  out.policy = std::move(policy);
  out.robot = robot;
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

// ---------------------------------------------------------------------------------------------
// TrainerNode

TrainerNode::TrainerNode(TrainerConfig config)
    : config_(std::move(config)), gate_(config_.publish_gate) {
  if (!config_.params.empty()) params_ = io::load_policy_params(config_.params);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  auto& p = *participant_;
  dataset_in_ = std::make_unique<dds::Reader<msg::DatasetAnnouncementPubSubType>>(
      p, dds::topics::kDataset, dds::qos::latest_reader(kMaxDatasets), 1024);
  model_in_ = std::make_unique<dds::Reader<msg::SegmentationModelPubSubType>>(
      p, dds::topics::kSegmentationModel, dds::qos::latest_reader(kMaxDatasets), 1024);
  segments_in_ = std::make_unique<dds::Reader<msg::DemoSegmentsPubSubType>>(
      p, dds::topics::kSegments, dds::qos::latest_reader(kMaxDemoInstances), 65536);
  model_out_ = std::make_unique<dds::Writer<msg::PolicyModelPubSubType>>(
      p, dds::topics::kPolicyModel, dds::qos::latest_writer());
  status_ = std::make_unique<app::StatusReporter>(p, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  dataset_in_->set_notify(notify);
  model_in_->set_notify(notify);
  segments_in_->set_notify(notify);
  spdlog::info("trainer '{}' on domain {} ({}): model store {}", config_.common.name,
               config_.common.network.domain, dds::to_string(config_.common.network.mode),
               config_.model_store.string());
  const PublishGateConfig& g = config_.publish_gate;
  if (g.enabled) {
    spdlog::info("publish gate: rehearsal in world '{}' on {} placements x {} cycles (seed {}, "
                 "reaction {} s); publish if completion >= {}, cycle ratio <= {}, spills per "
                 "load <= {}, reversals per minute <= {}",
                 g.world, g.placements, g.cycles, g.seed, g.reaction, g.completion,
                 g.max_cycle_ratio, g.max_spills_per_load, g.max_reversals_per_minute);
  } else {
    spdlog::info("publish gate disabled: every stored version is published");
  }
}

TrainerNode::~TrainerNode() {
  dataset_in_.reset();
  model_in_.reset();
  segments_in_.reset();
  model_out_.reset();
  status_.reset();
  participant_.reset();
}

bool TrainerNode::wanted(const std::string& dataset) const {
  return config_.datasets.empty() ||
         std::find(config_.datasets.begin(), config_.datasets.end(), dataset) !=
             config_.datasets.end();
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

bool TrainerNode::gate_and_publish(const app::StoreEntry& entry, const InstructionPolicy& policy,
                                   const RobotModel* robot, const std::string& text) {
  if (!gate_.enabled()) {
    publish(entry, policy.robot_name, text);
    return true;
  }
  auto verdict = verdicts_.find(entry.version);
  if (verdict == verdicts_.end()) {
    ++counters_["rehearsals"];
    const GateResult g = gate_.evaluate(policy, robot, [this] { return stop_requested(); });
    std::string why;
    if (!g.passed) {
      why = "version " + std::to_string(entry.version) + " held back: " + g.reason_text() +
            " (rehearsal on " + std::to_string(config_.publish_gate.placements) + " placements)";
    }
    spdlog::info("version {} rehearsal: {}: {}", entry.version, g.figures_text(),
                 g.passed ? "passed" : "held back");
    verdict = verdicts_.emplace(entry.version, std::make_pair(g.passed, why)).first;
    if (!g.passed) {
      ++counters_["versions_held_back"];
      spdlog::warn("{}", why);
      app::mark_held_back(entry, why);
    }
  }
  if (!verdict->second.first) {
    last_error_ = verdict->second.second;
    return false;
  }
  publish(entry, policy.robot_name, text);
  return true;
}

void TrainerNode::republish_stored() {
  if (!republish_retry_) return;
  republish_retry_ = false;
  while (!republish_candidates_.empty() && !stop_requested()) {
    const app::StoreEntry entry = republish_candidates_.front();
    std::string text;
    std::optional<InstructionPolicy> policy;
    try {
      text = io::read_text_file(entry.path);
      policy = io::parse_policy(text, entry.path.string(), nullptr);
    } catch (const std::exception& e) {
      last_error_ = "stored version " + std::to_string(entry.version) + " unusable: " + e.what();
      spdlog::error("{}", last_error_);
      republish_candidates_.erase(republish_candidates_.begin());
      continue;
    }
    const RobotModel* robot = nullptr;
    if (!gate_.rehearses_without_description(policy->robot_hash)) {
      const auto it = robots_.find(policy->robot_hash);
      if (it == robots_.end()) {
        if (!republish_waiting_logged_) {
          spdlog::info("stored version {} (robot '{}') is republished once a dataset announces "
                       "its robot: the publish gate needs the description to rehearse it",
                       entry.version, policy->robot_name);
          republish_waiting_logged_ = true;
        }
        return;
      }
      robot = &it->second;
    }
    republish_candidates_.erase(republish_candidates_.begin());
    if (gate_and_publish(entry, *policy, robot, text)) {
      republish_candidates_.clear();
      return;
    }
  }
}

void TrainerNode::train_and_publish(const std::string& name, Dataset& d) {
  d.trained_revision = d.collector.revision();
  d.trained_model_hash = d.collector.model_hash();
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const TrainedText trained = d.collector.train(params_);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++counters_["trainings"];
    spdlog::info("dataset '{}' revision {}: trained on {} demos, {} samples, {} segments in "
                 "{:.3f} s",
                 name, d.trained_revision, trained.summary.demos, trained.summary.samples,
                 trained.summary.segments, seconds);
    const auto [entry, written] = store_if_new(config_.model_store, trained.text);
    if (written) {
      ++counters_["versions_stored"];
      spdlog::info("stored version {} as {}", entry.version, entry.path.string());
    } else {
      spdlog::info("unchanged policy: already stored as version {}", entry.version);
    }
    last_error_.clear();
    if (entry.version != published_version_) {
      // A newer version decides; what the start-up republish was still looking at is older.
      republish_candidates_.clear();
      gate_and_publish(entry, trained.policy, &trained.robot, trained.text);
    }
  } catch (const GateStopped&) {
    spdlog::info("stop requested during a rehearsal: the version is stored, not published");
  } catch (const std::exception& e) {
    // The previous version stays published; the error is reported until a training succeeds.
    ++counters_["trainings_failed"];
    last_error_ = "dataset '" + name + "' revision " + std::to_string(d.trained_revision) +
                  ": training failed: " + e.what();
    spdlog::error("{}", last_error_);
  }
}

void TrainerNode::publish_status(msg::ServiceState state) {
  counters_["datasets"] = datasets_.size();
  status_->publish(state, published_version_, counters_, last_error_);
}

void TrainerNode::run() {
  publish_status(msg::SERVICE_STARTING);
  if (config_.republish_newest) {
    const auto entries = app::scan_store(config_.model_store);
    if (gate_.enabled()) {
      republish_candidates_.assign(entries.rbegin(), entries.rend());
      republish_retry_ = true;
    } else if (!entries.empty()) {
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
  const auto status_period = std::chrono::milliseconds(config_.status_period_ms);
  auto next_status = dds::Clock::now();
  while (!stop_requested()) {
    wakeup_.wait(50ms);
    while (auto a = dataset_in_->try_take()) {
      if (wanted(a->dataset()) && datasets_[a->dataset()].collector.announce(*a)) {
        spdlog::info("dataset '{}' revision {}: {} demos announced", a->dataset(), a->revision(),
                     a->demos().size());
        if (!robots_.count(a->robot_hash())) {
          try {
            RobotModel r = io::parse_robot(a->robot_description(),
                                           "dataset '" + a->dataset() + "' robot");
            if (io::robot_hash(r) == a->robot_hash()) {
              robots_.emplace(a->robot_hash(), r);
              republish_retry_ = true;
            }
          } catch (const std::exception&) {
            // training this dataset reports it
          }
        }
      }
    }
    try {
      republish_stored();
    } catch (const GateStopped&) {
      break;
    }
    while (auto m = model_in_->try_take()) {
      if (wanted(m->dataset())) datasets_[m->dataset()].collector.add(*m);
    }
    while (auto s = segments_in_->try_take()) {
      if (!wanted(s->dataset())) continue;
      datasets_[s->dataset()].collector.add(*s);
      ++counters_["segment_messages"];
    }
    for (auto& [name, d] : datasets_) {
      if (!d.collector.complete()) continue;
      if (d.collector.revision() == d.trained_revision &&
          d.collector.model_hash() == d.trained_model_hash) {
        continue;
      }
      if (!config_.retrain && d.trained_revision != 0) continue;
      train_and_publish(name, d);
    }
    const auto now = dds::Clock::now();
    if (now >= next_status) {
      publish_status(last_error_.empty() ? msg::SERVICE_RUNNING : msg::SERVICE_DEGRADED);
      next_status = now + status_period;
    }
  }
  publish_status(msg::SERVICE_STOPPING);
  status_->flush(200ms);
  model_out_->wait_for_acknowledgments(500ms);
}

}  // namespace coteach::trainer
