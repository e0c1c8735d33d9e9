#pragma once
// Robot description files (docs/formats.md, "Robot description").
#include <filesystem>
#include <string>

#include "coteach/core/robot.hpp"

namespace coteach::io {

/// Reads and validates a robot description; throws InputError naming file, line and field.
RobotModel load_robot(const std::filesystem::path& path);

/// Same, from text; source_name is used in error messages.
RobotModel parse_robot(const std::string& yaml_text, const std::string& source_name);

/// Canonical YAML: fixed key order, numbers in their shortest exact form. Deterministic, and
/// parse_robot(robot_to_yaml(r)) == r.
std::string robot_to_yaml(const RobotModel& robot);

/// sha256_hex(robot_to_yaml(robot)): identifies the robot a policy was trained for, independent
/// of comments and formatting in the file it was loaded from.
std::string robot_hash(const RobotModel& robot);

}  // namespace coteach::io
