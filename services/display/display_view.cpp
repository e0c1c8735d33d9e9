#include "display_view.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "display_model.hpp"

namespace coteach::display {
namespace {

/// "slow" / "medium" / "fast" below, between and above the two steps; "60 %" without steps.
std::string magnitude(double x, const std::vector<double>& steps) {
  const double m = std::abs(x);
  if (steps.size() != 2) return std::to_string(std::lround(m * 100.0)) + " %";
  return m < steps[0] ? "slow" : m < steps[1] ? "medium" : "fast";
}

/// The words for a deflection of axis a: "boom up medium" ("boom up 60 %"), "boom still".
std::string words(const AxisLayout& a, const JointLayout& j, double deflection,
                  const ViewOptions& o, bool desired) {
  if (std::abs(deflection) <= o.deadzone) return (desired ? "hold " : "") + j.name +
                                                 (desired ? "" : " still");
  return (deflection > 0 ? a.positive_words : a.negative_words) + " " +
         magnitude(deflection, o.magnitude_steps);
}

const char* status_text(msg::InstructionStatus s) {
  switch (s) {
    case msg::INSTRUCTION_OK: return "";
    case msg::INSTRUCTION_NO_POLICY: return "no policy yet";
    case msg::INSTRUCTION_NO_TASK: return "no task configuration";
    case msg::INSTRUCTION_STALE_STATE: return "robot state lost";
    case msg::INSTRUCTION_BAD_STATE: return "robot state rejected";
  }
  return "unknown status";
}

nlohmann::ordered_json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

std::optional<double> finite(double v) {
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

nlohmann::ordered_json state_json(const double (&s)[4]) {
  return {{"x", s[0]}, {"y", s[1]}, {"z", s[2]}, {"pitch", s[3]}};
}

TargetView target_view(const msg::InstructionTarget& t) {
  TargetView v;
  v.subgoal = t.subgoal();
  v.object = t.object();
  const msg::ObjectFramePose* poses[2] = {&t.pose(), &t.offset()};
  double* out[2] = {v.pose, v.offset};
  for (int i = 0; i < 2; ++i) {
    const msg::ObjectFramePose& p = *poses[i];
    const double values[4] = {p.x(), p.y(), p.z(), p.pitch()};
    for (int k = 0; k < 4; ++k) out[i][k] = std::isfinite(values[k]) ? values[k] : 0.0;
  }
  v.distance = finite(t.distance());
  v.pitch_error = finite(t.pitch_error());
  if (std::isfinite(t.progress())) v.progress = std::clamp(t.progress(), 0.0, 1.0);
  v.timed = t.timed();
  if (v.timed && std::isfinite(t.time_remaining())) {
    v.time_remaining = std::max(0.0, t.time_remaining());
  }
  return v;
}

}  // namespace

std::string fixed(double v, int decimals) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v + 0.0, std::chars_format::fixed, decimals);
  return std::string(buf, r.ptr);
}

const char* to_string(StickState s) {
  switch (s) {
    case StickState::kNone: return "none";
    case StickState::kUnknown: return "unknown";
    case StickState::kMatch: return "match";
    case StickState::kMismatch: return "mismatch";
  }
  return "none";
}

