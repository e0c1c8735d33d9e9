#pragma once
// Wire forms of the training data (docs/topics.md): segmentation model, a demo's segments and a
// dataset's announcement, and back. Pure C++ on the message types (no DDS entities). Every
// number crosses the wire as an IEEE double, so the receiver computes bit for bit what the
// sender would have.
#include <string>
#include <vector>

#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/core/segmentation.hpp"
#include "coteach/msg/Dataset.h"
#include "coteach/msg/Segments.h"

namespace coteach::wire {

std::vector<msg::TaskObject> objects_message(const std::vector<TaskObject>& objects);
std::vector<TaskObject> objects_from_message(const std::vector<msg::TaskObject>& objects);

/// sha256 of the model's parameters and numbers in shortest round-trip text: equal models have
/// equal hashes, on any machine.
std::string segmentation_model_hash(const SegmentationModel& model);

msg::SegmentationModel model_message(const SegmentationModel& model, const RobotModel& robot,
                                     const std::string& dataset, std::uint64_t dataset_revision,
                                     std::uint64_t revision);
/// Throws std::invalid_argument when the message does not fit the robot (joint count, names),
/// or its hash does not match its numbers.
SegmentationModel model_from_message(const msg::SegmentationModel& m, const RobotModel& robot);

msg::DemoSegments segments_message(const SegmentedDemo& demo, std::size_t dof,
                                   const std::string& dataset, std::uint64_t dataset_revision,
                                   std::uint64_t revision, const std::string& model_hash,
                                   std::size_t demo_index);
/// Throws std::invalid_argument for a message that is not a consistent segmentation of a demo
/// of a dof-joint robot (primitive strings, vector sizes, sample ranges).
SegmentedDemo segmented_from_message(const msg::DemoSegments& m, std::size_t dof);

}  // namespace coteach::wire
