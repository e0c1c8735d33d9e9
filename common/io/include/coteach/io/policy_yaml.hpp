#pragma once
// Trained instruction policies (docs/formats.md, "Policy file"). The text is deterministic byte
// for byte and ends with a content hash, so a policy can be identified, compared and checked for
// corruption by its bytes alone.
#include <filesystem>
#include <string>
#include <string_view>

#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::io {

inline constexpr const char* kPolicySchema = "coteach-policy/2";

/// Complete policy text, ending with the line "content_hash: <hex>\n". Numbers are written in
/// their shortest exact form, so parse_policy reproduces every double bit for bit.
std::string policy_to_yaml(const InstructionPolicy& policy);

/// Writes policy_to_yaml(policy) atomically. Refuses (std::runtime_error) to write a policy that
/// would not load back.
void save_policy(const std::filesystem::path& path, const InstructionPolicy& policy);

/// Parses and validates everything (schema, keys, shapes, numbers, probabilities, content hash).
/// With expected_robot, also requires the policy to have been trained for that robot (joint
/// count and robot_hash). Throws InputError naming source, line and field. With content_hash,
/// also returns the text's content hash (checked against its content_hash line).
InstructionPolicy parse_policy(const std::string& text, const std::string& source_name,
                               const RobotModel* expected_robot,
                               std::string* content_hash = nullptr);

InstructionPolicy load_policy(const std::filesystem::path& path,
                              const RobotModel* expected_robot = nullptr);

/// sha256_hex of the policy text up to (excluding) its content_hash line.
std::string policy_content_hash(const std::string& yaml_text_without_hash_line);

/// The content hash of a complete policy text: policy_content_hash of everything before its
/// final content_hash line (of the whole text when it has none). The one place that finds that
/// line; it does not check the recorded value (parse_policy does).
std::string policy_text_hash(std::string_view text);

}  // namespace coteach::io