Layout make_layout(const RobotModel& robot, const std::string& pattern) {
  const ControlPattern* p = robot.find_pattern(pattern);
  if (p == nullptr) {
    throw std::invalid_argument("robot '" + robot.name + "' has no control pattern '" + pattern +
                                "'");
  }
  Layout l;
  l.robot_name = robot.name;
  l.pattern = p->name;
  l.patterns = robot.control_patterns;
  for (const JointSpec& j : robot.joints) {
    JointLayout jl;
    jl.name = j.name;
    jl.positive_action = j.positive_action.empty() ? j.name + " positive" : j.positive_action;
    jl.negative_action = j.negative_action.empty() ? j.name + " negative" : j.negative_action;
    jl.max_velocity = j.max_velocity > 0.0 ? j.max_velocity : 1.0;
    l.joints.push_back(std::move(jl));
  }
  std::vector<bool> on_stick(robot.dof(), false);
  for (const StickAxis& s : p->axes) {
    if (s.joint >= robot.dof()) continue;
    on_stick[s.joint] = true;
    AxisLayout a;
    a.stick = s.stick;
    a.axis = s.axis;
    a.joint = s.joint;
    a.sign = s.sign < 0 ? -1.0 : 1.0;
    const JointLayout& j = l.joints[s.joint];
    a.positive_words = a.sign > 0 ? j.positive_action : j.negative_action;
    a.negative_words = a.sign > 0 ? j.negative_action : j.positive_action;
    auto it = std::find_if(l.sticks.begin(), l.sticks.end(),
                           [&](const StickLayout& st) { return st.name == s.stick; });
    if (it == l.sticks.end()) {
      l.sticks.push_back({s.stick, {}});
      it = std::prev(l.sticks.end());
    }
    it->axes.push_back(l.axes.size());
    l.axes.push_back(std::move(a));
  }
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    if (on_stick[j]) continue;
    AxisLayout a;
    a.joint = j;
    a.positive_words = l.joints[j].positive_action;
    a.negative_words = l.joints[j].negative_action;
    l.axes.push_back(std::move(a));
  }
  return l;
}

std::vector<double> joystick_joint_fractions(const Layout& layout,
                                             const msg::JoystickInput& joystick) {
  std::vector<double> fractions(layout.joints.size(), 0.0);
  const ControlPattern* pattern = nullptr;
  for (const auto& p : layout.patterns) {
    if (p.name == joystick.pattern()) pattern = &p;
  }
  if (pattern == nullptr) {
    for (const auto& p : layout.patterns) {
      if (p.name == layout.pattern) pattern = &p;
    }
  }
  if (pattern == nullptr) return fractions;
  for (const StickAxis& a : pattern->axes) {
    if (a.joint >= fractions.size()) continue;
    for (const msg::StickCommand& c : joystick.axes()) {
      if (c.stick() != a.stick || c.axis() != a.axis || !std::isfinite(c.deflection())) continue;
      fractions[a.joint] += (a.sign < 0 ? -1.0 : 1.0) * std::clamp(c.deflection(), -1.0, 1.0);
    }
  }
  for (double& f : fractions) f = std::clamp(f, -1.0, 1.0);
  return fractions;
}

bool deflection_matches(double desired, double actual, const ViewOptions& o) {
  if (std::abs(desired) <= o.deadzone) return std::abs(actual) <= o.deadzone;
  if (std::abs(actual) <= o.deadzone || (actual > 0) != (desired > 0)) return false;
  return std::abs(actual - desired) <=
         std::max(o.match_band * std::abs(desired), ViewOptions::kMinTolerance);
}

msg::JoystickInput parse_browser_joystick(const Layout& layout, const std::string& body) {
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw std::invalid_argument("body is not a JSON object");
  if (!j.contains("axes") || !j["axes"].is_array()) {
    throw std::invalid_argument("'axes' must be an array");
  }
  if (j["axes"].size() > layout.axes.size()) throw std::invalid_argument("too many axes");
  msg::JoystickInput out;
  out.pattern(layout.pattern);
  std::vector<msg::StickCommand> axes;
  for (std::size_t i = 0; i < j["axes"].size(); ++i) {
    const auto& a = j["axes"][i];
    const std::string at = "axes[" + std::to_string(i) + "]";
    if (!a.is_object() || !a.contains("stick") || !a["stick"].is_string() ||
        !a.contains("axis") || !a["axis"].is_string() || !a.contains("deflection") ||
        !a["deflection"].is_number()) {
      throw std::invalid_argument(at + ": needs stick (string), axis (string), deflection (number)");
    }
    const std::string stick = a["stick"].get<std::string>();
    const std::string axis = a["axis"].get<std::string>();
    const double d = a["deflection"].get<double>();
    if (!std::isfinite(d) || d < -1.0 || d > 1.0) {
      throw std::invalid_argument(at + ".deflection: must be in [-1, 1]");
    }
    const bool known = std::any_of(layout.axes.begin(), layout.axes.end(), [&](const auto& l) {
      return !l.stick.empty() && l.stick == stick && l.axis == axis;
    });
    if (!known) {
      throw std::invalid_argument(at + ": no axis '" + stick + "." + axis + "' in pattern '" +
                                  layout.pattern + "'");
    }
    msg::StickCommand c;
    c.stick(stick);
    c.axis(axis);
    c.deflection(d);
    axes.push_back(std::move(c));
  }
  out.axes(std::move(axes));
  return out;
}

