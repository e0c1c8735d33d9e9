#pragma once
// A simulated novice excavator operator (docs/study.md, "The simulated novice").
//
// The novice does not know the task script. Its task knowledge is crude: "bucket to the pile,
// curl it full, lift, swing to the truck, open it, go back". It pursues these goals with a noisy,
// decoupled controller: swing towards the target's bearing, boom for height, arm for reach,
// bucket for its angle, re-deciding once per reaction time from what it sees of the machine.
// It acts only through stick deflections, using its own belief of which stick axis drives which
// joint and in which direction; that belief starts partly wrong (stick confusion, direction
// errors) and is corrected from what it observes when it moves a stick (learning).
//
// What the screen shows reaches the novice only through Screen: with bars the desired deflection
// per axis, with circles per stick whether its current action on that stick is right, with no
// GUI nothing. The same decision rules run in every group; the display only adds information.
#include <cstdint>
#include <string>
#include <vector>

#include "coteach/core/robot.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/random.hpp"

namespace coteach::sim {

/// A population range: each participant draws its value uniformly from [lo, hi].
struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

/// Population of novices (config/study.yaml, section novice; documented in docs/study.md).
struct NoviceParams {
  Range reaction_time{0.25, 0.5};           ///< [s] between decisions (perceive, decide, act)
  Range stick_confusion{0.3, 0.7};          ///< P(initial belief puts a joint on the wrong axis)
  Range direction_error{0.2, 0.5};          ///< P(initial belief has a joint's direction reversed)
  Range slip_probability{0.03, 0.10};       ///< P(motor slip per new stick action), before practice
  Range gain{0.6, 1.5};                     ///< deflection per normalised goal error
  Range max_deflection{0.4, 0.9};           ///< largest deflection it dares (cautious: small)
  Range gain_noise{0.1, 0.3};               ///< relative standard deviation of each deflection
  Range hesitation_probability{0.05, 0.2};  ///< P(pausing at a decision), before practice
  Range hesitation_time{0.5, 2.0};          ///< [s] longest pause
  Range notice_probability{0.5, 0.9};       ///< P(noticing that a stick moved the wrong joint/way)
  Range learning_rate{0.3, 0.8};            ///< P(storing a noticed mapping fact); practice rate
  Range dump_clearance{0.08, 0.20};         ///< [m] height above the bed it carries and dumps at
  Range perception_sd{0.01, 0.03};          ///< [m] per-cycle error of its target positions
  Range tolerance{0.8, 1.5};                ///< scale of its "close enough" thresholds
  Range concurrency{0.2, 0.6};              ///< P(moving two joints at once rather than one)
  Range attention{0.6, 0.95};               ///< P(looking at the screen at a decision)
  Range compliance{0.7, 1.0};               ///< P(acting on a cue it looked at)
  Range retention{0.6, 0.9};                ///< P(a learned fact survives to the retention session)
  Range imitation{0.3, 0.7};   ///< how far its clearance moves to the height it dumped at
  Range commitment{0.5, 1.5};  ///< [s] it keeps a stick action taken from the screen
};

/// One participant's values, drawn from NoviceParams.
struct NoviceProfile {
  double reaction_time = 0.35, stick_confusion = 0.5, direction_error = 0.35;
  double slip_probability = 0.06, gain = 1.0, max_deflection = 0.65, gain_noise = 0.2;
  double hesitation_probability = 0.1, hesitation_time = 1.2, notice_probability = 0.7;
  double learning_rate = 0.5, dump_clearance = 0.14, perception_sd = 0.02, tolerance = 1.1;
  double concurrency = 0.4, attention = 0.8, compliance = 0.85, retention = 0.75;
  double imitation = 0.5, commitment = 1.0;
};

NoviceProfile draw_profile(const NoviceParams& params, Rng& rng);

enum class Display { kNone, kCircles, kBars };

/// What the instruction screen shows at one sample.
struct Screen {
  Display display = Display::kNone;
  std::vector<double> bars;   ///< kBars: desired deflection per pattern axis, in [-1, 1]
  std::vector<bool> circles;  ///< kCircles: per stick (stick_names order), true = green
};

/// Physical sticks of a pattern, in order of first appearance.
std::vector<std::string> stick_names(const ControlPattern& pattern);

/// Circle colours: a stick is green when every axis of it has the instructed sign, or is within
/// dead_zone of zero where the instruction is (within dead_zone of) zero.
std::vector<bool> circle_states(const ControlPattern& pattern,
                                const std::vector<double>& instructed, const double* deflection,
                                double dead_zone);

class Novice {
 public:
  /// The robot must be an excavator (joints swing, boom, arm, bucket in that order).
  Novice(const RobotModel& robot, const std::string& pattern, const NoviceProfile& profile,
         std::uint64_t seed);

