#pragma once
// `coteach rehearse`: the built-in pure follower. Its sticks are the instructed deflections,
// acted on `reaction` seconds late, and nothing else; it works a simulated plant in novel task
// placements. What it achieves is what the instructions alone achieve (docs/study.md,
// "Rehearsal"). Pure C++, deterministic, one thread.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/world.hpp"

namespace coteach::study {

struct RehearsalConfig {
  std::size_t placements = 100;   ///< novel task placements, one session each
  std::size_t cycles = 3;         ///< truck-loading cycles asked per placement
  double reaction = 0.04;         ///< [s] the follower acts on the instruction this late (>= 1 sample)
  std::uint64_t seed = 1;         ///< placements and sensor noise
  double max_cycle_time = 120.0;  ///< [s] a cycle without a dump by then ends the session
  double velocity_noise = 0.02;   ///< [rad/s] sensor noise on the velocities the Instructor sees
  double reversal_window = 0.5;   ///< [s] A -> B -> A within this counts as a reversal
  std::string pattern = "iso";    ///< control pattern of the sticks
};

/// What one placement gave.
struct PlacementResult {
  std::size_t cycles_done = 0;
  double duration = 0.0;        ///< [s] simulated
  std::size_t pickups = 0;      ///< loads taken from the pile
  std::size_t dumps = 0;
  std::size_t spills = 0;
  std::size_t changes = 0;      ///< instruction changes
  std::size_t reversals = 0;    ///< A -> B -> A within the reversal window
  double longest_still = 0.0;   ///< [s] longest time the machine stood still
};

struct RehearsalResult {
  RehearsalConfig config;
  std::vector<PlacementResult> placements;
  std::size_t cycles_asked = 0;
  std::size_t cycles_done = 0;
  double completion = 0.0;          ///< cycles_done / cycles_asked
  double mean_cycle_time = 0.0;     ///< [s] over completed cycles (NaN when none)
  double expert_cycle_time = 0.0;   ///< [s] reference: mean cycle of the demonstrations (NaN: none)
  double cycle_ratio = 0.0;         ///< mean_cycle_time / expert_cycle_time
  std::size_t pickups = 0, dumps = 0, spills = 0;
  double spills_per_load = 0.0;     ///< spills / pickups
  double dump_height = 0.0;         ///< [m] mean over dumps (NaN when none)
  double changes_per_minute = 0.0;  ///< instruction changes per minute of simulated time
  double reversals_per_minute = 0.0;
  double longest_still = 0.0;       ///< [s] longest stand-still over all placements
  double longest_expert_hold = 0.0; ///< [s] longest hold in the demonstrations (policy edges)
  double simulated_time = 0.0;      ///< [s]
};

/// Recorded demonstrations judged by the world's task rules: the follower's reference.
struct DemoReference {
  double cycle_time = 0.0;  ///< [s] mean cycle (NaN when no demo dumps)
  std::size_t pickups = 0, dumps = 0, spills = 0;
  double spills_per_load = 0.0;  ///< spills / pickups (NaN when nothing was picked up)
};

/// Judges recorded demonstrations by the world's task rules. The first cycle runs from the
/// demo's start to its first dump, the others from dump to dump, so a spilled load's time counts
/// in the cycle that ends with the next dump. Demos need objects named "pile" and "truck".
DemoReference judge_demos(const sim::World& world, std::span<const Demonstration> demos,
                          const std::string& pattern);

/// judge_demos(...).cycle_time.
double demo_cycle_time(const sim::World& world, std::span<const Demonstration> demos,
                       const std::string& pattern);

/// One sample of a rehearsal, for traces.
struct RehearsalSample {
  std::size_t placement = 0;
  double time = 0.0;                 ///< [s] since the placement started
  const Eigen::VectorXd* position = nullptr;  ///< [rad] plant joint positions
  const std::vector<double>* sticks = nullptr;  ///< deflections applied on this step
  const Instruction* instruction = nullptr;     ///< answer to this sample
  sim::PlantEvent event = sim::PlantEvent::kNone;
};

/// Runs every placement. progress(done, total) after each; trace (optional) on every sample.
/// Depends only on its inputs.
RehearsalResult rehearse(const InstructionPolicy& policy, const sim::World& world,
                         const RehearsalConfig& config,
                         double expert_cycle_time,
                         const std::function<void(std::size_t, std::size_t)>& progress = {},
                         const std::function<void(const RehearsalSample&)>& trace = {});

/// Counts A -> B -> A reversals: instruction `changes` as (time [s], new primitive) in time order,
/// starting from `initial`; a change back to the primitive given before the last one, within
/// `window` [s] of the last change, is one reversal.
std::size_t count_reversals(PrimitiveCode initial,
                            std::span<const std::pair<double, PrimitiveCode>> changes,
                            double window);

}  // namespace coteach::study
