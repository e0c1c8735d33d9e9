#pragma once
// Training parameters as YAML (docs/config.md): the `params:` section of a policy file and the
// training config file of `coteach train --config` share one schema.
#include <filesystem>
#include <string>

#include "coteach/core/policy.hpp"

namespace coteach::io {

/// Reads a training config file: every key optional (defaults from PolicyParams), unknown keys
/// rejected; throws InputError naming file, line and field.
PolicyParams load_policy_params(const std::filesystem::path& path);
PolicyParams parse_policy_params(const std::string& yaml_text, const std::string& source_name);

/// Complete config text for these parameters (every key), readable by load_policy_params.
std::string policy_params_to_yaml(const PolicyParams& params);

/// Range checks for parameters that did not come from a file (command-line flags); throws
/// InputError(source, 0, field, message), e.g. field "segmentation.eta".
void validate_policy_params(const PolicyParams& params, const std::string& source_name);

}  // namespace coteach::io