std::string primitive_words(const Layout& layout, const std::string& digits) {
  if (digits.size() != layout.joints.size()) return "";
  std::string out;
  for (std::size_t j = 0; j < digits.size(); ++j) {
    const char d = digits[j];
    if (d != '1' && d != '2' && d != '3') return "";
    if (d == '2') continue;
    if (!out.empty()) out += ", ";
    out += d == '1' ? layout.joints[j].positive_action : layout.joints[j].negative_action;
  }
  return out.empty() ? "hold still" : out;
}

std::string until_text(const TargetView& t, const std::string& tool_name) {
  if (t.timed) {
    return t.time_remaining ? "for " + fixed(*t.time_remaining, 1) + " s more" : "";
  }
  if (t.subgoal < 0) return "";
  std::string s = "until the " + tool_name + " is at ";
  s += t.object.empty() ? "subgoal " + std::to_string(t.subgoal) : "the " + t.object + " target";
  if (t.distance) s += " — " + fixed(std::max(0.0, *t.distance), 2) + " m to go";
  return s;
}

bool direction_matches(double desired, double actual, const ViewOptions& o) {
  if (std::abs(desired) <= o.deadzone) return std::abs(actual) <= o.deadzone;
  return std::abs(actual) > o.deadzone && (actual > 0) == (desired > 0);
}

