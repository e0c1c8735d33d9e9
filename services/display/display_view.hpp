#pragma once
// What the operator display shows, as pure data: the layout of the page (one bar per stick axis
// of the control pattern, grouped by physical stick, labelled with the operator's words) and, per
// update, one Frame computed from the latest instruction and joystick sample. No DDS, no HTTP,
// no clock: the caller passes the sample ages, so everything here is unit-tested without a
// browser (tests/browser/test_display_view.cpp).
//
// Units: deflections in [-1, 1] (stick axis, + = right for "x", + = push forward for "y"); a
// joint's "fraction" is its velocity / max_velocity in [-1, 1]; ages in [s].
#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "coteach/core/robot.hpp"
#include "coteach/msg/Instruction.h"

namespace coteach::display {

/// One bar: a stick axis of the display's control pattern, or (stick empty) a joint that no
/// axis of the pattern drives.
struct AxisLayout {
  std::string stick;           ///< "left", "right"; empty = joint not on a stick
  std::string axis;            ///< "x" (+ = right) or "y" (+ = push); empty with stick
  std::size_t joint = 0;       ///< index into Layout::joints
  double sign = 1.0;           ///< joint velocity = sign * deflection * max_velocity
  std::string positive_words;  ///< what the machine does for deflection +1, e.g. "swing right"
  std::string negative_words;  ///< ... for deflection -1
};

struct StickLayout {
  std::string name;                ///< "left"
  std::vector<std::size_t> axes;   ///< indices into Layout::axes, in pattern order
};

struct JointLayout {
  std::string name;
  std::string positive_action;  ///< robot description words, e.g. "boom up"
  std::string negative_action;
  double max_velocity = 1.0;    ///< [rad/s]
};

struct Layout {
  std::string robot_name;
  std::string pattern;             ///< control pattern the bars follow ("iso", "sae")
  std::vector<JointLayout> joints;
  std::vector<AxisLayout> axes;    ///< pattern axes first, then joints on no stick
  std::vector<StickLayout> sticks; ///< in order of first appearance in the pattern
  /// Every pattern of the robot, to read a JoystickInput given in another pattern.
  std::vector<ControlPattern> patterns;
};

/// Throws std::invalid_argument when the robot has no control pattern `pattern`.
Layout make_layout(const RobotModel& robot, const std::string& pattern);

struct ViewOptions {
  /// Matched when |operator - desired| <= max(match_band * |desired|, kMinTolerance) with the
  /// same direction (relative magnitude tolerance).
  double match_band = 0.25;
  /// Deflections with |d| <= deadzone count as "stick at rest" (for holds and directions); the
  /// simulated study's dead zone (docs/study.md) by default.
  double deadzone = 0.05;
  double stale_after = 0.12;  ///< [s] a topic is stale when its last sample is older
  /// What the operator calls the robot's tool point in "until the <tool> is at ..." (the robot
  /// description has no word for it), e.g. "bucket".
  std::string tool_name = "tool";
  /// Stick deflections in words: below the first step "slow", below the second "medium", else
  /// "fast"; empty: per cent ("60 %"), which claims more precision than the advice has (the
  /// experts' speeds of one move spread by tens of per cent).
  std::vector<double> magnitude_steps = {0.4, 0.7};
  /// An instruction with a confidence below this is shown as unsure.
  double low_confidence = 0.5;
  /// [s] the same advice unheeded (the operator not matching it) for this long is escalated.
  double escalate_after = 8.0;
  /// [s] a service whose last status is older is gone (its status comes every
  /// status_period_ms, 1 s by default); a service that says "stopping" is gone at once.
  double service_timeout = 1.5;
  /// [s] with no instruction for this long guidance is offline, not just paused.
  double offline_after = 2.0;
  /// Status name of the policy server whose instructions are shown (its `name:`).
  std::string policy_service = "policy_server";
  static constexpr double kMinTolerance = 0.05;
};

/// The inputs of one frame. Null pointer = never received; ages in [s] since reception.
struct FrameInput {
  std::string robot_id;                       ///< robot shown (empty = none selected yet)
  const msg::Instruction* instruction = nullptr;
  double instruction_age = 0.0;
  const msg::JoystickInput* joystick = nullptr;
  double joystick_age = 0.0;
};

struct AxisView {
  std::optional<double> desired;    ///< deflection the operator should apply; none = no advice
  std::optional<double> actual;     ///< operator's deflection; none = unknown
  bool matched = false;             ///< both known and actual within the band of desired
  bool direction_matched = false;   ///< both known and the same direction (or both at rest)
  std::string desired_text;         ///< "boom up 60 %", "hold boom", "" without advice
  std::string actual_text;          ///< "boom up 55 %", "boom at rest", "" when unknown
};

enum class StickState { kNone, kUnknown, kMatch, kMismatch };
const char* to_string(StickState s);

struct StickView {
  std::string name;
  /// none: no advice; unknown: no operator input; match: every advised axis of the stick moved
  /// in the advised direction (or held), as the circles interface and the simulated study
  /// define it: circles carry no magnitude, so magnitude is not asked for.
  StickState state = StickState::kNone;
};

/// Where the instruction leads (Instruction::target), as shown.
struct TargetView {
  std::int32_t subgoal = -1;
  std::string object;                 ///< task object name, "" when unknown
  /// The phase in words: "at <object>" while the plan works at the target's object (the last
  /// subgoal reached is there too), "to <object>" while it leads there from another; "" when
  /// the object is unknown.
  std::string phase;
  double pose[4] = {0, 0, 0, 0};      ///< target in the object frame: x, y, z [m], pitch [rad]
  double offset[4] = {0, 0, 0, 0};    ///< target minus current, same frame
  std::optional<double> distance;     ///< [m] still to go; none when not finite
  std::optional<double> pitch_error;  ///< [rad]
  std::optional<double> progress;     ///< [0, 1] (clamped); none when not finite
  bool timed = false;                 ///< lasts a time rather than leading to another subgoal
  std::optional<double> time_remaining;  ///< [s] of a timed instruction
};

struct Frame {
  std::string robot_id;
  bool have_instruction = false;
  std::string status;                    ///< instruction status ("ok", "no-policy", ...)
  std::string status_text;               ///< operator words for a status other than ok
  std::uint64_t policy_version = 0;
  std::int32_t subgoal = -1;
  std::string instructed;                ///< primitive digits
  double confidence = 0.0;
  std::optional<double> instruction_age; ///< [s]; none = never received
  std::optional<double> joystick_age;    ///< [s]
  bool instruction_stale = true;         ///< never received or older than stale_after
  bool joystick_stale = true;
  bool guidance = false;                 ///< fresh instruction with status ok: advice shown
  std::vector<AxisView> axes;            ///< parallel to Layout::axes
  std::vector<StickView> sticks;         ///< parallel to Layout::sticks
  /// With advice only (guidance): where the instruction leads; none = no target yet.
  std::optional<TargetView> target;
  /// "until the bucket is at the truck target — 0.12 m to go", "for 0.6 s more"; "" = no target.
  std::string until_text;
  std::string next_primitive;            ///< digits of what follows the target, "" = none
  std::string next_text;                 ///< "then: boom up, arm in" in the operator's words
  std::string plan_event;                ///< why the instruction last changed ("arrived", ...)
  bool unsure = false;                   ///< advice with confidence below low_confidence
  double unheeded = 0.0;                 ///< [s] this advice has gone unheeded (Unheeded)
  bool escalate = false;                 ///< unheeded for escalate_after or longer
  bool stale() const { return instruction_stale || joystick_stale; }
};

/// How long the advice on screen has gone unheeded: the same instructed primitive shown while
/// some advised axis is not moved the advised way (or a held one is moved). Resets when the
/// instruction changes, the operator follows it or the advice goes; one per page feed.
class Unheeded {
 public:
  /// Sets f.unheeded and f.escalate at time now [s] (any steady clock).
  void update(Frame& f, double now, const ViewOptions& options);

