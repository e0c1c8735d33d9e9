#pragma once
// The policy server's message conversions: a live state for Sessions, and an Answer (with its
// core instruction) for the wire. No DDS entities.
#include <string>
#include <vector>

#include "coteach/core/inference.hpp"
#include "coteach/msg/Instruction.h"
#include "coteach/msg/RobotState.h"
#include "sessions.hpp"

namespace coteach::policy_server {

/// Converts one core instruction for the wire (robot, stamps and policy fields are the caller's).
/// object_names: the policy's object list (InstructionPolicy::object_names), which the target's
/// object indexes.
void fill_instruction(const Instruction& in, const RobotModel& robot, const ControlPattern& pattern,
                      const std::vector<std::string>& object_names, msg::Instruction& out);

msg::InstructionStatus wire_status(AnswerStatus status);

/// Views into s (which must outlive the result).
LiveSample live_sample(const msg::RobotState& s);

/// The instruction that carries an answer to robot_id, stamped now.
msg::Instruction instruction_message(const std::string& robot_id, const Answer& a,
                                     const RobotModel& robot, const ControlPattern& pattern);

}  // namespace coteach::policy_server
