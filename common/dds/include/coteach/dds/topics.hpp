#pragma once
// Topic names (ROS 2 mapping: "rt/" + the ROS topic name). docs/topics.md describes each.
namespace coteach::dds::topics {

inline constexpr const char* kLiveState = "rt/coteach/state/live";          // RobotState
inline constexpr const char* kDemoState = "rt/coteach/state/demo";          // DemoEvent (robots)
inline constexpr const char* kDataset = "rt/coteach/dataset";               // DatasetAnnouncement
inline constexpr const char* kDatasetDemo = "rt/coteach/dataset/demo";      // DemoEvent (ingest)
inline constexpr const char* kDatasetRequest = "rt/coteach/dataset/request";  // DatasetRequest
inline constexpr const char* kTaskConfig = "rt/coteach/task_config";        // TaskConfig
inline constexpr const char* kPolicyModel = "rt/coteach/policy/model";      // PolicyModel
inline constexpr const char* kPolicyCommand = "rt/coteach/policy/command";  // PolicyCommand
inline constexpr const char* kInstruction = "rt/coteach/instruction";       // Instruction
inline constexpr const char* kJoystick = "rt/coteach/joystick";             // JoystickInput
inline constexpr const char* kStatus = "rt/coteach/status";                 // ServiceStatus
inline constexpr const char* kSegmentationModel =
    "rt/coteach/segmentation/model";                                         // SegmentationModel
inline constexpr const char* kSegments = "rt/coteach/segmentation/segments";  // DemoSegments

// Instance limits both ends of a topic must agree on (the latest_* recipes' max_instances).
inline constexpr int kMaxDatasets = 256;        // kDataset, kSegmentationModel: one per dataset
inline constexpr int kMaxDemoInstances = 8192;  // kSegments: one per (dataset, demo)

}  // namespace coteach::dds::topics
