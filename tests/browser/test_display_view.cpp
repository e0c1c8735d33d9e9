// What the operator display shows, without a browser: layout from the robot description, bars
// (desired deflection, operator deflection, match), circles, stale detection, browser joystick
// input parsing.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "../unit/temp_dir.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "display_node.hpp"
#include "display_view.hpp"

namespace coteach::display {
namespace {

const std::filesystem::path kRobots = std::filesystem::path(COTEACH_SOURCE_DIR) / "config/robots";

msg::JointCommand joint(const std::string& name, int direction, double magnitude) {
  msg::JointCommand c;
  c.joint(name);
  c.direction(static_cast<std::int16_t>(direction));
  c.magnitude(magnitude);
  return c;
}

msg::StickCommand stick(const std::string& s, const std::string& axis, double d) {
  msg::StickCommand c;
  c.stick(s);
  c.axis(axis);
  c.deflection(d);
  return c;
}

/// Boom up at 60 % of its max velocity (0.36 of 0.6 rad/s), arm in at 50 % (0.4 of 0.8), swing
/// and bucket held.
msg::Instruction boom_up_arm_in() {
  msg::Instruction m;
  m.robot_id("sim1");
  m.status(msg::INSTRUCTION_OK);
  m.policy_version(7);
  m.subgoal(2);
  m.instructed_primitive("2132");
  m.joints({joint("swing", 0, 0.0), joint("boom", 1, 0.36), joint("arm", -1, 0.4),
            joint("bucket", 0, 0.0)});
  return m;
}

msg::JoystickInput sticks(std::vector<msg::StickCommand> axes, const std::string& pattern = "iso") {
  msg::JoystickInput j;
  j.robot_id("sim1");
  j.pattern(pattern);
  j.axes(std::move(axes));
  return j;
}

class DisplayView : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = io::load_robot(kRobots / "excavator.yaml");
    layout_ = make_layout(robot_, "iso");
  }
  /// Index of the layout axis of stick.axis.
  std::size_t axis(const std::string& s, const std::string& a) const {
    for (std::size_t i = 0; i < layout_.axes.size(); ++i) {
      if (layout_.axes[i].stick == s && layout_.axes[i].axis == a) return i;
    }
    ADD_FAILURE() << "no axis " << s << "." << a;
    return 0;
  }
  Frame frame(const msg::Instruction* ins, const msg::JoystickInput* joy, double ins_age = 0.01,
              double joy_age = 0.01) const {
    FrameInput in;
    in.robot_id = "sim1";
    in.instruction = ins;
    in.instruction_age = ins_age;
    in.joystick = joy;
    in.joystick_age = joy_age;
    return compute_frame(layout_, in, options_);
  }
  RobotModel robot_;
  Layout layout_;
  ViewOptions options_;  // band 0.25, dead zone 0.05, stale after 0.12 s
};

TEST_F(DisplayView, LayoutFollowsThePatternWithTheOperatorsWords) {
  ASSERT_EQ(layout_.axes.size(), 4u);
  ASSERT_EQ(layout_.sticks.size(), 2u);
  EXPECT_EQ(layout_.sticks[0].name, "left");
  EXPECT_EQ(layout_.sticks[1].name, "right");
  const AxisLayout& lx = layout_.axes[axis("left", "x")];
  EXPECT_EQ(layout_.joints[lx.joint].name, "swing");
  EXPECT_EQ(lx.positive_words, "swing right");  // sign -1: stick right = swing right
  EXPECT_EQ(lx.negative_words, "swing left");
  const AxisLayout& ry = layout_.axes[axis("right", "y")];
  EXPECT_EQ(layout_.joints[ry.joint].name, "boom");
  EXPECT_EQ(ry.positive_words, "boom down");  // push = boom down
  EXPECT_EQ(ry.negative_words, "boom up");
  EXPECT_EQ(layout_.axes[axis("right", "x")].positive_words, "bucket dump");
  EXPECT_EQ(layout_.axes[axis("left", "y")].positive_words, "arm out");

  const Layout sae = make_layout(robot_, "sae");
  for (const AxisLayout& a : sae.axes) {
    if (a.stick == "left" && a.axis == "y") {
      EXPECT_EQ(sae.joints[a.joint].name, "boom");
    }
    if (a.stick == "right" && a.axis == "y") {
      EXPECT_EQ(sae.joints[a.joint].name, "arm");
    }
  }
  EXPECT_THROW(make_layout(robot_, "nope"), std::invalid_argument);
}

