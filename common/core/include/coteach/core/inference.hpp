#pragma once
// Causal, per-sample inference: the same code serves the offline `coteach instruct`, the policy
// server, the simulated study and `coteach rehearse`. Not thread-safe; one Instructor per live
// robot. The rules are in docs/algorithms.md, section 4.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "coteach/core/policy.hpp"

namespace coteach {

/// Why the instruction last changed.
enum class PlanEvent : std::uint8_t {
  kStart = 0,      ///< first sample of an episode
  kArrived = 1,    ///< the target subgoal was reached
  kBlocked = 2,    ///< a joint of the instructed motion is at its limit
  kNoProgress = 3, ///< the instructed motion no longer brings the machine closer to the target
  kTimeUp = 4,     ///< a timed instruction (a hold, a move within a subgoal) lasted as long as
                   ///< the experts' did
  kAdopted = 5,    ///< the operator's own move is one experts make here: the plan follows it
  kLeft = 6,       ///< a timed move took the machine out of its subgoal: plan onward from there
  kRerouted = 7,   ///< the operator's own move took the machine to another subgoal than the
                   ///< plan's: the plan goes on from there
  kPassed = 8,     ///< a timed move carried a joint past where the experts ended that move
  kRestarted = 9,  ///< the operator has not followed the instruction for restart_time while the
                   ///< machine came no closer to its target: the plan starts over
};
const char* plan_event_name(PlanEvent e);  ///< "start", "arrived", ...

/// Where the instruction leads: "do `instructed` until ...".
struct InstructionTarget {
  int subgoal = -1;            ///< target subgoal, -1 = none yet
  std::size_t object = 0;      ///< its object, index into the policy's object list
  /// Target in the object's frame: x, y, z [m], pitch [rad].
  ObjectState pose = ObjectState::Zero();
  /// Target minus current pose in the object's frame: x, y, z [m], pitch [rad] (wrapped).
  ObjectState offset = ObjectState::Zero();
  double distance = 0.0;       ///< [m] position still to go (object frame, Euclidean)
  double pitch_error = 0.0;    ///< [rad] target pitch minus current pitch, wrapped to (-pi, pi]
  double progress = 0.0;       ///< [0, 1] of the way from where this instruction started
                               ///< (while a joint goal holds the move: that joint's share)
  /// The instruction lasts a time rather than leading to another subgoal: a hold, or a move the
  /// experts make without leaving the subgoal (the target is then the current subgoal).
  bool timed = false;
  double time_remaining = 0.0; ///< [s] of a timed instruction still to go
  /// [rad] per joint, >= 0: the way still to a joint goal that holds the move (the angle the
  /// experts carry that joint to on this move), 0 where none; empty when no goal holds it.
  Eigen::VectorXd joint_to_go;
};

struct Instruction {
  double time = 0.0;               ///< [s] of the sample it answers
  int subgoal = -1;                ///< most likely subgoal (-1 before the first sample)
  bool in_region = false;          ///< the pose lies inside that subgoal's region (gate)
  PrimitiveCode raw = 0;           ///< operator's primitive classified from this sample alone
  PrimitiveCode current = 0;       ///< operator's debounced primitive
  PrimitiveCode instructed = 0;    ///< primitive the operator should execute now
  std::vector<PrimitiveCode> ranked;  ///< best candidates for now, instructed first (at most 3)
  /// What follows once the target is reached: the experts' most likely moves there after
  /// `instructed` (at most 3, best first).
  std::vector<PrimitiveCode> next_ranked;
  /// What an expert would do next here after the operator's current primitive (pauses
  /// included): pi(X_k)[current] at the most likely subgoal k, at most 3, best first. The
  /// next-primitive evaluation scores this forecast of the learned model.
  std::vector<PrimitiveCode> forecast;
  InstructionTarget target;
  Eigen::VectorXd desired_velocity;   ///< [rad/s] per joint, 0 for joints to hold still
  /// Per stick axis of the control pattern, deflection in [-1, 1].
  std::vector<double> joystick;
  double confidence = 0.0;         ///< probability of `instructed` among the feasible candidates
  bool operator_matches = false;   ///< current == instructed
  bool erroneous = false;          ///< the operator's current primitive is an erroneous action
  bool changed = false;            ///< instructed differs from the previous sample's
  PlanEvent event = PlanEvent::kStart;  ///< why the instruction last changed
  /// Object of the subgoal the plan last reached (index into the policy's object list). With
  /// target.object it names the phase: "at <object>" when the two are equal (working there),
  /// "to <target object>" otherwise (docs/algorithms.md, section 4, "Phase").
  std::size_t from_object = 0;
};

/// The task objects in the policy's order (InstructionPolicy::object_names), matched by name
/// (the first object of each name): what Instructor::reset takes, whatever order a robot or a
/// dataset names them in. Objects the policy does not name are left out. nullopt when an object
/// the policy needs is not there; *missing (if given) is then its name.
std::optional<std::vector<TaskObject>> objects_in_policy_order(const InstructionPolicy& policy,
                                                               std::span<const TaskObject> objects,
                                                               std::string* missing = nullptr);

/// The operator's next primitive as the plan has it: the instruction when the operator is not
/// doing it yet, else what follows it (pauses are never instructed).
const std::vector<PrimitiveCode>& predicted_next(const Instruction& ins);

class Instructor {
 public:
  /// pattern: name of a control pattern of the robot ("iso", "sae"); throws if unknown or if the
  /// policy does not match the robot (joint count).
  Instructor(const InstructionPolicy& policy, const RobotModel& robot, const std::string& pattern);

