// The simulator node's wire forms: messages to the operators' plain inputs and back, and the
// novice's summary file.
#include <spdlog/fmt/fmt.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

#include "sim_node.hpp"

namespace coteach::sim_node {

std::vector<double> axis_deflections(const ControlPattern& pattern,
                                     const std::vector<msg::StickCommand>& sticks) {
  std::vector<double> d(pattern.axes.size(), 0.0);
  for (std::size_t a = 0; a < d.size(); ++a) {
    for (const msg::StickCommand& c : sticks) {
      if (c.stick() == pattern.axes[a].stick && c.axis() == pattern.axes[a].axis) {
        d[a] = std::clamp(c.deflection(), -1.0, 1.0);
      }
    }
  }
  return d;
}

msg::JoystickInput make_joystick(const std::string& robot_id, double stamp,
                                 const ControlPattern& pattern,
                                 const std::vector<double>& deflections) {
  msg::JoystickInput j;
  j.robot_id(robot_id);
  j.stamp(stamp);
  j.pattern(pattern.name);
  std::vector<msg::StickCommand> axes;
  for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
    msg::StickCommand c;
    c.stick(pattern.axes[a].stick);
    c.axis(pattern.axes[a].axis);
    c.deflection(a < deflections.size() ? deflections[a] : 0.0);
    axes.push_back(std::move(c));
  }
  j.axes(std::move(axes));
  return j;
}

sim::InstructionInput instruction_input(const msg::Instruction& ins,
                                        const ControlPattern& pattern) {
  return {ins.status() == msg::INSTRUCTION_OK, axis_deflections(pattern, ins.sticks()),
          ins.current_primitive(), ins.erroneous(), ins.source_sequence(), ins.policy_version()};
}

std::string summary_yaml(const SimNodeConfig& config, const study::NoviceTotals& t,
                         double wall) {
  const study::SessionMetrics& m = t.metrics;
  auto num = [](double v) { return std::isnan(v) ? std::string(".nan") : fmt::format("{:.3f}", v); };
  const double answered =
      t.samples ? static_cast<double>(t.answered) / static_cast<double>(t.samples) : 0.0;
  YAML::Emitter out;
  out << YAML::Comment("coteach-sim, operator: novice (docs/deployment.md); totals so far")
      << YAML::BeginMap;
  auto put = [&out](const char* key, const auto& value, const char* comment = nullptr) {
    out << YAML::Key << key << YAML::Value << value;
    if (comment) out << YAML::Comment(comment);
  };
  put("robot_id", config.robot_id);
  put("display", config.novice_display);
  put("sessions", t.sessions);
  put("cycles", m.cycles);
  put("cycles_completed", m.completed);
  put("cycle_time_mean", num(m.cycle_time), "[s] simulated");
  put("actions_per_cycle", num(m.primitives), "changes of the operator's primitive");
  put("erroneous_actions_per_cycle", num(m.erroneous));
  put("dump_height_mean", num(m.dump_height), "[m] above the truck bed");
  put("spills", m.spills);
  put("policy_version", t.policy_version);
  put("instructions", t.instructions);
  put("instructions_per_second", num(static_cast<double>(t.instructions) / wall),
      "received, wall clock");
  put("answered_fraction", num(answered), "samples answered before the next one");
  put("simulated_time", num(t.simulated), "[s]");
  put("wall_time", num(wall), ("[s] (speed " + num(config.speed) + ")").c_str());
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace coteach::sim_node