TEST_F(DisplayView, AnyJointCountAndSticksFromTheDescription) {
  const Layout arm6 = make_layout(io::load_robot(kRobots / "arm6.yaml"), "dual");
  EXPECT_EQ(arm6.axes.size(), 6u);
  EXPECT_EQ(arm6.sticks.size(), 3u);  // left, right, aux
  const Layout loader = make_layout(io::load_robot(kRobots / "wheel_loader.yaml"), "single");
  EXPECT_EQ(loader.axes.size(), 2u);
  EXPECT_EQ(loader.sticks.size(), 1u);
  // A joint on no stick of the pattern still gets a bar (stick empty), after the stick axes.
  RobotModel r = robot_;
  r.control_patterns = {{"three", {}}};
  r.control_patterns[0].axes = {robot_.control_patterns[0].axes[0]};
  const Layout l = make_layout(r, "three");
  ASSERT_EQ(l.axes.size(), 4u);
  EXPECT_FALSE(l.axes[0].stick.empty());
  for (std::size_t i = 1; i < 4; ++i) EXPECT_TRUE(l.axes[i].stick.empty());
  EXPECT_EQ(l.axes[1].positive_words, "boom up");
}

TEST_F(DisplayView, BarsShowDirectionMagnitudeAndMatch) {
  const msg::Instruction ins = boom_up_arm_in();
  // Boom up is a pull on the right stick (sign -1): desired deflection -0.6.
  const msg::JoystickInput wrong = sticks({stick("right", "y", 0.3), stick("left", "y", -0.5)});
  Frame f = frame(&ins, &wrong);
  EXPECT_TRUE(f.guidance);
  EXPECT_FALSE(f.stale());
  EXPECT_EQ(f.policy_version, 7u);
  EXPECT_EQ(f.subgoal, 2);
  const AxisView& boom = f.axes[axis("right", "y")];
  ASSERT_TRUE(boom.desired.has_value());
  EXPECT_NEAR(*boom.desired, -0.6, 1e-12);
  EXPECT_NEAR(*boom.actual, 0.3, 1e-12);
  EXPECT_FALSE(boom.matched);
  // Coarse words by default (0.6: medium, 0.3: slow; steps 0.4 and 0.7).
  EXPECT_EQ(boom.desired_text, "boom up medium");
  EXPECT_EQ(boom.actual_text, "boom down slow");
  const AxisView& arm = f.axes[axis("left", "y")];
  EXPECT_NEAR(*arm.desired, -0.5, 1e-12);  // arm in, sign +1
  EXPECT_TRUE(arm.matched);
  EXPECT_EQ(arm.desired_text, "arm in medium");
  // Held joints: desired 0, operator at rest matches.
  const AxisView& swing = f.axes[axis("left", "x")];
  EXPECT_EQ(*swing.desired, 0.0);
  EXPECT_EQ(swing.desired_text, "hold swing");
  EXPECT_TRUE(swing.matched);
  EXPECT_EQ(swing.actual_text, "swing still");
  EXPECT_FALSE(std::signbit(*swing.actual));  // sign -1 axis at rest: 0, not -0

  // Within the band (|-0.5 - -0.6| = 0.1 <= 0.25 * 0.6): green; beyond it (0.3 short): not.
  const msg::JoystickInput close = sticks({stick("right", "y", -0.5), stick("left", "y", -0.5)});
  EXPECT_TRUE(frame(&ins, &close).axes[axis("right", "y")].matched);
  const msg::JoystickInput weak = sticks({stick("right", "y", -0.3), stick("left", "y", -0.5)});
  const Frame w = frame(&ins, &weak);
  EXPECT_FALSE(w.axes[axis("right", "y")].matched);
  EXPECT_TRUE(w.axes[axis("right", "y")].direction_matched);
  // Moving a held joint breaks the match of its axis.
  const msg::JoystickInput swinging =
      sticks({stick("left", "x", 0.4), stick("right", "y", -0.6), stick("left", "y", -0.5)});
  EXPECT_FALSE(frame(&ins, &swinging).axes[axis("left", "x")].matched);
}

