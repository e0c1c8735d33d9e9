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
  /// Most robots and services tracked, and counters kept per service: anyone on the domain can
  /// publish, so what arrives is bounded before it is kept (a status with 10^5 counters made the
  /// snapshot quadratic; docs/topics.md, "Malformed samples"). Names past the limits are ignored.
  static constexpr std::size_t kMaxTracked = 64;
  static constexpr std::size_t kMaxCounters = 64;

  /// Each returns the log lines worth showing for this update (changes only, not every sample).
  std::vector<std::string> update(const msg::Instruction& instruction);
  std::vector<std::string> update(const msg::JoystickInput& joystick);
  std::vector<std::string> update(const msg::ServiceStatus& status);

  /// Snapshot: {"robots": {id: {...}}, "services": {name: {...}}}.
  nlohmann::ordered_json to_json() const;

  const std::map<std::string, RobotView>& robots() const { return robots_; }
  const std::map<std::string, msg::ServiceStatus>& services() const { return services_; }
  /// Samples ignored because kMaxTracked robots or services were already known.
  std::uint64_t ignored() const { return ignored_; }

 private:
  std::map<std::string, RobotView> robots_;
  std::map<std::string, msg::ServiceStatus> services_;
  std::uint64_t ignored_ = 0;  // samples of robots or services past kMaxTracked
};

const char* to_string(msg::InstructionStatus status);
const char* to_string(msg::ServiceState state);
nlohmann::ordered_json instruction_json(const msg::Instruction& m);

/// The instruction as the display keeps and records it: sequences cut to the IDL bounds
/// (32 joints, sticks and ranked primitives), strings other than the robot id (a key, at most
/// 255 bytes from a Fast DDS writer) cut to 64 bytes.
msg::Instruction bounded(const msg::Instruction& m);

/// JSON text of j; strings from the wire that are not UTF-8 have their bad bytes replaced
/// (U+FFFD) instead of throwing (nlohmann's default), which would end the display.
std::string json_text(const nlohmann::ordered_json& j, int indent = -1);

}  // namespace coteach::display
