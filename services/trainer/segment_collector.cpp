#include "segment_collector.hpp"

#include "coteach/wire/training.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/text_file.hpp"

namespace coteach::trainer {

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
  const SegmentationModel model = wire::model_from_message(*model_, robot);
  std::vector<SegmentedDemo> demos;
  for (const auto& d : announcement_->demos()) {
    const msg::DemoSegments& m = segments_.at(d.demo_id());
    if (m.sample_count() != d.sample_count()) {
      throw std::invalid_argument("segments of demo '" + d.demo_id() + "' cover " +
                                  std::to_string(m.sample_count()) + " samples, the dataset " +
                                  std::to_string(d.sample_count()));
    }
    demos.push_back(wire::segmented_from_message(m, robot.dof()));
  }
  InstructionPolicy policy = train_policy_from_segments(robot, model, demos, params);
  policy.robot_hash = hash;
  TrainedText out;
  out.robot_name = policy.robot_name;
  out.text = io::policy_to_yaml(policy);
  out.content_hash = io::policy_text_hash(out.text);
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
      newest = io::read_text_file(entries.back().path, io::InputKind::kPolicy);
    } catch (const io::InputError&) {
      newest.clear();  // unreadable: store the new version after it
    }
    if (!newest.empty() && io::policy_text_hash(newest) == io::policy_text_hash(text)) {
      return {entries.back(), false};
    }
  }
  return {app::store_new_version(store, text), true};
}

}  // namespace coteach::trainer