TEST_F(DisplayView, MatchRulesAtTheEdges) {
  EXPECT_TRUE(deflection_matches(0.0, 0.05, options_));   // at rest within the dead zone
  EXPECT_FALSE(deflection_matches(0.0, 0.06, options_));
  EXPECT_FALSE(deflection_matches(0.6, -0.6, options_));  // wrong direction
  EXPECT_TRUE(deflection_matches(0.6, 0.74, options_));   // band: 0.25 * 0.6 = 0.15
  EXPECT_FALSE(deflection_matches(0.6, 0.76, options_));
  // Small desired values: at least kMinTolerance (0.05) of tolerance.
  EXPECT_TRUE(deflection_matches(0.1, 0.14, options_));
  EXPECT_FALSE(deflection_matches(0.1, 0.16, options_));
  // A desired deflection inside the dead zone is a hold.
  EXPECT_TRUE(deflection_matches(0.04, 0.0, options_));
  EXPECT_TRUE(direction_matches(0.6, 0.1, options_));
  EXPECT_FALSE(direction_matches(0.6, 0.04, options_));
  EXPECT_FALSE(direction_matches(-0.6, 0.3, options_));
}

TEST_F(DisplayView, CirclesJudgeDirectionPerStick) {
  const msg::Instruction ins = boom_up_arm_in();
  // Left stick: arm in (right direction, only 20 %): a circle has no magnitude, so green.
  // Right stick: boom pushed down instead of pulled up: red.
  const msg::JoystickInput j = sticks({stick("left", "y", -0.2), stick("right", "y", 0.3)});
  Frame f = frame(&ins, &j);
  ASSERT_EQ(f.sticks.size(), 2u);
  EXPECT_EQ(f.sticks[0].name, "left");
  EXPECT_EQ(f.sticks[0].state, StickState::kMatch);
  EXPECT_EQ(f.sticks[1].state, StickState::kMismatch);
  // Bucket (right x) moved while it should be held: the right stick stays red even with the
  // boom right.
  const msg::JoystickInput k =
      sticks({stick("left", "y", -0.2), stick("right", "y", -0.6), stick("right", "x", 0.5)});
  EXPECT_EQ(frame(&ins, &k).sticks[1].state, StickState::kMismatch);
  const msg::JoystickInput ok = sticks({stick("left", "y", -0.2), stick("right", "y", -0.6)});
  EXPECT_EQ(frame(&ins, &ok).sticks[1].state, StickState::kMatch);
  // No joystick: unknown, not red.
  EXPECT_EQ(frame(&ins, nullptr).sticks[1].state, StickState::kUnknown);
}

TEST_F(DisplayView, StaleAfterSilenceAndNoAdviceWithoutAFreshOkInstruction) {
  const msg::Instruction ins = boom_up_arm_in();
  const msg::JoystickInput j = sticks({stick("right", "y", -0.6)});
  Frame f = frame(&ins, &j, 0.11, 0.11);
  EXPECT_FALSE(f.stale());
  f = frame(&ins, &j, 0.13, 0.01);  // 3 periods at 25 Hz = 0.12 s
  EXPECT_TRUE(f.instruction_stale);
  EXPECT_FALSE(f.joystick_stale);
  EXPECT_TRUE(f.stale());
  EXPECT_FALSE(f.guidance);
  for (const AxisView& a : f.axes) EXPECT_FALSE(a.desired.has_value());
  for (const StickView& s : f.sticks) EXPECT_EQ(s.state, StickState::kNone);
  f = frame(&ins, &j, 0.01, 0.5);
  EXPECT_TRUE(f.joystick_stale);
  EXPECT_TRUE(f.guidance);
  EXPECT_FALSE(f.axes[axis("right", "y")].actual.has_value());  // unknown, not "still"
  EXPECT_FALSE(f.axes[axis("right", "y")].matched);
  f = frame(nullptr, nullptr);
  EXPECT_TRUE(f.instruction_stale);
  EXPECT_TRUE(f.joystick_stale);
  EXPECT_FALSE(f.instruction_age.has_value());
  EXPECT_EQ(f.status_text, "waiting for instructions");

  msg::Instruction no_policy = ins;
  no_policy.status(msg::INSTRUCTION_NO_POLICY);
  f = frame(&no_policy, &j);
  EXPECT_FALSE(f.guidance);
  EXPECT_EQ(f.status, "no-policy");
  EXPECT_EQ(f.status_text, "no policy yet");
  EXPECT_FALSE(f.axes[axis("right", "y")].desired.has_value());
  // The operator's deflection is still shown.
  EXPECT_NEAR(*f.axes[axis("right", "y")].actual, -0.6, 1e-12);
}

