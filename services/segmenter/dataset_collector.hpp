#pragma once
// What the segmenter holds of one dataset between messages: the announcement of its current
// revision and each complete demo of it. Pure bookkeeping (no DDS entities); one thread.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coteach/wire/demo_stream.hpp"
#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/msg/Dataset.h"

namespace coteach::segmenter {

/// What the segmenter holds of one dataset. Pure bookkeeping (no DDS); one thread.
class DatasetCollector {
 public:
  /// A newer revision replaces the older one (its demos are dropped); returns true if taken.
  bool announce(const msg::DatasetAnnouncement& a);
  /// Keeps a complete demo of the current revision; returns false (and why) otherwise.
  bool add(wire::AssembledDemo demo, std::uint64_t revision, std::string* why);
  bool has_announcement() const { return announcement_.has_value(); }
  const msg::DatasetAnnouncement& announcement() const { return *announcement_; }
  const RobotModel& robot() const { return robot_; }
  std::vector<std::string> missing() const;
  bool complete() const { return has_announcement() && missing().empty(); }
  /// Moves the demos out, in announcement order (only when complete()); holds none afterwards.
  std::vector<Demonstration> take_demos();

 private:
  std::optional<msg::DatasetAnnouncement> announcement_;
  RobotModel robot_;
  std::map<std::string, Demonstration> demos_;
};

}  // namespace coteach::segmenter
