#pragma once
// Wire forms of what a policy server is fed (docs/topics.md): a policy version and a robot's
// task configuration. The one place these messages are built; pure C++ on the message types.
#include <cstdint>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/msg/PolicyModel.h"
#include "coteach/msg/TaskConfig.h"

namespace coteach::wire {

/// Version `version` of the policy `text` (docs/formats.md) for robot `robot_name`, with its
/// content hash (io::policy_text_hash); `stamp` [s since the Unix epoch].
msg::PolicyModel policy_message(const std::string& robot_name, std::uint64_t version,
                                const std::string& text, const std::string& producer,
                                double stamp);

/// Revision `revision` of robot `robot_id`'s task: its objects [m, robot base frame];
/// `stamp` [s since the Unix epoch].
msg::TaskConfig task_message(const std::string& robot_id, std::uint64_t revision,
                             const std::vector<TaskObject>& objects, double stamp);

}  // namespace coteach::wire