// One connection state (docs/display.md, "Connection state"), in the order the rules apply:
// the policy server gone, no instruction for offline_after, a late instruction, no policy, a
// late joystick, live.
TEST_F(DisplayView, OneConnectionStateFromAgesStatusAndThePolicyServer) {
  const msg::Instruction ins = boom_up_arm_in();
  const msg::JoystickInput j = sticks({stick("right", "y", -0.6)});
  const std::vector<ServiceSeen> running = {{"policy_server", "running", 0.4}};
  const auto state = [&](const Frame& f, const std::vector<ServiceSeen>& s) {
    return connection_view(f, s, options_);
  };
  ConnectionView c = state(frame(&ins, &j), running);
  EXPECT_EQ(c.state, Connection::kLive);
  EXPECT_EQ(c.label, "GUIDANCE LIVE");
  EXPECT_EQ(c.advice, "");
  // Gone: its status silent past service_timeout (1.5 s) with no fresh instruction, or it said
  // "stopping". A late status alone, while its instructions arrive, is a loaded machine.
  EXPECT_EQ(state(frame(&ins, &j), {{"policy_server", "running", 1.6}}).state, Connection::kLive);
  // The footer's "gone" follows the same rule: other services by their status alone.
  EXPECT_FALSE(service_gone({"policy_server", "running", 1.6}, frame(&ins, &j), options_));
  EXPECT_TRUE(service_gone({"policy_server", "running", 1.6}, frame(&ins, &j, 0.5), options_));
  EXPECT_TRUE(service_gone({"trainer", "running", 1.6}, frame(&ins, &j), options_));
  EXPECT_TRUE(service_gone({"trainer", "stopping", 0.1}, frame(&ins, &j), options_));
  c = state(frame(&ins, &j, 0.5), {{"policy_server", "running", 1.6}});
  EXPECT_EQ(c.state, Connection::kOffline);
  EXPECT_EQ(c.why, "no word from the policy server for 1.6 s");
  EXPECT_NE(c.advice.find("continue on your own, the machine is yours"), std::string::npos);
  c = state(frame(&ins, &j), {{"policy_server", "stopping", 0.1}});
  EXPECT_EQ(c.state, Connection::kOffline);
  EXPECT_EQ(c.why, "the policy server has stopped");
  // Other services do not decide; a policy server never heard of is not "gone".
  EXPECT_EQ(state(frame(&ins, &j), {{"trainer", "stopping", 9.0}}).state, Connection::kLive);
  EXPECT_EQ(state(frame(&ins, &j), {}).state, Connection::kLive);
  // Instruction ages: paused past stale_after (0.12 s), offline past offline_after (2 s).
  c = state(frame(&ins, &j, 0.3, 0.3), running);
  EXPECT_EQ(c.state, Connection::kStale);
  EXPECT_EQ(c.label, "GUIDANCE PAUSED");
  EXPECT_EQ(c.why, "no instruction for 0.3 s, no joystick input for 0.3 s");
  c = state(frame(&ins, &j, 2.5), running);
  EXPECT_EQ(c.state, Connection::kOffline);
  EXPECT_EQ(c.why, "no instruction for 2.5 s");
  c = state(frame(nullptr, &j), running);
  EXPECT_EQ(c.state, Connection::kOffline);
  EXPECT_EQ(c.why, "no instruction received yet");
  // Status: no policy / no task, or the robot's state late or bad (paused).
  msg::Instruction no_policy = ins;
  no_policy.status(msg::INSTRUCTION_NO_POLICY);
  c = state(frame(&no_policy, &j), running);
  EXPECT_EQ(c.state, Connection::kNoPolicy);
  EXPECT_EQ(c.label, "NO GUIDANCE LOADED");
  EXPECT_EQ(c.why, "no policy yet");
  msg::Instruction lost = ins;
  lost.status(msg::INSTRUCTION_STALE_STATE);
  EXPECT_EQ(state(frame(&lost, &j), running).state, Connection::kStale);
  // Only the joystick late: the advice stays, the page says it cannot check the moves.
  c = state(frame(&ins, &j, 0.01, 0.5), running);
  EXPECT_EQ(c.state, Connection::kStale);
  EXPECT_EQ(c.label, "JOYSTICK NOT READ");
  EXPECT_EQ(c.why, "no joystick input for 0.5 s");
  const nlohmann::ordered_json js = connection_json(c);
  EXPECT_EQ(js["state"], "stale");
  EXPECT_EQ(js["label"], "JOYSTICK NOT READ");
}

