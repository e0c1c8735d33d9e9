#include "instruction_wire.hpp"

#include <cmath>

#include "coteach/app/status.hpp"

namespace coteach::policy_server {
namespace {

msg::ObjectFramePose object_frame_pose(const ObjectState& s) {
  msg::ObjectFramePose p;
  p.x(s[0]);
  p.y(s[1]);
  p.z(s[2]);
  p.pitch(s[3]);
  return p;
}

}  // namespace

msg::InstructionStatus wire_status(AnswerStatus status) {
  switch (status) {
    case AnswerStatus::kOk: return msg::INSTRUCTION_OK;
    case AnswerStatus::kNoPolicy: return msg::INSTRUCTION_NO_POLICY;
    case AnswerStatus::kNoTask: return msg::INSTRUCTION_NO_TASK;
    case AnswerStatus::kBadState: return msg::INSTRUCTION_BAD_STATE;
    case AnswerStatus::kStale: return msg::INSTRUCTION_STALE_STATE;
  }
  return msg::INSTRUCTION_NO_POLICY;
}

LiveSample live_sample(const msg::RobotState& s) {
  const msg::Pose& p = s.pose();
  return {s.robot_id(), s.sequence_number(), s.stamp(), s.position(), s.velocity(),
          {p.x(), p.y(), p.z(), p.pitch()}};
}

void fill_instruction(const Instruction& in, const RobotModel& robot, const ControlPattern& pattern,
                      const std::vector<std::string>& object_names, msg::Instruction& out) {
  const std::size_t dof = robot.dof();
  out.subgoal(in.subgoal);
  out.in_region(in.in_region);
  out.current_primitive(in.current ? primitive_to_string(in.current, dof) : "");
  out.instructed_primitive(in.instructed ? primitive_to_string(in.instructed, dof) : "");
  std::vector<std::string> ranked;
  for (PrimitiveCode p : in.ranked) ranked.push_back(primitive_to_string(p, dof));
  out.ranked(std::move(ranked));
  std::vector<msg::JointCommand> joints(dof);
  for (std::size_t j = 0; j < dof; ++j) {
    joints[j].joint(robot.joints[j].name);
    const Motion motion = in.instructed ? primitive_motion(in.instructed, j) : Motion::kStationary;
    joints[j].direction(motion == Motion::kPositive ? 1 : motion == Motion::kNegative ? -1 : 0);
    const double v = j < static_cast<std::size_t>(in.desired_velocity.size())
                         ? in.desired_velocity[static_cast<Eigen::Index>(j)]
                         : 0.0;
    joints[j].magnitude(std::abs(v));
    const Eigen::VectorXd& to_go = in.target.joint_to_go;
    joints[j].goal_to_go(j < static_cast<std::size_t>(to_go.size())
                             ? to_go[static_cast<Eigen::Index>(j)]
                             : 0.0);
  }
  out.joints(std::move(joints));
  std::vector<msg::StickCommand> sticks(pattern.axes.size());
  for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
    sticks[a].stick(pattern.axes[a].stick);
    sticks[a].axis(pattern.axes[a].axis);
    sticks[a].deflection(a < in.joystick.size() ? in.joystick[a] : 0.0);
  }
  out.sticks(std::move(sticks));
  out.operator_matches(in.operator_matches);
  out.erroneous(in.erroneous);
  out.changed(in.changed);
  out.confidence(in.confidence);

  const InstructionTarget& t = in.target;
  msg::InstructionTarget target;
  target.subgoal(t.subgoal);
  target.object(t.subgoal >= 0 && t.object < object_names.size() ? object_names[t.object] : "");
  target.pose(object_frame_pose(t.pose));
  target.offset(object_frame_pose(t.offset));
  target.distance(t.distance);
  target.pitch_error(t.pitch_error);
  target.progress(t.progress);
  target.timed(t.timed);
  target.time_remaining(t.time_remaining);
  out.target(std::move(target));
  out.next_primitive(in.next_ranked.empty() ? ""
                                            : primitive_to_string(in.next_ranked.front(), dof));
  out.plan_event(plan_event_name(in.event));
  out.from_object(t.subgoal >= 0 && in.from_object < object_names.size()
                      ? object_names[in.from_object]
                      : "");
}

msg::Instruction instruction_message(const std::string& robot_id, const Answer& a,
                                     const RobotModel& robot, const ControlPattern& pattern) {
  msg::Instruction out;
  out.robot_id(robot_id);
  out.stamp(app::wall_time());
  out.source_stamp(a.source_stamp);
  out.source_sequence(a.source_sequence);
  out.subgoal(-1);
  if (a.policy != nullptr) {
    out.policy_version(a.policy->version);
    out.policy_hash(a.policy->content_hash);
  }
  if (a.instruction != nullptr) {
    fill_instruction(*a.instruction, robot, pattern, *a.object_names, out);
  }
  out.status(wire_status(a.status));
  return out;
}

}  // namespace coteach::policy_server
