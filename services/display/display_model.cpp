#include "display_model.hpp"

namespace coteach::display {

const char* to_string(msg::InstructionStatus status) {
  switch (status) {
    case msg::INSTRUCTION_OK: return "ok";
    case msg::INSTRUCTION_NO_POLICY: return "no-policy";
    case msg::INSTRUCTION_NO_TASK: return "no-task";
    case msg::INSTRUCTION_STALE_STATE: return "stale-state";
    case msg::INSTRUCTION_BAD_STATE: return "bad-state";
  }
  return "unknown";
}

const char* to_string(msg::ServiceState state) {
  switch (state) {
    case msg::SERVICE_STARTING: return "starting";
    case msg::SERVICE_RUNNING: return "running";
    case msg::SERVICE_DEGRADED: return "degraded";
    case msg::SERVICE_STOPPING: return "stopping";
  }
  return "unknown";
}

nlohmann::ordered_json instruction_json(const msg::Instruction& m) {
  nlohmann::ordered_json j;
  j["robot_id"] = m.robot_id();
  j["status"] = to_string(m.status());
  j["source_stamp"] = m.source_stamp();
  j["source_sequence"] = m.source_sequence();
  j["policy_version"] = m.policy_version();
  j["subgoal"] = m.subgoal();
  j["in_region"] = m.in_region();
  j["current"] = m.current_primitive();
  j["instructed"] = m.instructed_primitive();
  j["ranked"] = m.ranked();
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (const auto& c : m.joints()) {
    joints.push_back({{"joint", c.joint()}, {"direction", c.direction()},
                      {"magnitude", c.magnitude()}});
  }
  j["joints"] = joints;
  nlohmann::ordered_json sticks = nlohmann::ordered_json::array();
  for (const auto& s : m.sticks()) {
    sticks.push_back({{"stick", s.stick()}, {"axis", s.axis()}, {"deflection", s.deflection()}});
  }
  j["sticks"] = sticks;
  j["operator_matches"] = m.operator_matches();
  j["erroneous"] = m.erroneous();
  j["confidence"] = m.confidence();
  const msg::InstructionTarget& t = m.target();
  auto pose = [](const msg::ObjectFramePose& p) {
    return nlohmann::ordered_json{{"x", p.x()}, {"y", p.y()}, {"z", p.z()}, {"pitch", p.pitch()}};
  };
  j["target"] = {{"subgoal", t.subgoal()},
                 {"object", t.object()},
                 {"pose", pose(t.pose())},
                 {"offset", pose(t.offset())},
                 {"distance", t.distance()},
                 {"pitch_error", t.pitch_error()},
                 {"progress", t.progress()},
                 {"timed", t.timed()},
                 {"time_remaining", t.time_remaining()}};
  j["next_primitive"] = m.next_primitive();
  j["plan_event"] = m.plan_event();
  return j;
}

std::vector<std::string> DisplayModel::update(const msg::Instruction& m) {
  std::vector<std::string> lines;
  RobotView& v = robots_[m.robot_id()];
  const bool first = !v.have_instruction;
  const msg::Instruction& before = v.instruction;
  if (first || before.status() != m.status()) {
    lines.push_back("robot '" + m.robot_id() + "': " + to_string(m.status()));
  }
  if (!first && before.policy_version() != m.policy_version()) {
    lines.push_back("robot '" + m.robot_id() + "': policy version " +
                    std::to_string(before.policy_version()) + " -> " +
                    std::to_string(m.policy_version()));
  }
  if (m.status() == msg::INSTRUCTION_OK &&
      (first || before.instructed_primitive() != m.instructed_primitive())) {
    ++v.changes;
    lines.push_back("robot '" + m.robot_id() + "': do " + m.instructed_primitive() +
                    " (confidence " + std::to_string(m.confidence()) + ")");
  }
  if (m.erroneous() && (first || !before.erroneous())) {
    ++v.erroneous_actions;
    lines.push_back("robot '" + m.robot_id() + "': erroneous action " + m.current_primitive());
  }
  v.instruction = m;
  v.have_instruction = true;
  ++v.instructions;
  return lines;
}

std::vector<std::string> DisplayModel::update(const msg::JoystickInput& j) {
  RobotView& v = robots_[j.robot_id()];
  v.joystick = j;
  v.have_joystick = true;
  return {};
}

std::vector<std::string> DisplayModel::update(const msg::ServiceStatus& s) {
  std::vector<std::string> lines;
  auto it = services_.find(s.name());
  if (it == services_.end() || it->second.state() != s.state() ||
      it->second.last_error() != s.last_error()) {
    lines.push_back("service '" + s.name() + "' on " + s.host() + ": " + to_string(s.state()) +
                    (s.last_error().empty() ? "" : " (" + s.last_error() + ")"));
  }
  services_[s.name()] = s;
  return lines;
}

nlohmann::ordered_json DisplayModel::to_json() const {
  nlohmann::ordered_json j;
  j["robots"] = nlohmann::ordered_json::object();
  for (const auto& [id, v] : robots_) {
    nlohmann::ordered_json r;
    r["instructions"] = v.instructions;
    r["changes"] = v.changes;
    r["erroneous_actions"] = v.erroneous_actions;
    if (v.have_instruction) r["instruction"] = instruction_json(v.instruction);
    if (v.have_joystick) {
      nlohmann::ordered_json axes = nlohmann::ordered_json::array();
      for (const auto& a : v.joystick.axes()) {
        axes.push_back({{"stick", a.stick()}, {"axis", a.axis()}, {"deflection", a.deflection()}});
      }
      r["joystick"] = {{"stamp", v.joystick.stamp()}, {"pattern", v.joystick.pattern()},
                       {"axes", axes}};
    }
    j["robots"][id] = r;
  }
  j["services"] = nlohmann::ordered_json::object();
  for (const auto& [name, s] : services_) {
    nlohmann::ordered_json c = nlohmann::ordered_json::object();
    for (const auto& counter : s.counters()) c[counter.name()] = counter.value();
    j["services"][name] = {{"host", s.host()},
                           {"pid", s.pid()},
                           {"state", to_string(s.state())},
                           {"policy_version", s.policy_version()},
                           {"last_error", s.last_error()},
                           {"counters", c}};
  }
  return j;
}

}  // namespace coteach::display
