#pragma once
// Subcommands of the offline `coteach` command. Each returns the process exit code; bad input
// surfaces as coteach::io::InputError (exit 2), anything else as std::exception (exit 1).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "coteach/core/policy.hpp"

namespace coteach::cli {

// Bounds on counts from the command line, so that a typo cannot run for hours (docs/cli.md).
inline constexpr long kMaxSimulatedDemos = 1000;
inline constexpr long kMaxSimulatedCycles = 100;
inline constexpr double kMaxCalibrationDuration = 10.0;  ///< [s] largest --duration-grid value
inline constexpr std::size_t kMaxGridValues = 100;       ///< values per calibration grid

/// Writes an output file atomically (a character device or FIFO is written to in place), after
/// refusing a path that is one of the run's own inputs (io::refuse_overwriting_input: exit 2
/// naming the option).
void write_output(const std::filesystem::path& path, std::string_view content,
                  const std::string& option);

struct SimulateArgs {
  std::size_t demos = 6;
  std::uint64_t seed = 1;
  std::size_t cycles = 5;
  double position_noise = 0.002;  ///< [rad]
  double velocity_noise = 0.02;   ///< [rad/s]
  std::filesystem::path robot;    ///< robot description (default: config/robots/excavator.yaml)
  std::string world = "excavator";  ///< simulated world (coteach/sim/world.hpp, docs/worlds.md)
  std::filesystem::path out;
};
int simulate(const SimulateArgs& args);

/// Overrides on top of the defaults or a --config file, from command-line flags.
struct ParamOverrides {
  std::optional<std::filesystem::path> config;
  std::optional<double> eta, min_duration, lambda, pitch_weight, smoothing;
  std::optional<std::string> class_fit;  ///< "kmeans", "em" or "auto" (checked by the flag)
  std::optional<std::string> subgoals;   ///< train: "dpmirl" or "bnirl" (checked by the flag)
};
PolicyParams resolve_params(const ParamOverrides& o);

int segment(const std::filesystem::path& manifest, const std::filesystem::path& out,
            const ParamOverrides& params);
int train(const std::filesystem::path& manifest, const std::filesystem::path& out,
          const ParamOverrides& params);
int instruct(const std::filesystem::path& policy, const std::filesystem::path& manifest,
             const std::string& pattern, const std::optional<std::filesystem::path>& out);
int evaluate(const std::filesystem::path& policy, const std::filesystem::path& manifest, bool json);
int inspect(const std::filesystem::path& policy, bool json);

struct CalibrateArgs {
  std::filesystem::path manifest;
  std::string labels_suffix = ".labels.csv";  ///< label file = CSV stem + suffix, beside it
  std::vector<double> eta_grid;               ///< empty: 0.05, 0.10, ..., 0.95
  std::vector<double> duration_grid;          ///< empty: 0, 0.04, ..., 0.40 s
  std::size_t tolerance = 2;                  ///< samples
  bool json = false;
  std::optional<std::filesystem::path> out;   ///< write the chosen parameters as a config file
  ParamOverrides params;
};
int calibrate(const CalibrateArgs& args);

/// config/ of the installation: $COTEACH_CONFIG_DIR, else the source tree's config/.
std::filesystem::path config_dir();

}  // namespace coteach::cli
