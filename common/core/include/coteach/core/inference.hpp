#pragma once
// Causal, per-sample inference: the same code serves the offline `coteach instruct`, the policy
// server and the simulated study. Not thread-safe; one Instructor per live robot.
#include <Eigen/Core>
#include <array>
#include <span>
#include <string>
#include <vector>

#include "coteach/core/policy.hpp"

namespace coteach {

struct Instruction {
  double time = 0.0;               ///< [s] of the sample it answers
  int subgoal = -1;                ///< most likely subgoal (-1 before the first sample)
  bool in_region = false;          ///< the pose lies inside that subgoal's region (gate)
  PrimitiveCode raw = 0;           ///< operator's primitive classified from this sample alone
  PrimitiveCode current = 0;       ///< operator's debounced primitive
  PrimitiveCode instructed = 0;    ///< primitive the operator should execute
  std::vector<PrimitiveCode> ranked;  ///< best candidates, instructed first (at most 3)
  Eigen::VectorXd desired_velocity;   ///< [rad/s] per joint, 0 for joints to hold still
  /// Per stick axis of the control pattern, deflection in [-1, 1].
  std::vector<double> joystick;
  double confidence = 0.0;         ///< probability of `instructed` under the rule that chose it
  bool operator_matches = false;   ///< current == instructed
  bool erroneous = false;          ///< the operator's current primitive is an erroneous action
  bool changed = false;            ///< instructed differs from the previous sample's
};

class Instructor {
 public:
  /// pattern: name of a control pattern of the robot ("iso", "sae"); throws if unknown or if the
  /// policy does not match the robot (joint count).
  Instructor(const InstructionPolicy& policy, const RobotModel& robot, const std::string& pattern);

  /// Starts a new episode in the given task configuration (objects in the policy's order).
  void reset(std::span<const TaskObject> objects);

  /// One live sample: joint velocities [rad/s] (dof entries) and end-effector pose.
  const Instruction& step(double time, const double* velocity, const Pose& pose);

  const Instruction& last() const { return out_; }
  const InstructionPolicy& policy() const { return policy_; }

 private:
  void decide(std::size_t subgoal);
  void fill_outputs();

  const InstructionPolicy& policy_;
  const RobotModel& robot_;
  const ControlPattern* pattern_;
  MotionClassifier classifier_;
  std::vector<Eigen::MatrixXd> pi_;   // smoothed pi(k), cached
  std::vector<Eigen::Matrix4d> inverse_cov_;
  std::vector<double> log_norm_;
  std::vector<TaskObject> objects_;
  double sample_period_ = 0.04;

  // debouncer
  PrimitiveCode candidate_ = 0;
  double candidate_since_ = 0.0;
  PrimitiveCode current_ = 0;
  PrimitiveCode previous_ = 0;        // accepted primitive before current_
  bool have_current_ = false;
  // subgoal tracking
  int active_ = -1;                   // subgoal whose region holds the pose (with hysteresis)
  bool started_ = false;
  Instruction out_;
};

}  // namespace coteach
