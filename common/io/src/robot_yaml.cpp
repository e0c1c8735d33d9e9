#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/text_file.hpp"

#include <fstream>
#include <sstream>

#include "coteach/io/error.hpp"
#include "coteach/io/hash.hpp"
#include "yaml_util.hpp"

namespace coteach::io {
namespace {

using detail::Node;
using detail::Reader;

// Joint, pattern and stick names end up in CSV column names ("boom.pos") and in messages to
// operators, so they are restricted to characters that need no quoting anywhere.
bool is_identifier(const std::string& s) {
  if (s.empty()) return false;
  for (const char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string identifier(const Reader& r, const Node& n) {
  std::string s = r.nonempty_string(n);
  if (!is_identifier(s)) {
    r.fail(n, "'" + s + "' may only contain letters, digits, '_' and '-'");
  }
  return s;
}

std::string text_without_control(const Reader& r, const Node& n) {
  std::string s = r.nonempty_string(n);
  for (const char c : s) {
    if (static_cast<unsigned char>(c) < 0x20) r.fail(n, "must not contain control characters");
  }
  return s;
}

// Bounds that keep every derived quantity (kinematics, velocity statistics, simulation steps)
// finite and every simulation bounded in time (docs/formats.md).
constexpr double kMaxLength = 1e3;         // [m] origins and the tool point
constexpr double kMaxAngle = 1e6;          // [rad] joint limits
constexpr double kMaxVelocity = 1e3;       // [rad/s]
constexpr double kMinSampleRate = 0.1;     // [Hz]
constexpr double kMaxSampleRate = 1000.0;  // [Hz]

Eigen::Vector3d vector3(const Reader& r, const Node& n, double bound) {
  const std::vector<double> v = r.numbers(n, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(std::abs(v[i]) <= bound)) {
      r.fail(r.at(n, i), "|value| must be at most " + detail::format_double(bound) + " m, found " +
                             detail::format_double(v[i]));
    }
  }
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

JointSpec parse_joint(const Reader& r, const Node& n) {
  r.check_keys(n, {"name", "limits", "max_velocity", "axis", "origin", "actions"});
  JointSpec joint;
  joint.name = identifier(r, r.get(n, "name"));

  const Node limits = r.get(n, "limits");
  const std::vector<double> lim = r.numbers(limits, 2);
  for (std::size_t i = 0; i < 2; ++i) {
    if (!(std::abs(lim[i]) <= kMaxAngle)) {
      r.fail(r.at(limits, i), "|limit| must be at most " + detail::format_double(kMaxAngle) +
                                  " rad, found " + detail::format_double(lim[i]));
    }
  }
  if (!(lim[0] < lim[1])) {
    r.fail(limits, "minimum " + detail::format_double(lim[0]) + " must be less than maximum " +
                       detail::format_double(lim[1]));
  }
  joint.min_position = lim[0];
  joint.max_position = lim[1];

  const Node vmax = r.get(n, "max_velocity");
  joint.max_velocity = r.number(vmax);
  if (!(joint.max_velocity > 0.0)) r.fail(vmax, "must be greater than 0");
  if (!(joint.max_velocity <= kMaxVelocity)) {
    r.fail(vmax, "must be at most " + detail::format_double(kMaxVelocity) + " rad/s, found " +
                     detail::format_double(joint.max_velocity));
  }

  const Node axis = r.get(n, "axis");
  Eigen::Vector3d a = vector3(r, axis, kMaxLength);
  const double norm = a.norm();
  if (!(norm > 1e-9)) r.fail(axis, "must be a non-zero vector");
  // Only normalise when needed, so that writing and re-reading an already unit axis keeps it
  // bit-identical (robot_hash stays stable across a round trip).
  if (std::abs(a.squaredNorm() - 1.0) > 1e-12) a /= norm;
  joint.axis = a;

  joint.origin = vector3(r, r.get(n, "origin"), kMaxLength);

  const Node actions = r.get(n, "actions");
  r.check_keys(actions, {"positive", "negative"});
  joint.positive_action = text_without_control(r, r.get(actions, "positive"));
  joint.negative_action = text_without_control(r, r.get(actions, "negative"));
  return joint;
}

ControlPattern parse_pattern(const Reader& r, const std::string& name, const Node& n,
                             const RobotModel& robot) {
  ControlPattern pattern;
  pattern.name = name;
  const std::size_t count = r.size(n);
  if (count == 0) r.fail(n, "a control pattern needs at least one stick axis");
  std::vector<Node> nodes;
  for (std::size_t i = 0; i < count; ++i) {
    const Node item = r.at(n, i);
    r.check_keys(item, {"stick", "axis", "joint", "sign"});
    StickAxis axis;
    const Node stick_node = r.get(item, "stick");
    axis.stick = identifier(r, stick_node);
    const Node axis_node = r.get(item, "axis");
    axis.axis = r.string(axis_node);
    if (axis.axis != "x" && axis.axis != "y") {
      r.fail(axis_node, "must be x or y, found '" + axis.axis + "'");
    }
    const Node joint_node = r.get(item, "joint");
    const std::string joint = r.nonempty_string(joint_node);
    const auto index = robot.joint_index(joint);
    if (!index) r.fail(joint_node, "no joint named '" + joint + "'");
    axis.joint = *index;
    const Node sign_node = r.get(item, "sign");
    axis.sign = r.number(sign_node);
    if (axis.sign != 1.0 && axis.sign != -1.0) r.fail(sign_node, "must be 1 or -1");
    for (std::size_t k = 0; k < pattern.axes.size(); ++k) {
      const StickAxis& other = pattern.axes[k];
      if (other.joint == axis.joint) {
        r.fail(joint_node, "joint '" + joint + "' is already driven by " + nodes[k].path);
      }
      if (other.stick == axis.stick && other.axis == axis.axis) {
        r.fail(axis_node, "stick axis " + axis.stick + "." + axis.axis + " is already used by " +
                              nodes[k].path);
      }
    }
    pattern.axes.push_back(axis);
    nodes.push_back(item);
  }
  return pattern;
}


}  // namespace

RobotModel parse_robot(const std::string& yaml_text, const std::string& source_name) {
  const Reader r(source_name);
  const Node root = r.parse(yaml_text);
  r.check_keys(root, {"name", "sample_rate", "joints", "tool", "control_patterns"});

  RobotModel robot;
  robot.name = text_without_control(r, r.get(root, "name"));

  const Node rate = r.get(root, "sample_rate");
  robot.sample_rate = r.number(rate);
  if (!(robot.sample_rate > 0.0)) r.fail(rate, "must be greater than 0");
  if (!(robot.sample_rate >= kMinSampleRate && robot.sample_rate <= kMaxSampleRate)) {
    r.fail(rate, "must be in [" + detail::format_double(kMinSampleRate) + ", " +
                     detail::format_double(kMaxSampleRate) + "] Hz, found " +
                     detail::format_double(robot.sample_rate));
  }

  const Node joints = r.get(root, "joints");
  const std::size_t dof = r.size(joints);
  if (dof == 0 || dof > kMaxJoints) {
    r.fail(joints, "a robot needs 1 to " + std::to_string(kMaxJoints) + " joints, found " +
                       std::to_string(dof));
  }
  for (std::size_t j = 0; j < dof; ++j) {
    const Node item = r.at(joints, j);
    JointSpec joint = parse_joint(r, item);
    if (const auto previous = robot.joint_index(joint.name)) {
      r.fail(r.get(item, "name"), "duplicate joint name '" + joint.name + "' (also joints[" +
                                      std::to_string(*previous) + "])");
    }
    robot.joints.push_back(std::move(joint));
  }

  robot.tool = vector3(r, r.get(root, "tool"), kMaxLength);

  const Node patterns = r.get(root, "control_patterns");
  const auto entries = r.entries(patterns);
  if (entries.empty()) r.fail(patterns, "at least one control pattern is required");
  for (const auto& [name, node] : entries) {
    if (!is_identifier(name)) {
      r.fail(node, "pattern name '" + name + "' may only contain letters, digits, '_' and '-'");
    }
    robot.control_patterns.push_back(parse_pattern(r, name, node, robot));
  }
  return robot;
}

RobotModel load_robot(const std::filesystem::path& path) {
  return parse_robot(read_text_file(path, InputKind::kRobot), path.string());
}

std::string robot_to_yaml(const RobotModel& robot) {
  using detail::flow_vector;
  using detail::format_double;
  using detail::yaml_string;
  std::string out;
  out += "name: " + yaml_string(robot.name) + "\n";
  out += "sample_rate: " + format_double(robot.sample_rate) + "\n";
  out += "joints:\n";
  for (const JointSpec& j : robot.joints) {
    out += "  - name: " + yaml_string(j.name) + "\n";
    out += "    limits: [" + format_double(j.min_position) + ", " + format_double(j.max_position) +
           "]\n";
    out += "    max_velocity: " + format_double(j.max_velocity) + "\n";
    out += "    axis: " + flow_vector(j.axis) + "\n";
    out += "    origin: " + flow_vector(j.origin) + "\n";
    out += "    actions: {positive: " + yaml_string(j.positive_action) +
           ", negative: " + yaml_string(j.negative_action) + "}\n";
  }
  out += "tool: " + flow_vector(robot.tool) + "\n";
  out += "control_patterns:\n";
  for (const ControlPattern& p : robot.control_patterns) {
    out += "  " + yaml_string(p.name) + ":\n";
    for (const StickAxis& a : p.axes) {
      const std::string joint =
          a.joint < robot.joints.size() ? robot.joints[a.joint].name : std::to_string(a.joint);
      out += "    - {stick: " + yaml_string(a.stick) + ", axis: " + yaml_string(a.axis) +
             ", joint: " + yaml_string(joint) + ", sign: " + (a.sign < 0 ? "-1" : "1") + "}\n";
    }
  }
  return out;
}

std::string robot_hash(const RobotModel& robot) { return sha256_hex(robot_to_yaml(robot)); }

}  // namespace coteach::io
