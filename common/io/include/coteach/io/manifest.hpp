#pragma once
// Dataset manifests (docs/formats.md, "Dataset manifest"): a robot and a list of demonstration
// CSV files with the task configuration of each.
#include <filesystem>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::io {

struct ManifestDemo {
  /// load_manifest: resolved against the manifest's directory. manifest_to_yaml: written as
  /// given, so pass it relative to the manifest's directory.
  std::filesystem::path file;
  std::vector<TaskObject> objects;  ///< in this entry's document order
  int line = 0;                     ///< line of the entry in the manifest (0 = not from a file)
};

struct Manifest {
  std::filesystem::path path;        ///< the manifest file as given
  std::filesystem::path robot_path;  ///< resolved against the manifest's directory
  int robot_line = 0;                ///< line of the robot key, for errors about that file
  std::vector<ManifestDemo> demos;
};

/// Reads and validates the manifest (not the files it names). Every demo must name the same set
/// of objects. Throws InputError naming manifest line and field.
Manifest load_manifest(const std::filesystem::path& path);

struct Dataset {
  Manifest manifest;
  RobotModel robot;
  std::vector<Demonstration> demos;       ///< manifest order, objects in object_names order
  std::vector<std::string> object_names;  ///< the first demo's key order
};

/// Loads the manifest, the robot and every demonstration CSV.
Dataset load_dataset(const std::filesystem::path& manifest);

/// Deterministic manifest text for writers; robot_relpath relative to the manifest's directory.
std::string manifest_to_yaml(const std::string& robot_relpath,
                             const std::vector<ManifestDemo>& demos);

}  // namespace coteach::io
