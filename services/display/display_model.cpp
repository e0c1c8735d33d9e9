#include "display_model.hpp"

#include "coteach/io/input_file.hpp"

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

std::string json_text(const nlohmann::ordered_json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

namespace {

// Ids and texts from the wire in log lines: cut, so a 1 MiB id does not make a 1 MiB line.
std::string cut(const std::string& text) { return io::excerpt(text, 64); }

}  // namespace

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
                      {"magnitude", c.magnitude()}, {"goal_to_go", c.goal_to_go()}});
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
  j["from_object"] = m.from_object();
  return j;
}

msg::Instruction bounded(const msg::Instruction& in) {
  constexpr std::size_t kMaxJoints = 32;  // the IDL's bound on joints and sticks
  constexpr std::size_t kMaxRanked = 32;
  msg::Instruction m = in;
  if (m.joints().size() > kMaxJoints) m.joints().resize(kMaxJoints);
  if (m.sticks().size() > kMaxJoints) m.sticks().resize(kMaxJoints);
  if (m.ranked().size() > kMaxRanked) m.ranked().resize(kMaxRanked);
  for (auto& j : m.joints()) j.joint(cut(j.joint()));
  for (auto& st : m.sticks()) {
    st.stick(cut(st.stick()));
    st.axis(cut(st.axis()));
  }
  for (auto& r : m.ranked()) r = cut(r);
  m.instructed_primitive(cut(m.instructed_primitive()));
  m.current_primitive(cut(m.current_primitive()));
  m.next_primitive(cut(m.next_primitive()));
  m.plan_event(cut(m.plan_event()));
  m.target().object(cut(m.target().object()));
  m.from_object(cut(m.from_object()));
  return m;
}

std::vector<std::string> DisplayModel::update(const msg::Instruction& m) {
  std::vector<std::string> lines;
  if (!robots_.contains(m.robot_id()) && robots_.size() >= kMaxTracked) {
    if (ignored_++ == 0) lines.push_back("more than " + std::to_string(kMaxTracked) +
                                         " robots: robot '" + cut(m.robot_id()) + "' ignored");
    return lines;
  }
  RobotView& v = robots_[m.robot_id()];
  const bool first = !v.have_instruction;
  const msg::Instruction& before = v.instruction;
  if (first || before.status() != m.status()) {
    lines.push_back("robot '" + cut(m.robot_id()) + "': " + to_string(m.status()));
  }
  if (!first && before.policy_version() != m.policy_version()) {
    lines.push_back("robot '" + cut(m.robot_id()) + "': policy version " +
                    std::to_string(before.policy_version()) + " -> " +
                    std::to_string(m.policy_version()));
  }
  if (m.status() == msg::INSTRUCTION_OK &&
      (first || before.instructed_primitive() != m.instructed_primitive())) {
    ++v.changes;
    lines.push_back("robot '" + cut(m.robot_id()) + "': do " + cut(m.instructed_primitive()) +
                    " (confidence " + std::to_string(m.confidence()) + ")");
  }
  if (m.erroneous() && (first || !before.erroneous())) {
    ++v.erroneous_actions;
    lines.push_back("robot '" + cut(m.robot_id()) + "': erroneous action " +
                    cut(m.current_primitive()));
  }
  v.instruction = bounded(m);
  v.have_instruction = true;
  ++v.instructions;
  return lines;
}

std::vector<std::string> DisplayModel::update(const msg::JoystickInput& j) {
  if (!robots_.contains(j.robot_id()) && robots_.size() >= kMaxTracked) {
    ++ignored_;
    return {};
  }
  RobotView& v = robots_[j.robot_id()];
  v.joystick = j;
  v.have_joystick = true;
  return {};
}

std::vector<std::string> DisplayModel::update(const msg::ServiceStatus& s) {
  std::vector<std::string> lines;
  auto it = services_.find(s.name());
  if (it == services_.end() && services_.size() >= kMaxTracked) {
    if (ignored_++ == 0) lines.push_back("more than " + std::to_string(kMaxTracked) +
                                         " services: service '" + cut(s.name()) + "' ignored");
    return lines;
  }
  // Kept bounded: the first kMaxCounters counters, the host and error cut.
  msg::ServiceStatus kept = s;
  if (kept.counters().size() > kMaxCounters) kept.counters().resize(kMaxCounters);
  kept.host(cut(s.host()));
  kept.last_error(io::excerpt(s.last_error(), 512));
  kept.security(cut(s.security()));
  if (it == services_.end() || it->second.state() != kept.state() ||
      it->second.last_error() != kept.last_error()) {
    lines.push_back("service '" + cut(s.name()) + "' on " + kept.host() + ": " +
                    to_string(s.state()) +
                    (kept.last_error().empty() ? "" : " (" + kept.last_error() + ")"));
  }
  services_[s.name()] = std::move(kept);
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
                           {"security", s.security()},
                           {"counters", c}};
  }
  return j;
}

}  // namespace coteach::display
