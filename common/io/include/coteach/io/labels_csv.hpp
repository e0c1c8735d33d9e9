#pragma once
// Per-sample primitive labels (ground truth or hand labels) for calibration and evaluation:
// CSV with columns `time` [s] and `primitive` (digit string); other columns are ignored.
#include <filesystem>
#include <vector>

#include "coteach/core/primitive.hpp"

namespace coteach::io {

/// Reads labels for a recording with the given sample times: one row per sample, the same times
/// (to 1e-6 s), primitives of `dof` digits. Throws InputError naming file, line and field.
std::vector<PrimitiveCode> load_labels_csv(const std::filesystem::path& path, std::size_t dof,
                                           const std::vector<double>& time);

}  // namespace coteach::io