// Magnitudes in coarse steps (configurable; [] = per cent), an unsure style below
// low_confidence, and the time the same advice has gone unheeded, escalated after 8 s.
TEST_F(DisplayView, CoarseWordsUnsureAdviceAndEscalation) {
  msg::Instruction ins = boom_up_arm_in();
  ins.confidence(0.8);
  const msg::JoystickInput wrong = sticks({stick("right", "y", 0.3), stick("left", "y", -0.5)});
  const msg::JoystickInput right = sticks({stick("right", "y", -0.6), stick("left", "y", -0.5)});
  options_.magnitude_steps = {0.65, 0.9};
  EXPECT_EQ(frame(&ins, &wrong).axes[axis("right", "y")].desired_text, "boom up slow");
  options_.magnitude_steps = {0.3, 0.5};
  EXPECT_EQ(frame(&ins, &wrong).axes[axis("right", "y")].desired_text, "boom up fast");
  options_.magnitude_steps = {};
  EXPECT_EQ(frame(&ins, &wrong).axes[axis("right", "y")].desired_text, "boom up 60 %");
  options_ = ViewOptions{};
  EXPECT_FALSE(frame(&ins, &wrong).unsure);
  msg::Instruction unsure = ins;
  unsure.confidence(0.37);
  EXPECT_TRUE(frame(&unsure, &wrong).unsure);
  EXPECT_FALSE(frame(&unsure, &wrong, 0.5).unsure);  // no advice, nothing to be unsure of
  // Unheeded: from the first frame the boom goes the wrong way; escalated at 8 s.
  Unheeded u;
  Frame f = frame(&ins, &wrong);
  u.update(f, 100.0, options_);
  EXPECT_EQ(f.unheeded, 0.0);
  f = frame(&ins, &wrong);
  u.update(f, 107.9, options_);
  EXPECT_NEAR(f.unheeded, 7.9, 1e-9);
  EXPECT_FALSE(f.escalate);
  f = frame(&ins, &wrong);
  u.update(f, 108.0, options_);
  EXPECT_TRUE(f.escalate);
  // Followed: reset. A new instruction restarts the count; so does no joystick input.
  f = frame(&ins, &right);
  u.update(f, 108.1, options_);
  EXPECT_EQ(f.unheeded, 0.0);
  EXPECT_FALSE(f.escalate);
  f = frame(&ins, &wrong);
  u.update(f, 109.0, options_);
  msg::Instruction other = ins;
  other.instructed_primitive("2232");
  f = frame(&other, &wrong);
  u.update(f, 115.0, options_);
  EXPECT_EQ(f.unheeded, 0.0);
  f = frame(&other, nullptr);
  u.update(f, 130.0, options_);
  EXPECT_FALSE(f.escalate);
}

