#include "coteach/sim/operators.hpp"

#include <algorithm>
#include <stdexcept>

namespace coteach::sim {

OperatorMode parse_operator_mode(std::string_view name) {
  for (OperatorMode m : {OperatorMode::kReplay, OperatorMode::kFollow, OperatorMode::kJoystick,
                         OperatorMode::kNovice}) {
    if (operator_mode_name(m) == name) return m;
  }
  throw std::invalid_argument("must be 'replay', 'follow', 'joystick' or 'novice'");
}

std::string_view operator_mode_name(OperatorMode mode) {
  switch (mode) {
    case OperatorMode::kReplay: return "replay";
    case OperatorMode::kFollow: return "follow";
    case OperatorMode::kJoystick: return "joystick";
    case OperatorMode::kNovice: return "novice";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// ReplayOperator

ReplayOperator::ReplayOperator(const RobotModel& robot, std::vector<Demonstration> demos,
                               const ControlPattern* pattern, bool loop)
    : robot_(robot), demos_(std::move(demos)), pattern_(pattern), loop_(loop) {}

std::optional<Episode> ReplayOperator::begin() {
  if (started_ && ++demo_ == demos_.size()) {
    demo_ = 0;
    ++pass_;
    if (!loop_) return std::nullopt;
  }
  if (demos_.empty()) return std::nullopt;
  started_ = true;
  sample_ = 0;
  const Demonstration& d = demos_[demo_];
  return Episode{d.name, d.name + "_" + std::to_string(pass_), d.objects};
}

std::optional<OperatorSample> ReplayOperator::step(const OperatorInput&) {
  const Demonstration& d = demos_[demo_];
  if (sample_ >= d.size()) {
    // The next demo starts one period after this one's last sample.
    if (sample_ == d.size()) time_offset_ += d.time.back() + 1.0 / robot_.sample_rate;
    sample_ = d.size() + 1;
    return std::nullopt;
  }
  const auto r = static_cast<Eigen::Index>(sample_);
  OperatorSample s;
  s.stamp = time_offset_ + d.time[sample_];
  s.position = d.position.row(r).transpose();
  s.velocity = d.velocity.row(r).transpose();
  s.pose = d.pose.row(r).transpose();
  // The sticks an operator holds to produce the recorded joint velocities.
  if (pattern_ != nullptr) s.sticks = pattern_->deflections(robot_.joints, s.velocity);
  ++sample_;
  return s;
}

// ---------------------------------------------------------------------------------------------
// StickOperator

StickOperator::StickOperator(const RobotModel& robot, const ControlPattern& pattern,
                             Demonstration start, double duration)
    : robot_(robot),
      pattern_(pattern),
      start_(std::move(start)),
      duration_(duration),
      steps_(static_cast<std::size_t>(duration * robot.sample_rate)),
      step_(steps_ + 1) {}

std::optional<Episode> StickOperator::begin() {
  if (step_ <= steps_) time_offset_ += duration_ + 1.0 / robot_.sample_rate;  // after the first
  step_ = 0;
  q_ = start_.position.row(0).transpose();
  return Episode{start_.name, "", start_.objects};
}

std::optional<OperatorSample> StickOperator::step(const OperatorInput& input) {
  if (step_ >= steps_) return std::nullopt;
  const double dt = 1.0 / robot_.sample_rate;
  OperatorSample s;
  s.sticks = sticks(input);
  s.velocity = pattern_.joint_velocities(robot_.joints, s.sticks);
  for (Eigen::Index j = 0; j < q_.size(); ++j) {
    const JointSpec& spec = robot_.joints[static_cast<std::size_t>(j)];
    const double target = q_[j] + s.velocity[j] * dt;
    q_[j] = std::clamp(target, spec.min_position, spec.max_position);
    if (q_[j] != target) s.velocity[j] = 0.0;  // at a joint limit the cylinder stops
  }
  s.stamp = time_offset_ + static_cast<double>(step_) * dt;
  s.position = q_;
  s.pose = robot_.forward_kinematics(q_);
  ++step_;
  return s;
}

std::vector<double> FollowOperator::sticks(const OperatorInput& input) {
  for (const InstructionInput& ins : input.instructions) {
    held_.assign(pattern().axes.size(), 0.0);
    if (!ins.ok) continue;
    for (std::size_t a = 0; a < held_.size() && a < ins.sticks.size(); ++a) {
      held_[a] = ins.sticks[a];
    }
  }
  held_.resize(pattern().axes.size(), 0.0);
  return held_;
}

JoystickOperator::JoystickOperator(const RobotModel& robot, const ControlPattern& pattern,
                                   Demonstration start, double duration, double timeout)
    : StickOperator(robot, pattern, std::move(start), duration), timeout_(timeout) {}

std::vector<double> JoystickOperator::sticks(const OperatorInput& input) {
  for (const JoystickReading& j : input.joystick) {
    // Read in the sample's own pattern when the robot has it, then expressed in ours.
    const ControlPattern* in = robot().find_pattern(j.pattern);
    const Eigen::VectorXd v =
        (in ? *in : pattern()).joint_velocities(robot().joints, j.deflections);
    held_ = pattern().deflections(robot().joints, v);
    received_ = input.now;
  }
  if (received_ && input.now - *received_ > timeout_) {
    held_.assign(pattern().axes.size(), 0.0);
    received_.reset();
  }
  held_.resize(pattern().axes.size(), 0.0);
  return held_;
}

}  // namespace coteach::sim