namespace {

// Status, ages and whether the instruction guides: what the frame says before any axis.
void fill_status(Frame& f, const FrameInput& in, const ViewOptions& o) {
  f.robot_id = in.robot_id;
  const msg::Instruction* ins = in.instruction;
  if (ins != nullptr) {
    f.have_instruction = true;
    f.status = to_string(ins->status());
    f.status_text = status_text(ins->status());
    f.policy_version = ins->policy_version();
    f.subgoal = ins->subgoal();
    f.instructed = ins->instructed_primitive();
    f.confidence = ins->confidence();
    f.instruction_age = in.instruction_age;
    f.instruction_stale = !(in.instruction_age <= o.stale_after);
  } else {
    f.status = "none";
    f.status_text = in.robot_id.empty() ? "waiting for a robot" : "waiting for instructions";
  }
  if (in.joystick != nullptr) {
    f.joystick_age = in.joystick_age;
    f.joystick_stale = !(in.joystick_age <= o.stale_after);
  }
  f.guidance = ins != nullptr && !f.instruction_stale && ins->status() == msg::INSTRUCTION_OK;
}

// Desired (from the instruction) and actual (from the joystick) deflection of every axis.
void fill_axes(Frame& f, const Layout& layout, const FrameInput& in, const ViewOptions& o) {
  const msg::Instruction* ins = in.instruction;
  std::vector<double> actual;
  if (in.joystick != nullptr && !f.joystick_stale) {
    actual = joystick_joint_fractions(layout, *in.joystick);
  }

  f.axes.resize(layout.axes.size());
  for (std::size_t i = 0; i < layout.axes.size(); ++i) {
    const AxisLayout& a = layout.axes[i];
    const JointLayout& j = layout.joints[a.joint];
    AxisView& v = f.axes[i];
    if (f.guidance) {
      for (const msg::JointCommand& c : ins->joints()) {
        if (c.joint() != j.name || !std::isfinite(c.magnitude())) continue;
        const double dir = c.direction() > 0 ? 1.0 : c.direction() < 0 ? -1.0 : 0.0;
        const double fraction = std::clamp(dir * std::abs(c.magnitude()) / j.max_velocity,
                                           -1.0, 1.0);
        v.desired = a.sign * fraction + 0.0;  // + 0.0: no "-0" on the page
      }
    }
    if (!actual.empty() && !a.stick.empty()) {
      v.actual = std::clamp(a.sign * actual[a.joint], -1.0, 1.0) + 0.0;
    }
    v.matched = v.desired && v.actual && deflection_matches(*v.desired, *v.actual, o);
    v.direction_matched = v.desired && v.actual && direction_matches(*v.desired, *v.actual, o);
    if (v.desired) v.desired_text = words(a, j, *v.desired, o, true);
    if (v.actual) v.actual_text = words(a, j, *v.actual, o, false);
  }
}

// One state per stick: none, unknown, match or mismatch of its axes' directions.
void fill_sticks(Frame& f, const Layout& layout) {
  for (const StickLayout& s : layout.sticks) {
    StickView sv;
    sv.name = s.name;
    bool any_desired = false, all_known = true, all_matched = true;
    for (std::size_t i : s.axes) {
      const AxisView& v = f.axes[i];
      if (!v.desired) continue;
      any_desired = true;
      all_known = all_known && v.actual.has_value();
      all_matched = all_matched && v.direction_matched;
    }
    sv.state = !any_desired  ? StickState::kNone
               : !all_known  ? StickState::kUnknown
               : all_matched ? StickState::kMatch
                             : StickState::kMismatch;
    f.sticks.push_back(std::move(sv));
  }
}

// The joints a joint goal still holds (docs/algorithms.md section 4), in the robot
// description's words: ", bucket curl 0.12 rad more". Empty when none.
std::string joint_goal_text(const Layout& layout, const msg::Instruction& instruction) {
  std::string out;
  for (const msg::JointCommand& c : instruction.joints()) {
    // More than 100 rad is no joint's way: a hostile or broken value, not shown.
    if (!(c.goal_to_go() > 0.0 && c.goal_to_go() <= 100.0) || c.direction() == 0) continue;
    for (const JointLayout& j : layout.joints) {
      if (j.name != c.joint()) continue;
      out += ", " + (c.direction() > 0 ? j.positive_action : j.negative_action) + " " +
             fixed(c.goal_to_go(), 2) + " rad more";
    }
  }
  return out;
}

// Where the instructed move ends ("until ..."), and what comes next.
void fill_target(Frame& f, const Layout& layout, const msg::Instruction& instruction,
                 const ViewOptions& o) {
  f.plan_event = instruction.plan_event();
  TargetView t = target_view(instruction.target());
  if (!t.timed && t.subgoal < 0) return;
  if (!t.object.empty()) {
    t.phase = (instruction.from_object() == t.object ? "at " : "to ") + t.object;
  }
  f.until_text = until_text(t, o.tool_name);
  if (!t.timed) f.until_text += joint_goal_text(layout, instruction);
  f.target = t;
  f.next_primitive = instruction.next_primitive();
  const std::string next = primitive_words(layout, f.next_primitive);
  if (!next.empty()) f.next_text = "then: " + next;
}

}  // namespace

Frame compute_frame(const Layout& layout, const FrameInput& in, const ViewOptions& o) {
  Frame f;
  fill_status(f, in, o);
  fill_axes(f, layout, in, o);
  fill_sticks(f, layout);
  if (f.guidance) fill_target(f, layout, *in.instruction, o);
  f.unsure = f.guidance && !(f.confidence >= o.low_confidence);
  return f;
}

