// The simulator node's operators (coteach/sim/operators.hpp, coteach/study/novice_operator.hpp):
// what each one does with the sticks, sample by sample, without DDS.
#include <gtest/gtest.h>

#include <stdexcept>

#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/operators.hpp"
#include "coteach/study/novice_operator.hpp"
#include "sim_fixtures.hpp"

namespace coteach::test {
namespace {

/// The two-joint arm with two patterns: "plain" (left x = yaw, right y = -pitch) and "swapped"
/// (the same joints on the other sticks).
RobotModel arm() {
  RobotModel r = two_joint_robot();
  r.control_patterns.push_back({"plain", {{"left", "x", 0, 1.0}, {"right", "y", 1, -1.0}}});
  r.control_patterns.push_back({"swapped", {{"right", "y", 1, -1.0}, {"left", "x", 0, 1.0}}});
  return r;
}

/// Three samples at 25 Hz from posture (0.1, 0.2) with velocities (0.5, -0.35) [rad/s].
Demonstration demo(const std::string& name) {
  Demonstration d;
  d.name = name;
  d.time = {0.0, 0.04, 0.08};
  d.position.resize(3, 2);
  d.velocity.resize(3, 2);
  d.pose = Eigen::MatrixXd::Zero(3, 4);
  for (Eigen::Index i = 0; i < 3; ++i) {
    d.position.row(i) << 0.1 + 0.02 * static_cast<double>(i), 0.2;
    d.velocity.row(i) << 0.5, -0.35;
  }
  d.objects = {TaskObject{}};
  return d;
}

sim::OperatorInput at(double now, std::uint64_t sequence = 0) {
  sim::OperatorInput in;
  in.now = now;
  in.sequence = sequence;
  return in;
}

sim::InstructionInput instruction(std::vector<double> sticks, bool ok = true) {
  sim::InstructionInput i;
  i.ok = ok;
  i.sticks = std::move(sticks);
  return i;
}

TEST(SimOperators, ModeIsChosenFromItsName) {
  for (auto m : {sim::OperatorMode::kReplay, sim::OperatorMode::kFollow,
                 sim::OperatorMode::kJoystick, sim::OperatorMode::kNovice}) {
    EXPECT_EQ(sim::parse_operator_mode(sim::operator_mode_name(m)), m);
  }
  EXPECT_THROW(sim::parse_operator_mode("Replay"), std::invalid_argument);
}

TEST(SimOperators, ReplaySticksProduceTheDemosVelocities) {
  const RobotModel robot = arm();
  const ControlPattern& plain = robot.control_patterns[0];
  sim::ReplayOperator op(robot, {demo("a"), demo("b")}, &plain, false);
  auto e = op.begin();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->name, "a");
  EXPECT_EQ(e->id, "a_0");
  std::vector<double> stamps;
  while (auto s = op.step(at(0.0))) {
    // yaw 0.5 of 1.0 rad/s; pitch -0.35 of 0.7 rad/s on a reversed axis
    ASSERT_EQ(s->sticks.size(), 2u);
    EXPECT_DOUBLE_EQ(s->sticks[0], 0.5);
    EXPECT_DOUBLE_EQ(s->sticks[1], 0.5);
    const Eigen::VectorXd back = plain.joint_velocities(robot.joints, s->sticks);
    EXPECT_NEAR(back[0], s->velocity[0], 1e-12);
    EXPECT_NEAR(back[1], s->velocity[1], 1e-12);
    stamps.push_back(s->stamp);
  }
  ASSERT_EQ(stamps.size(), 3u);
  e = op.begin();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->id, "b_0");
  const auto first = op.step(at(0.0));
  ASSERT_TRUE(first);
  EXPECT_NEAR(first->stamp, 0.12, 1e-12);  // one period after the last demo's last sample
  EXPECT_EQ(first->position, demo("b").position.row(0).transpose());
  while (op.step(at(0.0))) {
  }
  EXPECT_FALSE(op.begin());  // no loop: done
}