TEST_F(DisplayView, JoystickInAnotherPatternIsReadInItsOwn) {
  const msg::Instruction ins = boom_up_arm_in();
  // SAE: left y drives the boom (sign -1). Pulling it (-0.6) is boom up, which the ISO display
  // shows on the right stick's y axis.
  const msg::JoystickInput sae = sticks({stick("left", "y", -0.6)}, "sae");
  const auto fr = joystick_joint_fractions(layout_, sae);
  EXPECT_NEAR(fr[1], 0.6, 1e-12);
  const Frame f = frame(&ins, &sae);
  EXPECT_NEAR(*f.axes[axis("right", "y")].actual, -0.6, 1e-12);
  EXPECT_TRUE(f.axes[axis("right", "y")].matched);
  EXPECT_NEAR(*f.axes[axis("left", "y")].actual, 0.0, 1e-12);  // the arm does not move
}

TEST_F(DisplayView, FrameJsonCarriesNullsForUnknowns) {
  const msg::Instruction ins = boom_up_arm_in();
  const auto j = frame_json(frame(&ins, nullptr));
  EXPECT_TRUE(j["joystick_age"].is_null());
  EXPECT_TRUE(j["axes"][0]["actual"].is_null());
  EXPECT_EQ(j["axes"][axis("right", "y")]["desired_text"], "boom up medium");
  EXPECT_EQ(j["sticks"][1]["state"], "unknown");
  EXPECT_EQ(j["stale"], true);
  const auto l = layout_json(layout_);
  EXPECT_EQ(l["axes"].size(), 4u);
  EXPECT_EQ(l["sticks"][1]["name"], "right");
}

/// boom_up_arm_in() heading for subgoal 3 at the truck, 0.123 m to go, 40 % of the way there;
/// then arm in.
msg::Instruction towards_truck() {
  msg::Instruction m = boom_up_arm_in();
  msg::InstructionTarget t;
  t.subgoal(3);
  t.object("truck");
  t.pose().x(0.1);
  t.pose().z(0.35);
  t.pose().pitch(-0.4);
  t.offset().x(0.1);
  t.offset().z(0.07);
  t.distance(0.123);
  t.pitch_error(-0.2);
  t.progress(0.4);
  m.target(t);
  m.next_primitive("2232");
  m.plan_event("arrived");
  return m;
}

