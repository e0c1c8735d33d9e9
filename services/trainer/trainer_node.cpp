#include "trainer_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/wire/serving.hpp"

namespace coteach::trainer {

using namespace std::chrono_literals;

TrainerNode::TrainerNode(TrainerConfig config)
    : config_(std::move(config)), gate_(config_.publish_gate) {
  if (!config_.params.empty()) params_ = io::load_policy_params(config_.params);
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name,
                                                  dds::Role::kTrainer);
  auto& p = *participant_;
  dataset_in_ = std::make_unique<dds::Reader<msg::DatasetAnnouncementPubSubType>>(
      p, dds::topics::kDataset, 1024);
  segmentation_in_ = std::make_unique<dds::Reader<msg::SegmentationModelPubSubType>>(
      p, dds::topics::kSegmentationModel, 1024);
  segments_in_ = std::make_unique<dds::Reader<msg::DemoSegmentsPubSubType>>(
      p, dds::topics::kSegments, 65536);
  policy_out_ = std::make_unique<dds::Writer<msg::PolicyModelPubSubType>>(
      p, dds::topics::kPolicyModel);
  app::ServiceLoopOptions loop;
  loop.status_period = std::chrono::milliseconds(config_.status_period_ms);
  loop_ = std::make_unique<app::ServiceLoop>(p, config_.common.name, loop);
  dataset_in_->set_notify(loop_->notifier());
  segmentation_in_->set_notify(loop_->notifier());
  segments_in_->set_notify(loop_->notifier());
  spdlog::info("trainer '{}' on domain {} ({}): policy store {}", config_.common.name,
               config_.common.network.domain, dds::to_string(config_.common.network.mode),
               config_.model_store.string());
  spdlog::info("{}", gate_.describe());
}

TrainerNode::~TrainerNode() {
  dataset_in_.reset();
  segmentation_in_.reset();
  segments_in_.reset();
  policy_out_.reset();
  loop_.reset();
  participant_.reset();
}

void TrainerNode::publish(const app::StoreEntry& entry, const std::string& robot_name,
                          const std::string& text) {
  const msg::PolicyModel m =
      wire::policy_message(robot_name, entry.version, text, config_.common.name, app::wall_time());
  if (!policy_out_->write_reliably(m, 5s)) {
    loop_->error("version " + std::to_string(entry.version) + " not accepted by DDS");
    return;
  }
  published_version_ = entry.version;
  loop_->set_policy_version(published_version_);
  ++loop_->counter("versions_published");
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
    ++loop_->counter("rehearsals");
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
      ++loop_->counter("versions_held_back");
      spdlog::warn("{}", why);
      app::mark_held_back(entry, why);
    }
  }
  if (!verdict->second.first) {
    loop_->set_error(verdict->second.second);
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
      text = io::read_text_file(entry.path, io::InputKind::kPolicy);
      policy = io::parse_policy(text, entry.path.string(), nullptr);
    } catch (const std::exception& e) {
      loop_->error("stored version " + std::to_string(entry.version) + " unusable: " + e.what());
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
    ++loop_->counter("trainings");
    spdlog::info("dataset '{}' revision {}: trained on {} demos, {} samples, {} segments in "
                 "{:.3f} s",
                 name, d.trained_revision, trained.summary.demos, trained.summary.samples,
                 trained.summary.segments, seconds);
    const auto [entry, written] = store_if_new(config_.model_store, trained.text);
    if (written) {
      ++loop_->counter("versions_stored");
      spdlog::info("stored version {} as {}", entry.version, entry.path.string());
    } else {
      spdlog::info("unchanged policy: already stored as version {}", entry.version);
    }
    loop_->clear_error();
    if (entry.version != published_version_) {
      // A newer version decides; what the start-up republish was still looking at is older.
      republish_candidates_.clear();
      gate_and_publish(entry, trained.policy, &trained.robot, trained.text);
    }
  } catch (const GateStopped&) {
    spdlog::info("stop requested during a rehearsal: the version is stored, not published");
  } catch (const std::exception& e) {
    // The previous version stays published; the error is reported until a training succeeds.
    ++loop_->counter("trainings_failed");
    loop_->error("dataset '" + name + "' revision " + std::to_string(d.trained_revision) +
                 ": training failed: " + e.what());
  }
}

void TrainerNode::run() {
  loop_->publish(msg::SERVICE_STARTING);
  if (config_.republish_newest) {
    const auto entries = app::scan_store(config_.model_store);
    if (gate_.enabled()) {
      republish_candidates_.assign(entries.rbegin(), entries.rend());
      republish_retry_ = true;
    } else if (!entries.empty()) {
      try {
        const std::string text = io::read_text_file(entries.back().path, io::InputKind::kPolicy);
        const InstructionPolicy p = io::parse_policy(text, entries.back().path.string(), nullptr);
        publish(entries.back(), p.robot_name, text);
      } catch (const std::exception& e) {
        loop_->error(std::string("newest stored version unusable: ") + e.what());
      }
    }
  }
  loop_->run([this] { return stop_requested() || gate_stopped_; }, 50ms,
             [this](dds::Clock::time_point) { step(); });
  policy_out_->wait_for_acknowledgments(500ms);
}

void TrainerNode::step() {
  while (auto a = dataset_in_->try_take()) {
    if (app::selects(config_.datasets, a->dataset()) &&
        datasets_[a->dataset()].collector.announce(*a)) {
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
    gate_stopped_ = true;
    return;
  }
  while (auto m = segmentation_in_->try_take()) {
    if (app::selects(config_.datasets, m->dataset())) datasets_[m->dataset()].collector.add(*m);
  }
  while (auto s = segments_in_->try_take()) {
    if (!app::selects(config_.datasets, s->dataset())) continue;
    datasets_[s->dataset()].collector.add(*s);
    ++loop_->counter("segment_messages");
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
  loop_->counter("datasets") = datasets_.size();
}

}  // namespace coteach::trainer