TEST(SimOperators, ReplayLoopsAndWithoutPatternHoldsNoSticks) {
  const RobotModel robot = arm();
  sim::ReplayOperator op(robot, {demo("a")}, nullptr, true);
  for (int pass = 0; pass < 3; ++pass) {
    const auto e = op.begin();
    ASSERT_TRUE(e);
    EXPECT_EQ(e->id, "a_" + std::to_string(pass));
    const auto s = op.step(at(0.0));
    ASSERT_TRUE(s);
    EXPECT_TRUE(s->sticks.empty());
    while (op.step(at(0.0))) {
    }
  }
}

TEST(SimOperators, FollowHoldsTheInstructedSticks) {
  const RobotModel robot = arm();
  const ControlPattern& plain = robot.control_patterns[0];
  sim::FollowOperator op(robot, plain, demo("start"), 10.0);
  ASSERT_TRUE(op.begin());
  auto s = op.step(at(0.0));  // nothing instructed yet: sticks released, joints still
  ASSERT_TRUE(s);
  EXPECT_EQ(s->sticks, std::vector<double>({0.0, 0.0}));
  EXPECT_EQ(s->velocity, Eigen::Vector2d::Zero());
  EXPECT_EQ(s->position, Eigen::Vector2d(0.1, 0.2));
  sim::OperatorInput in = at(0.04);
  in.instructions = {instruction({0.9, 0.9}), instruction({0.5, -1.0})};  // the newest counts
  s = op.step(in);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->sticks, std::vector<double>({0.5, -1.0}));
  EXPECT_DOUBLE_EQ(s->velocity[0], 0.5);  // [rad/s] sign x deflection x max velocity
  EXPECT_DOUBLE_EQ(s->velocity[1], 0.7);
  EXPECT_NEAR(s->position[0], 0.1 + 0.5 * 0.04, 1e-12);
  EXPECT_NEAR(s->position[1], 0.2 + 0.7 * 0.04, 1e-12);
  EXPECT_NEAR(s->stamp, 0.04, 1e-12);
  s = op.step(at(0.08));  // no news: still held
  EXPECT_EQ(s->sticks, std::vector<double>({0.5, -1.0}));
  in = at(0.12);
  in.instructions = {instruction({0.5, 0.5}, false)};  // no task, stale state, ...: released
  s = op.step(in);
  EXPECT_EQ(s->sticks, std::vector<double>({0.0, 0.0}));
}

TEST(SimOperators, FollowStopsAJointAtItsLimitAndStartsEpisodesOver) {
  const RobotModel robot = arm();
  sim::FollowOperator op(robot, robot.control_patterns[0], demo("start"), 2.0);
  ASSERT_TRUE(op.begin());
  sim::OperatorInput in = at(0.0);
  in.instructions = {instruction({1.0, 0.0})};
  std::size_t n = 0;
  std::optional<sim::OperatorSample> last;
  while (auto s = op.step(in)) {
    in.instructions.clear();
    last = s;
    ++n;
  }
  EXPECT_EQ(n, 50u);  // 2 s at 25 Hz
  EXPECT_EQ(last->position[0], robot.joints[0].max_position);
  EXPECT_EQ(last->velocity[0], 0.0);  // held against the limit: the cylinder stops
  EXPECT_EQ(last->sticks[0], 1.0);    // while the stick stays pushed
  ASSERT_TRUE(op.begin());
  const auto s = op.step(at(3.0));
  // From the start posture again, the stick still pushed: one period at 1 rad/s.
  EXPECT_NEAR(s->position[0], 0.1 + 0.04, 1e-12);
  EXPECT_EQ(s->position[1], 0.2);
  EXPECT_NEAR(s->stamp, 2.0 + 0.04, 1e-12);            // stamps keep increasing
}

