// Robot description files: the shipped robots load, kinematics match hand calculations, every
// bad input is reported with file, line and field.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>

#include "coteach/io/error.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace {

using coteach::RobotModel;
using coteach::io::InputError;

const std::filesystem::path kRobots = std::filesystem::path(COTEACH_SOURCE_DIR) / "config/robots";

// Line numbers below refer to this text.
const std::string kBase =
    "name: test-robot\n"                                  // 1
    "sample_rate: 25.0\n"                                 // 2
    "joints:\n"                                           // 3
    "  - name: a\n"                                       // 4
    "    limits: [-1.0, 1.0]\n"                           // 5
    "    max_velocity: 0.5\n"                             // 6
    "    axis: [0, 0, 1]\n"                               // 7
    "    origin: [0, 0, 0.1]\n"                           // 8
    "    actions: {positive: a up, negative: a down}\n"   // 9
    "  - name: b\n"                                       // 10
    "    limits: [-1.0, 1.0]\n"                           // 11
    "    max_velocity: 0.5\n"                             // 12
    "    axis: [0, -1, 0]\n"                              // 13
    "    origin: [0.3, 0, 0]\n"                           // 14
    "    actions: {positive: b up, negative: b down}\n"   // 15
    "tool: [0.1, 0, 0]\n"                                 // 16
    "control_patterns:\n"                                 // 17
    "  p:\n"                                              // 18
    "    - {stick: left, axis: x, joint: a, sign: -1}\n"  // 19
    "    - {stick: left, axis: y, joint: b, sign: 1}\n";  // 20

// kBase with line `line` (1-based) replaced by `text` (which may hold several lines or none).
std::string with_line(int line, const std::string& text) {
  std::istringstream in(kBase);
  std::string out;
  std::string l;
  for (int n = 1; std::getline(in, l); ++n) {
    if (n == line) {
      if (!text.empty()) out += text + "\n";
    } else {
      out += l + "\n";
    }
  }
  return out;
}

// Runs parse_robot and checks that it fails naming source, line and field.
void expect_error(const std::string& yaml, int line, const std::string& field,
                  const std::string& message_part = "") {
  SCOPED_TRACE(yaml);
  try {
    coteach::io::parse_robot(yaml, "robot-under-test.yaml");
    ADD_FAILURE() << "expected InputError for field '" << field << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "robot-under-test.yaml");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("robot-under-test.yaml:" + std::to_string(line) + ":"), std::string::npos)
        << what;
    if (!field.empty()) {
      EXPECT_NE(what.find("field '" + field + "'"), std::string::npos) << what;
    }
    if (!message_part.empty()) {
      EXPECT_NE(what.find(message_part), std::string::npos) << what;
    }
  }
}

TEST(RobotYaml, BaseTextIsValid) {
  const RobotModel r = coteach::io::parse_robot(kBase, "base.yaml");
  EXPECT_EQ(r.name, "test-robot");
  ASSERT_EQ(r.dof(), 2u);
  EXPECT_EQ(r.joints[1].positive_action, "b up");
}