void Unheeded::update(Frame& f, double now, const ViewOptions& o) {
  bool heeded = true;
  for (const AxisView& a : f.axes) {
    if (a.desired && a.actual && !a.direction_matched) heeded = false;
  }
  if (!f.guidance || heeded || f.instructed != instructed_) since_.reset();
  instructed_ = f.guidance ? f.instructed : std::string();
  if (f.guidance && !heeded && !since_) since_ = now;
  f.unheeded = since_ ? now - *since_ : 0.0;
  f.escalate = since_.has_value() && f.unheeded >= o.escalate_after;
}

nlohmann::ordered_json layout_json(const Layout& l) {
  nlohmann::ordered_json j;
  j["robot"] = l.robot_name;
  j["pattern"] = l.pattern;
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (const auto& jl : l.joints) {
    joints.push_back({{"name", jl.name},
                      {"positive_action", jl.positive_action},
                      {"negative_action", jl.negative_action},
                      {"max_velocity", jl.max_velocity}});
  }
  j["joints"] = joints;
  nlohmann::ordered_json axes = nlohmann::ordered_json::array();
  for (const auto& a : l.axes) {
    axes.push_back({{"stick", a.stick},
                    {"axis", a.axis},
                    {"joint", l.joints[a.joint].name},
                    {"sign", a.sign},
                    {"positive_words", a.positive_words},
                    {"negative_words", a.negative_words}});
  }
  j["axes"] = axes;
  nlohmann::ordered_json sticks = nlohmann::ordered_json::array();
  for (const auto& s : l.sticks) sticks.push_back({{"name", s.name}, {"axes", s.axes}});
  j["sticks"] = sticks;
  return j;
}

nlohmann::ordered_json frame_json(const Frame& f) {
  nlohmann::ordered_json j;
  j["robot_id"] = f.robot_id;
  j["have_instruction"] = f.have_instruction;
  j["status"] = f.status;
  j["status_text"] = f.status_text;
  j["policy_version"] = f.policy_version;
  j["subgoal"] = f.subgoal;
  j["instructed"] = f.instructed;
  j["confidence"] = f.confidence;
  j["unsure"] = f.unsure;
  j["unheeded"] = f.unheeded;
  j["escalate"] = f.escalate;
  j["instruction_age"] = optional_json(f.instruction_age);
  j["joystick_age"] = optional_json(f.joystick_age);
  j["instruction_stale"] = f.instruction_stale;
  j["joystick_stale"] = f.joystick_stale;
  j["stale"] = f.stale();
  j["guidance"] = f.guidance;
  nlohmann::ordered_json axes = nlohmann::ordered_json::array();
  for (const auto& a : f.axes) {
    axes.push_back({{"desired", optional_json(a.desired)},
                    {"actual", optional_json(a.actual)},
                    {"matched", a.matched},
                    {"direction_matched", a.direction_matched},
                    {"desired_text", a.desired_text},
                    {"actual_text", a.actual_text}});
  }
  j["axes"] = axes;
  nlohmann::ordered_json sticks = nlohmann::ordered_json::array();
  for (const auto& s : f.sticks) sticks.push_back({{"name", s.name}, {"state", to_string(s.state)}});
  j["sticks"] = sticks;
  j["plan_event"] = f.plan_event;
  if (f.target) {
    const TargetView& t = *f.target;
    j["target"] = {{"subgoal", t.subgoal},
                   {"object", t.object},
                   {"phase", t.phase},
                   {"pose", state_json(t.pose)},
                   {"offset", state_json(t.offset)},
                   {"distance", optional_json(t.distance)},
                   {"pitch_error", optional_json(t.pitch_error)},
                   {"progress", optional_json(t.progress)},
                   {"timed", t.timed},
                   {"time_remaining", optional_json(t.time_remaining)}};
  } else {
    j["target"] = nullptr;
  }
  j["until_text"] = f.until_text;
  j["progress"] = f.target ? optional_json(f.target->progress) : nlohmann::ordered_json(nullptr);
  j["next_primitive"] = f.next_primitive;
  j["next_text"] = f.next_text;
  return j;
}

}  // namespace coteach::display