TEST(SimOperators, JoystickReleasesTheSticksWhenTheSampleIsTooOld) {
  const RobotModel robot = arm();
  sim::JoystickOperator op(robot, robot.control_patterns[0], demo("start"), 60.0, 0.5);
  ASSERT_TRUE(op.begin());
  sim::OperatorInput in = at(10.0);
  in.joystick = {{"plain", {0.25, -0.5}}};
  auto s = op.step(in);
  EXPECT_EQ(s->sticks, std::vector<double>({0.25, -0.5}));
  EXPECT_DOUBLE_EQ(s->velocity[1], 0.35);
  s = op.step(at(10.5));  // exactly the timeout: still held
  EXPECT_EQ(s->sticks, std::vector<double>({0.25, -0.5}));
  s = op.step(at(10.51));  // older than the timeout: released
  EXPECT_EQ(s->sticks, std::vector<double>({0.0, 0.0}));
  EXPECT_EQ(s->velocity, Eigen::Vector2d::Zero());
}

TEST(SimOperators, JoystickReadsASampleInItsOwnPattern) {
  const RobotModel robot = arm();
  sim::JoystickOperator op(robot, robot.control_patterns[0], demo("start"), 60.0, 0.5);
  ASSERT_TRUE(op.begin());
  sim::OperatorInput in = at(1.0);
  in.joystick = {{"swapped", {-0.5, 0.25}}};  // right y, left x
  const auto s = op.step(in);
  EXPECT_EQ(s->sticks, std::vector<double>({0.25, -0.5}));  // left x, right y
}

TEST(SimOperators, NoviceSessionEndsAndCountsWhatItWasTold) {
  const RobotModel robot = sim::default_excavator();
  study::StudyConfig config;
  config.max_cycle_time = 2.0;  // [s] no dump within 2 s: the session times out
  study::NoviceOperator op(robot, config, sim::Display::kBars, 3, 1, 1);
  const auto e = op.begin();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->name, "novice session 1");
  EXPECT_EQ(e->objects.size(), 2u);  // pile and truck
  const ControlPattern& iso = *robot.find_pattern(config.pattern);
  std::vector<sim::OperatorSample> samples;
  for (std::uint64_t seq = 0;; ++seq) {
    sim::OperatorInput in = at(0.0, seq);
    if (seq == 4) {  // two answers to sample 3: a malformed one (counted apart) and a good one
      sim::InstructionInput ok = instruction(std::vector<double>(iso.axes.size(), 0.5));
      ok.source_sequence = 3;
      ok.current_primitive = std::string(robot.dof(), '2');
      ok.policy_version = 7;
      sim::InstructionInput bad = ok;
      bad.current_primitive = "x";
      in.instructions = {bad, ok};
    }
    auto s = op.step(in);
    if (!s) break;
    if (seq == 4) {
      EXPECT_EQ(s->counted, std::vector<std::string>({"instructions_malformed"}));
    }
    ASSERT_EQ(s->sticks.size(), iso.axes.size());
    samples.push_back(*s);
  }
  ASSERT_EQ(samples.size(), 50u);  // 2 s at 25 Hz
  EXPECT_TRUE(samples.back().session_done);
  ASSERT_FALSE(samples.back().notes.empty());
  EXPECT_TRUE(samples.back().notes.front().warning);  // timed out
  for (std::size_t i = 1; i < samples.size(); ++i) {
    EXPECT_NEAR(samples[i].stamp - samples[i - 1].stamp, 0.04, 1e-9);
    EXPECT_FALSE(samples[i - 1].session_done);
  }
  const study::NoviceTotals& t = op.totals();
  EXPECT_EQ(t.sessions, 1u);
  EXPECT_EQ(t.instructions, 2u);
  EXPECT_EQ(t.answered, 1u);
  EXPECT_EQ(t.policy_version, 7u);
  EXPECT_EQ(t.samples, 50u);
  EXPECT_NEAR(t.simulated, 2.0, 1e-9);
  EXPECT_EQ(t.metrics.completed, 0u);
  EXPECT_FALSE(op.begin());  // one session, then done
}

}  // namespace
}  // namespace coteach::test
