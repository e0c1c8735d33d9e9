#pragma once
// What a display shows: per robot the latest instruction and joystick input, per service its
// latest status. Pure C++ on the message types (no DDS entities); one thread.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "coteach/msg/Instruction.h"
#include "coteach/msg/Status.h"

namespace coteach::display {

struct RobotView {
  msg::Instruction instruction;
  bool have_instruction = false;
  msg::JoystickInput joystick;
  bool have_joystick = false;
  std::uint64_t instructions = 0;     ///< received for this robot
  std::uint64_t changes = 0;          ///< instructed primitive changed
  std::uint64_t erroneous_actions = 0;  ///< rising edges of the erroneous flag
};

class DisplayModel {
 public:
  /// Each returns the log lines worth showing for this update (changes only, not every sample).
  std::vector<std::string> update(const msg::Instruction& instruction);
  std::vector<std::string> update(const msg::JoystickInput& joystick);
  std::vector<std::string> update(const msg::ServiceStatus& status);

  /// Snapshot: {"robots": {id: {...}}, "services": {name: {...}}}.
  nlohmann::ordered_json to_json() const;

  const std::map<std::string, RobotView>& robots() const { return robots_; }
  const std::map<std::string, msg::ServiceStatus>& services() const { return services_; }

 private:
  std::map<std::string, RobotView> robots_;
  std::map<std::string, msg::ServiceStatus> services_;
};

const char* to_string(msg::InstructionStatus status);
const char* to_string(msg::ServiceState state);
nlohmann::ordered_json instruction_json(const msg::Instruction& m);

}  // namespace coteach::display
