#pragma once
// What the trainer holds of one dataset between messages (announcement, segmentation model,
// every demo's segments), and training from it once complete. Pure bookkeeping on the message
// types (no DDS entities); one thread.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "coteach/app/policy_store.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/msg/Dataset.h"
#include "coteach/msg/Segments.h"

namespace coteach::trainer {

/// A trained policy as the text of a policy file.
struct TrainedText {
  InstructionPolicy policy;  ///< what text holds, for the publish gate
  RobotModel robot;          ///< the announced robot it was trained for
  std::string robot_name;
  std::string text;
  std::string content_hash;
  TrainingSummary summary;
};

/// What the trainer holds of one dataset; pure bookkeeping on the messages (no DDS).
class SegmentCollector {
 public:
  /// Each keeps the newest message (by revision) and returns true if it changed what is held.
  bool announce(const msg::DatasetAnnouncement& a);
  bool add(const msg::SegmentationModel& m);
  bool add(const msg::DemoSegments& s);
  /// Model and every announced demo's segments of the current revision, all from that model.
  bool complete() const;
  std::uint64_t revision() const { return announcement_ ? announcement_->revision() : 0; }
  std::string model_hash() const { return model_ ? model_->model_hash() : std::string(); }
  std::size_t segments_held() const { return segments_.size(); }
  /// Trains from what is held (complete() must be true). Throws std::invalid_argument for data
  /// that does not fit the announced robot.
  TrainedText train(const PolicyParams& params) const;

 private:
  std::optional<msg::DatasetAnnouncement> announcement_;
  std::optional<msg::SegmentationModel> model_;
  std::map<std::string, msg::DemoSegments> segments_;  // per demo id
};

/// Stores text as a new version unless the newest stored version has the same content (training
/// is deterministic: unchanged data must not produce a new version). Returns the entry that
/// holds this content and whether it was written now.
std::pair<app::StoreEntry, bool> store_if_new(const std::filesystem::path& store,
                                              const std::string& text);

}  // namespace coteach::trainer