  /// Starts a new episode in the given task configuration (objects in the policy's order).
  void reset(std::span<const TaskObject> objects);

  /// One live sample: joint positions [rad] and velocities [rad/s] (dof entries each). The pose
  /// is forward kinematics of the positions.
  const Instruction& step(double time, const double* position, const double* velocity);

  const Instruction& last() const { return out_; }
  const InstructionPolicy& policy() const { return policy_; }
  const ControlPattern& pattern() const { return *pattern_; }

 private:
  struct Candidate {
    PrimitiveCode primitive = 0;
    int target = -1;
    double weight = 0.0;
    bool timed = false;
    double duration = 0.0;  ///< [s] of a timed instruction
    /// Where the move ends, in the target's object frame: the experts' arrival for this edge,
    /// or the target subgoal's mean.
    ObjectState point = ObjectState::Zero();
    /// Per joint, the angle [rad] the move carries the joint to before it may end (the near
    /// edge of the experts' consistent arrivals on this edge), NaN where none; empty: none.
    Eigen::VectorXd joint_goal;
    double joint_deadline = 0.0;  ///< [s] after the start, the goals no longer hold the move
    /// Timed moves: per joint, the angle [rad] past which the experts did not carry the joint
    /// on this move (the far edge of their consistent arrivals), NaN where none; empty: none.
    Eigen::VectorXd joint_stop;
    bool corrective = false;      ///< a_CL toward the target, not one of the experts' moves
    /// [rad/s] Joint speeds aimed at the target (aimed()), where already worked out; empty:
    /// worked out when instructed.
    Eigen::VectorXd aim;
  };