TEST(RobotYaml, LoadsExcavator) {
  const RobotModel r = coteach::io::load_robot(kRobots / "excavator.yaml");
  EXPECT_EQ(r.name, "excavator-1-14");
  EXPECT_DOUBLE_EQ(r.sample_rate, 25.0);
  ASSERT_EQ(r.dof(), 4u);
  const char* names[] = {"swing", "boom", "arm", "bucket"};
  for (std::size_t j = 0; j < 4; ++j) EXPECT_EQ(r.joints[j].name, names[j]);
  EXPECT_EQ(r.joints[0].axis, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(r.joints[1].axis, Eigen::Vector3d(0, -1, 0));
  EXPECT_DOUBLE_EQ(r.joints[2].min_position, -2.7);
  EXPECT_DOUBLE_EQ(r.joints[2].max_position, -0.3);
  EXPECT_DOUBLE_EQ(r.joints[3].max_velocity, 1.2);
  EXPECT_EQ(r.joints[2].positive_action, "arm out");
  EXPECT_EQ(r.joints[3].negative_action, "bucket curl");
  EXPECT_EQ(r.tool, Eigen::Vector3d(0.10, 0, 0));

  const coteach::ControlPattern* iso = r.find_pattern("iso");
  const coteach::ControlPattern* sae = r.find_pattern("sae");
  ASSERT_NE(iso, nullptr);
  ASSERT_NE(sae, nullptr);
  const auto drives = [&](const coteach::ControlPattern& p, const std::string& stick,
                          const std::string& axis) -> std::pair<std::string, double> {
    for (const auto& a : p.axes) {
      if (a.stick == stick && a.axis == axis) return {r.joints[a.joint].name, a.sign};
    }
    return {"", 0.0};
  };
  using P = std::pair<std::string, double>;
  EXPECT_EQ(drives(*iso, "left", "x"), P("swing", -1.0));
  EXPECT_EQ(drives(*iso, "left", "y"), P("arm", 1.0));
  EXPECT_EQ(drives(*iso, "right", "y"), P("boom", -1.0));
  EXPECT_EQ(drives(*iso, "right", "x"), P("bucket", 1.0));
  EXPECT_EQ(drives(*sae, "left", "x"), P("swing", -1.0));
  EXPECT_EQ(drives(*sae, "left", "y"), P("boom", -1.0));
  EXPECT_EQ(drives(*sae, "right", "y"), P("arm", 1.0));
  EXPECT_EQ(drives(*sae, "right", "x"), P("bucket", 1.0));
}

TEST(RobotYaml, LoadsWheelLoaderAndArm6) {
  const RobotModel loader = coteach::io::load_robot(kRobots / "wheel_loader.yaml");
  ASSERT_EQ(loader.dof(), 2u);
  EXPECT_EQ(loader.joints[0].name, "lift");
  EXPECT_EQ(loader.joints[1].name, "tilt");
  ASSERT_EQ(loader.control_patterns.size(), 1u);
  EXPECT_EQ(loader.control_patterns[0].name, "single");
  for (const auto& a : loader.control_patterns[0].axes) EXPECT_EQ(a.stick, "left");

  const RobotModel arm = coteach::io::load_robot(kRobots / "arm6.yaml");
  ASSERT_EQ(arm.dof(), 6u);
  const coteach::ControlPattern* dual = arm.find_pattern("dual");
  ASSERT_NE(dual, nullptr);
  EXPECT_EQ(dual->axes.size(), 6u);
  std::size_t aux = 0;
  for (const auto& a : dual->axes) aux += a.stick == "aux";
  EXPECT_EQ(aux, 2u);
}

TEST(RobotYaml, ExcavatorKinematicsBoomOnly) {
  const RobotModel r = coteach::io::load_robot(kRobots / "excavator.yaml");
  const double boom = 0.5;
  const double q[4] = {0.0, boom, 0.0, 0.0};
  const coteach::Pose p = r.forward_kinematics(q);
  // Swing origin 0.10 up, boom foot (0.03, 0, 0.05), then boom + arm + tool = 0.70 m straight
  // along the boom direction, raised by the boom angle.
  EXPECT_NEAR(p.x(), 0.03 + 0.70 * std::cos(boom), 1e-12);
  EXPECT_NEAR(p.y(), 0.0, 1e-12);
  EXPECT_NEAR(p.z(), 0.15 + 0.70 * std::sin(boom), 1e-12);
  EXPECT_NEAR(p(3), boom, 1e-12);
}

TEST(RobotYaml, ExcavatorKinematicsGeneralConfiguration) {
  const RobotModel r = coteach::io::load_robot(kRobots / "excavator.yaml");
  const double s = 0.3, b = 0.4, a = -1.2, k = 0.5;
  const double q[4] = {s, b, a, k};
  const coteach::Pose p = r.forward_kinematics(q);
  const double reach =
      0.03 + 0.40 * std::cos(b) + 0.20 * std::cos(b + a) + 0.10 * std::cos(b + a + k);
  const double height =
      0.15 + 0.40 * std::sin(b) + 0.20 * std::sin(b + a) + 0.10 * std::sin(b + a + k);
  EXPECT_NEAR(p.x(), reach * std::cos(s), 1e-12);
  EXPECT_NEAR(p.y(), reach * std::sin(s), 1e-12);  // positive swing = to the left (+y)
  EXPECT_NEAR(p.z(), height, 1e-12);
  EXPECT_NEAR(p(3), b + a + k, 1e-12);
}

TEST(RobotYaml, CanonicalYamlRoundTripsAndHashIsStable) {
  for (const char* file : {"excavator.yaml", "wheel_loader.yaml", "arm6.yaml"}) {
    SCOPED_TRACE(file);
    const RobotModel r = coteach::io::load_robot(kRobots / file);
    const std::string text = coteach::io::robot_to_yaml(r);
    const RobotModel again = coteach::io::parse_robot(text, "canonical.yaml");
    EXPECT_EQ(coteach::io::robot_to_yaml(again), text);
    EXPECT_EQ(coteach::io::robot_hash(again), coteach::io::robot_hash(r));
    EXPECT_EQ(coteach::io::robot_hash(r).size(), 64u);
    ASSERT_EQ(again.dof(), r.dof());
    for (std::size_t j = 0; j < r.dof(); ++j) {
      EXPECT_EQ(again.joints[j].axis, r.joints[j].axis);
      EXPECT_EQ(again.joints[j].origin, r.joints[j].origin);
      EXPECT_EQ(again.joints[j].min_position, r.joints[j].min_position);
    }
  }
}

TEST(RobotYaml, HashIgnoresFormattingButNotContent) {
  const RobotModel a = coteach::io::parse_robot(kBase, "a.yaml");
  const RobotModel b =
      coteach::io::parse_robot("# a comment\n" + with_line(2, "sample_rate: 25"), "b.yaml");
  EXPECT_EQ(coteach::io::robot_hash(a), coteach::io::robot_hash(b));
  const RobotModel c = coteach::io::parse_robot(with_line(6, "    max_velocity: 0.6"), "c.yaml");
  EXPECT_NE(coteach::io::robot_hash(a), coteach::io::robot_hash(c));
}

TEST(RobotYaml, AxisIsNormalised) {
  const RobotModel r = coteach::io::parse_robot(with_line(7, "    axis: [0, 0, 2]"), "n.yaml");
  EXPECT_EQ(r.joints[0].axis, Eigen::Vector3d(0, 0, 1));
  const RobotModel s = coteach::io::parse_robot(with_line(7, "    axis: [1, 1, 0]"), "n.yaml");
  EXPECT_NEAR(s.joints[0].axis.norm(), 1.0, 1e-15);
  EXPECT_NEAR(s.joints[0].axis.x(), std::sqrt(0.5), 1e-15);
}

TEST(RobotYaml, RejectsUnknownAndMissingKeys) {
  expect_error(with_line(6, "    velocity: 0.5"), 6, "joints[0].velocity", "unknown key");
  expect_error(with_line(1, "name: x\ncolour: red"), 2, "colour", "unknown key");
  expect_error(with_line(12, ""), 10, "joints[1].max_velocity", "missing");
  expect_error(with_line(16, ""), 1, "tool", "missing");
  expect_error(with_line(9, "    actions: {positive: a up}"), 9, "joints[0].actions.negative",
               "missing");
}

TEST(RobotYaml, RejectsBadJointCount) {
  expect_error("name: r\nsample_rate: 25\njoints: []\ntool: [0, 0, 0]\ncontrol_patterns: {p: []}\n",
               3, "joints", "1 to 32 joints");
  std::string many = "name: r\nsample_rate: 25\njoints:\n";
  for (int j = 0; j < 33; ++j) {
    many += "  - {name: j" + std::to_string(j) +
            ", limits: [-1, 1], max_velocity: 1, axis: [0, 0, 1], origin: [0, 0, 0], "
            "actions: {positive: p, negative: n}}\n";
  }
  many +=
      "tool: [0, 0, 0]\ncontrol_patterns:\n  p:\n    - {stick: l, axis: x, joint: j0, sign: 1}\n";
  expect_error(many, 4, "joints", "found 33");
}

TEST(RobotYaml, RejectsBadJointValues) {
  expect_error(with_line(10, "  - name: a"), 10, "joints[1].name", "duplicate joint name");
  expect_error(with_line(4, "  - name: a b"), 4, "joints[0].name", "may only contain");
  expect_error(with_line(5, "    limits: [1.0, -1.0]"), 5, "joints[0].limits", "less than");
  expect_error(with_line(5, "    limits: [1.0, 1.0]"), 5, "joints[0].limits", "less than");
  expect_error(with_line(5, "    limits: [-1.0, .inf]"), 5, "joints[0].limits[1]", "finite");
  expect_error(with_line(5, "    limits: [-1.0]"), 5, "joints[0].limits", "expected 2 numbers");
  expect_error(with_line(12, "    max_velocity: 0"), 12, "joints[1].max_velocity",
               "greater than 0");
  expect_error(with_line(12, "    max_velocity: fast"), 12, "joints[1].max_velocity",
               "expected a number");
  expect_error(with_line(12, "    max_velocity: nan"), 12, "joints[1].max_velocity", "finite");
  expect_error(with_line(13, "    axis: [0, 0, 0]"), 13, "joints[1].axis", "non-zero");
  expect_error(with_line(14, "    origin: [0.3, 0]"), 14, "joints[1].origin", "3 numbers");
  expect_error(with_line(2, "sample_rate: -25"), 2, "sample_rate", "greater than 0");
  expect_error(with_line(2, "sample_rate:"), 2, "sample_rate", "expected a number");
}

TEST(RobotYaml, RejectsBadControlPatterns) {
  expect_error(with_line(19, "    - {stick: left, axis: x, joint: c, sign: -1}"), 19,
               "control_patterns.p[0].joint", "no joint named 'c'");
  expect_error(with_line(19, "    - {stick: left, axis: z, joint: a, sign: -1}"), 19,
               "control_patterns.p[0].axis", "x or y");
  expect_error(with_line(19, "    - {stick: left, axis: x, joint: a, sign: 2}"), 19,
               "control_patterns.p[0].sign", "1 or -1");
  expect_error(with_line(20, "    - {stick: right, axis: y, joint: a, sign: 1}"), 20,
               "control_patterns.p[1].joint", "already driven");
  expect_error(with_line(20, "    - {stick: left, axis: x, joint: b, sign: 1}"), 20,
               "control_patterns.p[1].axis", "already used");
  expect_error(with_line(20, "    - {stick: left, axis: y, joint: b, sign: 1, speed: 2}"), 20,
               "control_patterns.p[1].speed", "unknown key");
  std::string none = with_line(18, "");
  none = none.substr(0, none.find("control_patterns:")) + "control_patterns: {}\n";
  expect_error(none, 17, "control_patterns", "at least one control pattern");
}

TEST(RobotYaml, ReportsSyntaxErrorsAndMissingFiles) {
  expect_error(with_line(5, "    limits: [-1.0, 1.0"), 6, "", "YAML syntax error");
  try {
    coteach::io::load_robot(kRobots / "no_such_robot.yaml");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_robot.yaml"), std::string::npos);
    EXPECT_EQ(e.line(), 0);
  }
  EXPECT_THROW(coteach::io::parse_robot("", "empty.yaml"), InputError);
  EXPECT_THROW(coteach::io::parse_robot("- a\n- b\n", "list.yaml"), InputError);
}

}  // namespace