 private:
  std::string instructed_;
  std::optional<double> since_;
};

/// The one connection state of the page (docs/display.md, "Connection state"): header, banner
/// and footer all show this.
///   live      fresh instruction with status ok: guidance on screen;
///   stale     guidance paused: the instruction (or the joystick input) is late, or the policy
///             server says the robot's state is late or bad;
///   offline   no guidance: no instruction for offline_after, or the policy server is gone;
///   no_policy the policy server runs but has no policy or no task to instruct with.
enum class Connection { kLive, kStale, kOffline, kNoPolicy };
const char* to_string(Connection c);

/// A service as the display last heard of it: its status name, state and the age [s] of its
/// last status.
struct ServiceSeen {
  std::string name;
  std::string state;  ///< "starting", "running", "degraded", "stopping"
  double age = 0.0;
};
/// Stopped (said "stopping"), or its status silent for longer than service_timeout; for the
/// policy server (policy_service) only while no fresh instruction arrives either, since fresh
/// instructions prove it alive when its status is late on a loaded machine. The footer and
/// connection_view use this one rule.
bool service_gone(const ServiceSeen& s, const Frame& frame, const ViewOptions& options);

struct ConnectionView {
  Connection state = Connection::kOffline;
  std::string label;   ///< header badge: "GUIDANCE LIVE", "GUIDANCE PAUSED", ...
  std::string advice;  ///< plain words for the operator; "" when live
  std::string why;     ///< what the display sees: "no instruction for 0.30 s"
};
/// From the frame's ages and status and the policy server's liveliness (its status).
ConnectionView connection_view(const Frame& frame, const std::vector<ServiceSeen>& services,
                               const ViewOptions& options);
nlohmann::ordered_json connection_json(const ConnectionView& c);
/// The offline advice, also shown by the page when the display service itself is unreachable.
const char* offline_advice();

/// Fixed-point text, independent of the locale: fixed(0.123, 2) = "0.12".
std::string fixed(double v, int decimals);

/// Operator's joint fractions (velocity / max velocity) from a joystick sample, read in the
/// sample's own pattern when the robot has it, else in the layout's pattern.
std::vector<double> joystick_joint_fractions(const Layout& layout,
                                             const msg::JoystickInput& joystick);

/// Whether an operator deflection matches a desired one in direction and magnitude (bars; see
/// ViewOptions).
bool deflection_matches(double desired, double actual, const ViewOptions& options);
/// Direction only (circles): both at rest, or both beyond the dead zone on the same side.
bool direction_matches(double desired, double actual, const ViewOptions& options);

/// A browser's joystick sample (POST /api/joystick body): {"axes": [{"stick": "left",
/// "axis": "x", "deflection": 0.5}, ...]}, axes of the layout's pattern, deflections finite in
/// [-1, 1]. Returns the sample in the layout's pattern (robot_id and stamp left for the caller);
/// throws std::invalid_argument with the reason.
msg::JoystickInput parse_browser_joystick(const Layout& layout, const std::string& body);

/// A primitive (digits in joint order, e.g. "2132") in the operator's words from the robot
/// description: "boom up, arm in"; "hold still" when every joint is still; "" when the digits do
/// not fit the layout's joints.
std::string primitive_words(const Layout& layout, const std::string& digits);

/// The "until" line of a target: "until the <tool> is at the <object> target — 0.12 m to go",
/// or for a timed instruction "for 0.6 s more".
std::string until_text(const TargetView& target, const std::string& tool_name);

Frame compute_frame(const Layout& layout, const FrameInput& input, const ViewOptions& options);

nlohmann::ordered_json layout_json(const Layout& layout);
nlohmann::ordered_json frame_json(const Frame& frame);

}  // namespace coteach::display