  /// Pose in subgoal k's object frame minus `point` (pitch wrapped).
  ObjectState state_in(std::size_t k, const ObjectState& point, const Pose& pose) const;
  /// Squared Mahalanobis distance (subgoal k's covariance) from `point` to the pose.
  double mahalanobis2(std::size_t k, const ObjectState& point, const Pose& pose) const;
  /// Same from subgoal k's mean.
  double mahalanobis2(std::size_t k, const Pose& pose) const {
    return mahalanobis2(k, policy_.subgoals[k].mean, pose);
  }
  /// d/dt of the squared Mahalanobis distance to subgoal k when moving with joint velocities v
  /// [rad/s] from joint positions q [1/s].
  /// Toward `point` in k's frame (the target's), with k's covariance.
  double approach_rate(std::size_t k, const ObjectState& point, const Eigen::VectorXd& v,
                       const Eigen::VectorXd& q) const;
  /// Where moving on with joint velocities v [rad/s] from q leads, over the look-ahead horizon
  /// (joints stop at their limits): the closest approach to subgoal k and when it comes, and
  /// when the arrival region is entered (infinity if never).
  struct Reach {
    double best_time = 0.0;   ///< [s]
    double best_m2 = 0.0;     ///< squared Mahalanobis distance there
    double enter_time = 0.0;  ///< [s]
  };
  /// horizon [s]: how far to look (a closest approach later than it is reported at it).
  Reach reach(std::size_t k, const ObjectState& point, const Eigen::VectorXd& v,
              const Eigen::VectorXd& q, double horizon) const;
  bool blocked(std::size_t i, const Eigen::VectorXd& q) const;
  /// [rad/s] Primitive i's joint speeds aimed at the target: each moving joint's speed within
  /// one standard deviation of theta's mean (never below the motion floor nor above the
  /// joint's limit), chosen so that the motion's closest approach to the target is nearest.
  Eigen::VectorXd aimed(std::size_t i, std::size_t k, const ObjectState& point,
                        const Eigen::VectorXd& q) const;
  /// Joint positions after moving with v [rad/s] for dt [s], stopped at the limits.
  Eigen::VectorXd advance(const Eigen::VectorXd& q, const Eigen::VectorXd& v, double dt) const;
  /// Row of expert probabilities of the next primitive at subgoal k after primitive `prev`
  /// (pi(X_k)[prev], or the primitives started at k when prev has no data there).
  Eigen::VectorXd next_probabilities(std::size_t k, PrimitiveCode prev) const;
  /// The experts' data has transitions out of `prev` at subgoal k.
  bool has_data(std::size_t k, PrimitiveCode prev) const;
  /// opening: only the experts' openings (SubgoalEdge::openings), weighted by their share.
  void candidates_at(std::size_t from, PrimitiveCode prev, const Eigen::VectorXd& q,
                     int only_target, std::vector<Candidate>& out, bool under_way = false,
                     bool opening = false) const;
  /// Whether the experts' edge is an instruction the plan can give from q (fills in c's target,
  /// timing and goals): see candidates_at.
  bool executable(const SubgoalEdge& edge, const Eigen::VectorXd& q, const Pose& pose,
                  bool inside, int only_target, bool under_way, Candidate& c) const;
  bool closed_loop(int target, const ObjectState& point, const Eigen::VectorXd& q,
                   Candidate& out) const;
  bool excluded(PrimitiveCode code) const;
  /// [s] How early an instruction must come: the operator's reaction, at least one sample.
  double lead() const { return std::max(reaction_, sample_period_); }
  /// The experts' consistent joint arrivals on edge e that primitive i still has to reach from
  /// q (Candidate::joint_goal); empty when none.
  Eigen::VectorXd joint_goals(const SubgoalEdge& e, std::size_t i, const Eigen::VectorXd& q) const;
  /// Candidate::joint_stop of primitive i on edge e; empty when none.
  Eigen::VectorXd joint_stops(const SubgoalEdge& e, std::size_t i) const;
  /// A joint of the instruction, moving on at v [rad/s] from q for a reaction time, passes its
  /// stop (joint_stop_).
  bool joint_stop_passed(const Eigen::VectorXd& q, const Eigen::VectorXd& v) const;
  /// A joint goal of the instruction is still ahead of where the operator will be a reaction
  /// time from now (q moving on at v).
  bool joint_goal_pending(const Eigen::VectorXd& q, const Eigen::VectorXd& v) const;
  void instruct(const Candidate& c, std::span<const Candidate> ranked, PlanEvent why,
                const Eigen::VectorXd& q);
  void plan_from(std::size_t from, PrimitiveCode prev, PlanEvent why, const Eigen::VectorXd& q);
  void replan_toward_target(PlanEvent why, const Eigen::VectorXd& q);
  /// The primitive the plan arrives with: the instructed one, or, during the opening, where
  /// the experts' data at the target says nothing about a correction, the move it corrected.
  PrimitiveCode arrived_with() const;
  void fill_next();
  void fill_forecast();
  void fill_outputs(const Eigen::VectorXd& q, const Pose& pose);
  // The parts of step(), in the order it takes them.
  bool debounce(double time);
  void note_response();
  std::pair<int, int> update_subgoal(const Pose& pose);  // previous subgoal, most likely
  /// Log-likelihood of the pose under subgoal k's Gaussian.
  double log_likelihood(std::size_t k, const Pose& pose) const;
  std::size_t start_subgoal(const Pose& pose, int most_likely) const;
  std::size_t opening_subgoal(const Pose& pose, const Eigen::VectorXd& q, int most_likely) const;
  void judge_erroneous(bool had_instruction);
  void advance_timed(double time, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                     const Pose& pose);
  void advance_toward_target(double time, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                             const Pose& pose);
  void adopt_operator_move(const Eigen::VectorXd& q);
  bool rerouted(double time) const;
  bool passes_through(double m2) const;
  bool lost_track(double time, double m2);
  bool own_move_lasted(double time) const;