  /// New task configuration. retention: a later session; each learned fact is forgotten with
  /// probability 1 - retention and practice counts for less.
  void begin_session(bool retention);
  /// Stick deflections (one per pattern axis) for the next sample.
  const std::vector<double>& act(const ExcavatorPlant& plant, const Screen& screen);
  /// Tell the novice a cycle ended with a dump at height h [m] (it adapts its clearance).
  void cycle_done(double dump_height);

  const NoviceProfile& profile() const { return profile_; }
  /// Joints whose stick axis and direction the novice currently believes correctly.
  std::size_t correct_beliefs() const;

 private:
  enum class Stage { kToPile, kFill, kCarry, kDump };
  struct Intent {
    int joint = -1;        // joint the novice means to move with this axis (-1: guidance cue)
    double direction = 0;  // +1 / -1 joint direction meant
  };

  void decide(const ExcavatorPlant& plant, const Screen& screen);
  // The parts of a decision, in the order decide() takes them (the random draws' order is the
  // simulation's: same seed, same novice).
  std::size_t act_on_own_plan(const ExcavatorPlant& plant, double practice, double* direction,
                              double* magnitude);  // returns how many joints it moves
  void keep_confirmed_cues(const double* direction);
  void keep_guided_actions(double now, const double* direction);
  void read_bars(const Screen& screen, const double* direction, std::size_t moves, double now);
  void read_circles(const Screen& screen, const std::vector<double>& previous,
                    const std::vector<bool>& moved, bool own_action, const double* direction);
  void remember_sticks();
  void observe(const ExcavatorPlant& plant);
  void update_stage(const ExcavatorPlant& plant);
  void plan(const ExcavatorPlant& plant, double* direction, double* magnitude);
  void draw_belief(std::size_t joint);
  void draw_targets();
  bool forbidden(std::size_t joint, double joint_direction) const;
  bool contradicts(std::size_t axis, double deflection, const double* direction) const;

  const RobotModel& robot_;
  const ControlPattern* pattern_;
  NoviceProfile profile_;
  Rng rng_;
  std::vector<std::string> sticks_;
  std::vector<std::size_t> axis_stick_;

  // belief: per joint the axis and the deflection sign that moves it positively
  std::vector<std::size_t> belief_axis_;
  std::vector<double> belief_sign_;
  std::vector<bool> known_;  // learned from observation (not a guess)

  std::vector<double> deflection_;
  std::vector<Intent> intent_;
  std::vector<double> cue_;     // guidance-driven deflection per axis (circle probes), 0 = none
  std::vector<int> cue_ttl_;    // decisions a probe is kept
  std::vector<double> guided_;  // deflection taken from the bars, per axis
  std::vector<double> commit_until_;  // [s] keep guided_ until then
  std::vector<bool> green_seen_;      // per stick: turned green while moved since the last decision
  std::vector<bool> moved_before_;    // per stick: was moved at the previous decision too
  double next_decision_ = 0.0;
  double practice_ = 0.0;    // cycles of practice
  double clearance_ = 0.14;  // [m]
  Stage stage_ = Stage::kToPile;
  bool reopen_ = false;  // bucket curled without a load: open it before digging again
  double target_noise_[3] = {0.0, 0.0, 0.0};  // [m] this cycle's perception errors
  double bucket_ready_ = -0.3;                // [rad] bucket angle it likes for digging
};

}  // namespace coteach::sim