TEST_F(DisplayView, UntilLineProgressAndWhatFollows) {
  options_.tool_name = "bucket";
  const msg::Instruction ins = towards_truck();
  Frame f = frame(&ins, nullptr);
  ASSERT_TRUE(f.target.has_value());
  EXPECT_EQ(f.target->subgoal, 3);
  EXPECT_EQ(f.target->object, "truck");
  EXPECT_EQ(f.until_text, "until the bucket is at the truck target — 0.12 m to go");
  EXPECT_EQ(f.next_primitive, "2232");
  EXPECT_EQ(f.next_text, "then: arm in");
  EXPECT_EQ(f.plan_event, "arrived");
  auto j = frame_json(f);
  EXPECT_EQ(j["until_text"], f.until_text);
  EXPECT_DOUBLE_EQ(j["progress"].get<double>(), 0.4);
  EXPECT_EQ(j["target"]["object"], "truck");
  EXPECT_EQ(j["target"]["subgoal"], 3);
  EXPECT_DOUBLE_EQ(j["target"]["distance"].get<double>(), 0.123);
  EXPECT_DOUBLE_EQ(j["target"]["pitch_error"].get<double>(), -0.2);
  EXPECT_DOUBLE_EQ(j["target"]["pose"]["z"].get<double>(), 0.35);
  EXPECT_DOUBLE_EQ(j["target"]["offset"]["x"].get<double>(), 0.1);
  EXPECT_EQ(j["target"]["timed"], false);
  EXPECT_TRUE(j["target"]["time_remaining"].is_null());
  EXPECT_EQ(j["next_text"], "then: arm in");
  EXPECT_EQ(j["plan_event"], "arrived");

  // A joint goal holding the move (the experts carry the arm to one angle on it): the line
  // says how much more of that joint, in the robot description's words.
  msg::Instruction held = ins;
  held.joints()[2].goal_to_go(0.1234);
  f = frame(&held, nullptr);
  EXPECT_EQ(f.until_text,
            "until the bucket is at the truck target — 0.12 m to go, arm in 0.12 rad more");
  for (const double bad : {std::nan(""), 1e300, -0.5}) {
    held.joints()[2].goal_to_go(bad);
    EXPECT_EQ(frame(&held, nullptr).until_text, f.until_text.substr(0, f.until_text.find(',')))
        << bad;
  }

  // A timed instruction lasts a time; progress is clamped to [0, 1].
  msg::Instruction timed = ins;
  timed.target().timed(true);
  timed.target().time_remaining(0.64);
  timed.target().progress(1.3);
  f = frame(&timed, nullptr);
  EXPECT_EQ(f.until_text, "for 0.6 s more");
  j = frame_json(f);
  EXPECT_DOUBLE_EQ(j["progress"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["target"]["time_remaining"].get<double>(), 0.64);

  // Unknowns are null, never NaN; no object name: the subgoal's number.
  msg::Instruction unknown = ins;
  unknown.target().object("");
  unknown.target().distance(std::nan(""));
  unknown.target().progress(std::nan(""));
  f = frame(&unknown, nullptr);
  EXPECT_EQ(f.until_text, "until the bucket is at subgoal 3");
  j = frame_json(f);
  EXPECT_TRUE(j["progress"].is_null());
  EXPECT_TRUE(j["target"]["distance"].is_null());
  EXPECT_NE(j.dump().find("\"progress\":null"), std::string::npos);

  // No target yet: no line, no bar.
  msg::Instruction none = ins;
  none.target(msg::InstructionTarget{});
  none.target().subgoal(-1);
  f = frame(&none, nullptr);
  EXPECT_FALSE(f.target.has_value());
  EXPECT_EQ(f.until_text, "");
  EXPECT_EQ(f.next_text, "");
  j = frame_json(f);
  EXPECT_TRUE(j["target"].is_null());
  EXPECT_TRUE(j["progress"].is_null());
  EXPECT_EQ(j["until_text"], "");

  // Stale or not ok: no advice, so no target either.
  f = frame(&ins, nullptr, 0.5);
  EXPECT_FALSE(f.target.has_value());
  EXPECT_EQ(f.until_text, "");
  msg::Instruction no_task = ins;
  no_task.status(msg::INSTRUCTION_NO_TASK);
  EXPECT_FALSE(frame(&no_task, nullptr).target.has_value());
}

TEST_F(DisplayView, PrimitivesInTheOperatorsWords) {
  EXPECT_EQ(primitive_words(layout_, "2132"), "boom up, arm in");
  EXPECT_EQ(primitive_words(layout_, "3223"), "swing right, bucket curl");
  EXPECT_EQ(primitive_words(layout_, "2222"), "hold still");
  EXPECT_EQ(primitive_words(layout_, "213"), "");   // not this robot's joint count
  EXPECT_EQ(primitive_words(layout_, "2192"), "");  // not a primitive
  EXPECT_EQ(primitive_words(layout_, ""), "");
  // Another robot: its own words, and the default tool word.
  const Layout loader = make_layout(io::load_robot(kRobots / "wheel_loader.yaml"), "single");
  const std::string words = primitive_words(loader, "12");
  EXPECT_EQ(words, loader.joints[0].positive_action);
  TargetView t;
  t.subgoal = 1;
  t.object = "pile";
  t.distance = 0.5;
  EXPECT_EQ(until_text(t, "tool"), "until the tool is at the pile target — 0.50 m to go");
}

TEST_F(DisplayView, BrowserJoystickIsValidated) {
  const msg::JoystickInput j = parse_browser_joystick(
      layout_, R"({"axes": [{"stick": "right", "axis": "y", "deflection": -1}], "device": "x"})");
  EXPECT_EQ(j.pattern(), "iso");
  ASSERT_EQ(j.axes().size(), 1u);
  EXPECT_EQ(j.axes()[0].deflection(), -1.0);
  for (const char* bad : {"", "[]", "{\"axes\": 3}", "{\"axes\": [{\"stick\": \"right\"}]}",
                          R"({"axes": [{"stick": "right", "axis": "y", "deflection": 1.5}]})",
                          R"({"axes": [{"stick": "aux", "axis": "y", "deflection": 0.5}]})",
                          R"({"axes": [{"stick": "right", "axis": "y", "deflection": "1"}]})"}) {
    EXPECT_THROW(parse_browser_joystick(layout_, bad), std::invalid_argument) << bad;
  }
}

TEST(DisplayConfig, ExampleAndDefaults) {
  app::LaunchOptions o;
  o.config = std::filesystem::path(COTEACH_SOURCE_DIR) / "config/services/display.yaml";
  const DisplayConfig c = load_display_config(o);
  EXPECT_EQ(c.http.bind, "127.0.0.1");  // loopback unless a site configuration says otherwise
  EXPECT_EQ(c.http.port, 8470);
  EXPECT_EQ(c.mode, "bars");
  EXPECT_EQ(c.pattern, "iso");
  EXPECT_TRUE(std::filesystem::exists(c.robot)) << c.robot;
  EXPECT_EQ(c.stale_periods, 3);
  EXPECT_EQ(c.update_rate_hz, 25.0);
  EXPECT_FALSE(c.accept_browser_joystick);
  EXPECT_EQ(c.tool_name, "bucket");
  // No built-in robot: the display reads the same robot description as every other service.
  try {
    load_display_config(app::LaunchOptions{});
    ADD_FAILURE() << "a display without a robot description must not start";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.field(), "robot") << e.what();
  }
  test::TempDir dir;
  app::LaunchOptions minimal;
  minimal.config = dir.write("display.yaml", "robot: " + std::string(COTEACH_SOURCE_DIR) +
                                                 "/config/robots/excavator.yaml\n");
  const DisplayConfig d = load_display_config(minimal);
  EXPECT_EQ(d.http.bind, "127.0.0.1");
  EXPECT_EQ(d.tool_name, "tool");
  EXPECT_EQ(d.service_timeout_ms, 1500);
  EXPECT_EQ(d.offline_after_ms, 2000);
  EXPECT_EQ(d.policy_service, "policy_server");
  EXPECT_EQ(d.text_px, 29.0);
  EXPECT_EQ(d.magnitude_steps, (std::vector<double>{0.4, 0.7}));
  EXPECT_FALSE(d.audio_cue);
  const Layout layout = make_layout(io::load_robot(d.robot), "iso");
  const nlohmann::ordered_json page = page_layout_json(layout, d);
  EXPECT_EQ(page["text_px"], 29.0);
  EXPECT_EQ(page["offline_advice"], offline_advice());
}