  const InstructionPolicy& policy_;
  const RobotModel& robot_;
  const ControlPattern* pattern_;
  MotionClassifier classifier_;
  std::vector<Eigen::MatrixXd> pi_;   // smoothed pi(k), cached
  Eigen::MatrixXd subgoal_pi_;        // Pi, cached
  std::vector<Eigen::Matrix4d> inverse_cov_;
  std::vector<double> log_norm_;
  std::vector<Eigen::VectorXd> velocity_;  // [rad/s] per primitive: theta's mean with its signs
  Eigen::VectorXd motion_floor_;           // [rad/s] per joint: slowest speed a motion is shown at
  std::vector<std::size_t> edge_begin_;    // per subgoal: first edge index (edges sorted by from)
  std::vector<TaskObject> objects_;
  int min_samples_ = 1;                    // debounce, in samples
  double sample_period_ = 0.04;
  PrimitiveCode still_ = 0;

  // debouncer
  PrimitiveCode candidate_ = 0;
  int candidate_samples_ = 0;
  PrimitiveCode current_ = 0;
  PrimitiveCode previous_ = 0;        // accepted primitive before current_
  double current_since_ = 0.0;        // [s] when current_ was accepted
  bool have_current_ = false;
  // subgoal tracking
  int active_ = -1;                   // subgoal whose region holds the pose (with hysteresis)
  bool started_ = false;
  // plan
  std::size_t from_ = 0;              // subgoal the plan last reached
  std::vector<int> visits_;           // per subgoal: arrivals since the plan came to its object
  std::size_t visits_object_ = 0;     // the object of that visit
  /// [s] per subgoal: the experts' time there in holds and moves that stay inside it, per move
  /// that leaves it (sum of count x mean duration over its timed edges, over its leaving count).
  std::vector<double> stay_budget_;
  bool opening_ = false;              // the plan has not yet left the episode's first subgoal
  std::size_t opening_from_ = 0;      // that subgoal
  double stay_time_ = 0.0;            // [s] of timed instructions since the plan got to from_
  PrimitiveCode plan_prev_ = 0;       // primitive that brought the plan there (0 = none)
  double since_ = 0.0;                // [s] when the instruction started
  double closest_m2_ = 0.0;           // closest the pose has come to the target since then
  double closer_at_ = 0.0;            // [s] when it last came a tenth closer
  PrimitiveCode refused_ = 0;         // an instruction given up (restarted) and its target:
  int refused_target_ = -1;           // not given again until the plan reaches a subgoal
  double start_distance_ = 0.0;       // Mahalanobis distance to the target then
  double until_ = 0.0;                // [s] end of a timed instruction
  ObjectState point_ = ObjectState::Zero();  // where the instruction ends, in the target's frame
  Eigen::VectorXd joint_goal_;        // the instruction's joint goals (Candidate::joint_goal)
  Eigen::VectorXd joint_stop_;        // its joint stops (Candidate::joint_stop)
  Eigen::VectorXd aim_;               // [rad/s] the instruction's joint speeds (aimed())
  Eigen::VectorXd joint_start_;       // [rad] joint positions when the instruction started
  double joint_until_ = 0.0;          // [s] when they stop holding it
  PrimitiveCode replaced_ = 0;        // the instruction before the current one
  double replaced_at_ = -1e300;       // [s] when it was replaced
  PrimitiveCode expert_move_ = 0;     // the last expert move instructed (not a correction)
  bool adopted_checked_ = false;      // the current operator primitive was considered for adoption
  // The operator's reaction: time from an instruction change until their motion shows it.
  double reaction_ = 0.0;             // [s] running estimate
  bool awaiting_response_ = false;    // the current instruction has not been seen executed yet
  double now_ = 0.0;
  Instruction out_;
};

}  // namespace coteach
