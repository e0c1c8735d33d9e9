#include "dataset_collector.hpp"

#include <algorithm>
#include <stdexcept>

#include "coteach/io/robot_yaml.hpp"

namespace coteach::segmenter {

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

bool DatasetCollector::add(wire::AssembledDemo demo, std::uint64_t revision, std::string* why) {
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

}  // namespace coteach::segmenter
