#pragma once
// The parameter block shared by policy files and training config files.
#include <string>

#include "coteach/core/policy.hpp"
#include "yaml_util.hpp"

namespace coteach::io::detail {

/// Appends the parameter keys at `indent` spaces.
void write_params(std::string& out, const PolicyParams& params, int indent);

/// Reads a parameter map. require_all: every key must be present (policy files); otherwise
/// missing keys keep their defaults (config files). Unknown keys are always rejected.
PolicyParams read_params(const Reader& r, const Node& map, bool require_all);

}  // namespace coteach::io::detail
