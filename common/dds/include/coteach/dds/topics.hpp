#pragma once
// Typed topic constants, one per row of the topic table (topic_table.hpp): the
// constant pairs the topic with its generated type, so a reader or writer built
// from it cannot get the name, type or QoS wrong. docs/topics.md describes each
// topic.
#include "coteach/dds/topic_table.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/SegmentsPubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"

namespace coteach::dds {

/// A row of the topic table bound to its generated PubSubType.
template <class PubSubType>
struct Topic {
  TopicId id;
  const TopicSpec &spec() const { return topic_spec(id); }
  const char *name() const { return spec().name; }
};

namespace topics {

inline constexpr Topic<msg::RobotStatePubSubType> kLiveState{TopicId::kLiveState};
inline constexpr Topic<msg::DemoEventPubSubType> kDemoState{TopicId::kDemoState};
inline constexpr Topic<msg::DatasetAnnouncementPubSubType> kDataset{TopicId::kDataset};
inline constexpr Topic<msg::DemoEventPubSubType> kDatasetDemo{TopicId::kDatasetDemo};
inline constexpr Topic<msg::DatasetRequestPubSubType> kDatasetRequest{TopicId::kDatasetRequest};
inline constexpr Topic<msg::TaskConfigPubSubType> kTaskConfig{TopicId::kTaskConfig};
inline constexpr Topic<msg::SegmentationModelPubSubType> kSegmentationModel{
    TopicId::kSegmentationModel};
inline constexpr Topic<msg::DemoSegmentsPubSubType> kSegments{TopicId::kSegments};
inline constexpr Topic<msg::PolicyModelPubSubType> kPolicyModel{TopicId::kPolicyModel};
inline constexpr Topic<msg::PolicyCommandPubSubType> kPolicyCommand{TopicId::kPolicyCommand};
inline constexpr Topic<msg::InstructionPubSubType> kInstruction{TopicId::kInstruction};
inline constexpr Topic<msg::JoystickInputPubSubType> kJoystick{TopicId::kJoystick};
inline constexpr Topic<msg::ServiceStatusPubSubType> kStatus{TopicId::kStatus};

}  // namespace topics
}  // namespace coteach::dds