TEST(DisplayConfig, BadValuesNameFileLineAndField) {
  test::TempDir dir;
  auto error_of = [&](const std::string& body) -> std::string {
    app::LaunchOptions o;
    o.config = dir.write("display.yaml", "name: display\nrobot: " + std::string(COTEACH_SOURCE_DIR) +
                                             "/config/robots/excavator.yaml\n" + body);
    try {
      load_display_config(o);
    } catch (const io::InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of("mode: bar\n").find("display.yaml:3: field 'mode'"), std::string::npos)
      << error_of("mode: bar\n");
  EXPECT_NE(error_of("pattern: sea\n").find("field 'pattern'"), std::string::npos);
  EXPECT_NE(error_of("http_port: 70000\n").find("field 'http_port'"), std::string::npos);
  EXPECT_NE(error_of("match_band: 0\n").find("field 'match_band'"), std::string::npos);
  EXPECT_NE(error_of("stale_period: 3\n").find("stale_period"), std::string::npos);  // typo
  EXPECT_NE(error_of("tool_name: \"\"\n").find("field 'tool_name'"), std::string::npos);
  EXPECT_NE(error_of("service_timeout_ms: 50\n").find("field 'service_timeout_ms'"),
            std::string::npos);
  EXPECT_NE(error_of("offline_after_ms: 0\n").find("field 'offline_after_ms'"), std::string::npos);
  EXPECT_NE(error_of("text_px: 8\n").find("field 'text_px'"), std::string::npos);
  EXPECT_NE(error_of("magnitude_steps: [0.7, 0.4]\n").find("field 'magnitude_steps'"),
            std::string::npos);
  EXPECT_NE(error_of("low_confidence: 2\n").find("field 'low_confidence'"), std::string::npos);
  EXPECT_NE(error_of("escalate_after_s: 0\n").find("field 'escalate_after_s'"),
            std::string::npos);
  EXPECT_NE(error_of("policy_service: \"\"\n").find("field 'policy_service'"), std::string::npos);
}

}  // namespace
}  // namespace coteach::display
