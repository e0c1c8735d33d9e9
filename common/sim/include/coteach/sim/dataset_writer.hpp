#pragma once
// Writes a simulated dataset in the project's file formats, plus its ground truth.
#include <filesystem>
#include <string>

#include "coteach/sim/scripted_expert.hpp"

namespace coteach::sim {

/// Writes into dir (created if missing), each file atomically (temporary file, then rename):
///  - demo_XXX.csv: time, <joint>.pos, <joint>.vel, ee.x, ee.y, ee.z, ee.pitch (the recorded,
///    noisy data; 9 significant digits);
///  - demo_XXX.labels.csv: time, primitive (true primitive as a digit string), phase (name);
///  - manifest.yaml: robot (robot_relpath, relative to dir, written as given) and per demo its
///    CSV file and object positions [m];
///  - ground_truth.yaml: phases, objects and the ground-truth subgoals (object, phase, mean and
///    stddev [x, y, z, pitch] in the object's frame, count).
/// Output is byte-identical for identical datasets. Throws std::runtime_error naming the path on
/// I/O failure.
void write_dataset(const std::filesystem::path& dir, const SimulatedDataset& dataset,
                   const std::string& robot_relpath);

}  // namespace coteach::sim
