#pragma once
// The trainer's publish gate: a stored policy version reaches the policy servers only if a pure
// follower of its instructions (study::rehearse, docs/study.md "Rehearsal") loads the truck in a
// simulated world well enough. Pure C++, no DDS: the trainer's run thread calls it after storing
// a version; unit tests call it directly.
//
// Threading: one thread at a time (it caches the world and the experts' reference per robot).
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coteach/app/config.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/sim/world.hpp"

namespace coteach::trainer {

/// The `publish_gate` section of the trainer's configuration (docs/config.md).
struct PublishGateConfig {
  bool enabled = true;               ///< false: every stored version is published
  std::string world = "excavator";   ///< simulated world of the rehearsal (docs/worlds.md)
  int placements = 20;               ///< novel task placements
  int cycles = 3;                    ///< truck-loading cycles asked per placement
  double reaction = 0.04;            ///< [s] the follower acts on each instruction this late
  std::uint64_t seed = 1;            ///< placements and sensor noise
  double completion = 0.9;           ///< minimum cycles done / cycles asked
  double max_cycle_ratio = 1.5;      ///< maximum mean cycle / experts' mean cycle
  double max_spills_per_load = 0.1;  ///< maximum spills / loads taken
  double max_reversals_per_minute = 1.0;  ///< maximum A -> B -> A instruction reversals per min
};

/// Reads the keys of a `publish_gate` mapping into out and validates them; throws io::InputError
/// (file, line, field) for a wrong type, an unknown world or a value out of range. Unknown keys
/// are left to the caller's finish().
void read_publish_gate(app::ConfigMap& section, PublishGateConfig& out);

/// What the rehearsal measured.
struct GateFigures {
  std::string world;                 ///< world the rehearsal ran in
  std::size_t placements = 0;
  std::size_t cycles_asked = 0;
  std::size_t cycles_done = 0;
  double completion = 0.0;           ///< cycles_done / cycles_asked
  double mean_cycle_time = 0.0;      ///< [s] NaN when no cycle was completed
  double expert_cycle_time = 0.0;    ///< [s] reference: the world's expert demonstrations
  double cycle_ratio = 0.0;          ///< NaN when no cycle was completed
  std::size_t loads = 0;
  std::size_t spills = 0;
  double spills_per_load = 0.0;
  double reversals_per_minute = 0.0;
  double longest_still = 0.0;        ///< [s]
  double seconds = 0.0;              ///< [s] wall time of the evaluation
};

struct GateResult {
  bool passed = false;
  bool rehearsed = false;            ///< false: the rehearsal could not run (reasons say why)
  std::vector<std::string> reasons;  ///< each failed threshold with the measured figure
  GateFigures figures;

  /// "completion 0.42 < 0.9; ..." (empty when passed).
  std::string reason_text() const;
  /// One line of every figure, for the log.
  std::string figures_text() const;
};

/// Thrown out of evaluate() when its stop predicate turns true between two placements.
struct GateStopped : std::runtime_error {
  GateStopped() : std::runtime_error("publish gate: stop requested") {}
};

class PublishGate {
 public:
  /// Throws std::invalid_argument for an unknown world (read_publish_gate reports it first).
  explicit PublishGate(PublishGateConfig config);
  ~PublishGate();
  PublishGate(PublishGate&&) noexcept;
  PublishGate& operator=(PublishGate&&) noexcept;

  const PublishGateConfig& config() const { return config_; }
  bool enabled() const { return config_.enabled; }
  /// One line for the log: the rehearsal and its thresholds, or that the gate is off.
  std::string describe() const;
  /// True when robot_hash names the world's own robot (evaluate needs no description).
  bool rehearses_without_description(const std::string& robot_hash) const {
    return robot_hash == named_hash_;
  }

  /// Rehearses policy and checks every threshold. robot: the description the policy was
  /// trained for; null = the world's own robot, which the policy's robot_hash must name. The
  /// world's robot is used when robot has its hash; another excavator-like robot in the
  /// "excavator" world gets sim::truck_loading_world(robot); anything else fails with the reason
  /// (no exception). stop (optional) is asked between placements; true throws GateStopped.
  /// With enabled = false, passes without rehearsing.
  GateResult evaluate(const InstructionPolicy& policy, const RobotModel* robot = nullptr,
                      const std::function<bool()>& stop = {});

 private:
  std::vector<std::string> misses(const GateFigures& figures) const;
  struct Prepared {
    std::unique_ptr<sim::World> own;   ///< truck_loading_world(robot), when not the named world
    const sim::World* world = nullptr;
    double expert_cycle_time = 0.0;
  };
  /// The world for this robot and the experts' reference cycle (cached per robot hash).
  const Prepared& prepare(const std::string& robot_hash, const RobotModel* robot);

  PublishGateConfig config_;
  const sim::World* named_ = nullptr;
  std::string named_hash_;
  std::map<std::string, Prepared> prepared_;  // per robot hash
};

}  // namespace coteach::trainer
