#pragma once
// The simulated teaching study (docs/study.md): simulated novices in three groups (no GUI,
// circles, bars) load a truck in fresh random configurations while the policy server's
// Instructor runs in process on every 25 Hz sample.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/sim/novice.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/study/metrics.hpp"

namespace coteach::study {

enum class Group { kNone = 0, kCircles = 1, kBars = 2 };
inline constexpr int kGroups = 3;
const char* group_name(Group g);  ///< "none", "circles", "bars"

/// Everything the study needs besides the robot and the policy (config/study.yaml).
struct StudyConfig {
  std::size_t participants = 113;
  std::uint64_t seed = 1;
  std::size_t cycles = 3;            ///< truck-loading cycles of the guided (training) session
  std::size_t retention_cycles = 3;  ///< cycles of the unguided retention session; 0 = none
  double max_cycle_time = 120.0;     ///< [s] a cycle without a dump by then ends the session
  double velocity_noise = 0.02;      ///< [rad/s] sensor noise on the velocities the Instructor sees
  double dead_zone = 0.05;           ///< stick deflection below which an axis counts as released
  std::string pattern = "iso";       ///< control pattern of the sticks
  std::size_t demos = 6;             ///< expert demonstrations to train the policy on
  std::size_t demo_cycles = 5;       ///< cycles per demonstration
  std::uint64_t demo_seed = 1;       ///< seed of the expert demonstrations
  sim::PlantParams plant;
  sim::NoviceParams novice;
};

struct CycleRow {
  std::size_t participant = 0;
  Group group = Group::kNone;
  bool retention = false;  ///< false: training session (guided unless group none)
  std::size_t cycle = 0;   ///< from 1
  double timestamp = 0.0;  ///< [s] study clock at the cycle's end (sessions laid end to end)
  CycleMetrics metrics;
};

struct ParticipantResult {
  std::size_t id = 0;
  Group group = Group::kNone;
  sim::NoviceProfile profile;
  SessionMetrics training;
  SessionMetrics retention;        ///< cycles == 0 when no retention session ran
  std::size_t beliefs_before = 0;  ///< joints whose stick the novice believed right at the start
  std::size_t beliefs_after = 0;   ///< ... after the training session
  double region_fraction = 0.0;    ///< training samples whose pose was inside a subgoal region
  double match_fraction = 0.0;     ///< training samples with Instruction::operator_matches
};

struct StudyResult {
  StudyConfig config;
  std::vector<ParticipantResult> participants;
  std::vector<CycleRow> cycles;
  double simulated_time = 0.0;  ///< [s] total of all sessions
  std::size_t samples = 0;      ///< 25 Hz samples simulated
};

/// A fresh random truck-loading configuration: the placement and start pose of a one-cycle
/// scripted demo with this seed (same distribution and feasibility checks as the experts').
sim::TruckTask draw_task(const RobotModel& robot, std::uint64_t seed);

/// Balanced random assignment: floor(N/3) or ceil(N/3) per group, shuffled with the seed.
std::vector<Group> assign_groups(std::size_t participants, std::uint64_t seed);

/// Expert demos -> policy (robot_hash left empty; the caller sets it).
InstructionPolicy train_study_policy(const RobotModel& robot, const StudyConfig& config);

/// Runs every participant. progress(done, total) is called after each participant.
/// Deterministic: depends only on robot, policy and config.
StudyResult run_study(const RobotModel& robot, const InstructionPolicy& policy,
                      const StudyConfig& config,
                      const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace coteach::study
