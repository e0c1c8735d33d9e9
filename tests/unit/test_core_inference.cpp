// The goal-directed instruction (docs/algorithms.md, section 4) on small hand-made cases: a
// 2-joint robot sweeping between two objects, driven by a follower that does exactly what the
// screen says.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <random>
#include <tuple>

#include "core_fixtures.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"

namespace coteach {
namespace {

PrimitiveCode code(const char* text) { return primitive_from_string(text, 2); }

InstructionPolicy sweep_policy(const RobotModel& robot, int pause_at_b = 0) {
  std::vector<Demonstration> demos{test::sweep_demo(robot, 4, pause_at_b),
                                   test::sweep_demo(robot, 4, pause_at_b)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  return train_policy(robot, demos, params);
}

struct FollowerRun {
  std::vector<Instruction> log;    // one per sample
  std::vector<Eigen::VectorXd> q;  // joint positions [rad] per sample
};

// The pure follower: sticks = the instructed deflections `delay` samples late; every joint
// integrates sign * deflection * max_velocity, stopping at its limits (no lag, no noise).
FollowerRun follow(const InstructionPolicy& policy, const RobotModel& robot,
           const std::vector<TaskObject>& objects, Eigen::VectorXd q, int samples, int delay) {
  Instructor ins(policy, robot, "iso");
  ins.reset(objects);
  const ControlPattern& pattern = ins.pattern();
  const double dt = 1.0 / robot.sample_rate;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(q.size());
  std::deque<std::vector<double>> pending;
  std::vector<double> sticks(pattern.axes.size(), 0.0);
  FollowerRun run;
  for (int i = 0; i < samples; ++i) {
    const Instruction& out = ins.step(i * dt, q.data(), v.data());
    run.log.push_back(out);
    run.q.push_back(q);
    pending.push_back(out.joystick);
    if (static_cast<int>(pending.size()) >= delay) {
      sticks = pending.front();
      pending.pop_front();
    }
    v.setZero();
    for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
      const StickAxis& ax = pattern.axes[a];
      v[static_cast<Eigen::Index>(ax.joint)] +=
          ax.sign * sticks[a] * robot.joints[ax.joint].max_velocity;
    }
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      const JointSpec& s = robot.joints[static_cast<std::size_t>(j)];
      const double next = std::clamp(q[j] + v[j] * dt, s.min_position, s.max_position);
      v[j] = (next - q[j]) / dt;
      q[j] = next;
    }
  }
  return run;
}

// Sweeps completed: joint 0 went from near a (0 rad) to near b (0.8 rad) and back.
int sweeps(const FollowerRun& run) {
  int done = 0;
  bool at_b = false;
  for (const Eigen::VectorXd& q : run.q) {
    if (!at_b && q[0] > 0.7) at_b = true;
    if (at_b && q[0] < 0.1) {
      at_b = false;
      ++done;
    }
  }
  return done;
}

std::vector<std::pair<double, PrimitiveCode>> changes(const FollowerRun& run) {
  std::vector<std::pair<double, PrimitiveCode>> out;
  for (const Instruction& i : run.log) {
    if (i.changed) out.emplace_back(i.time, i.instructed);
  }
  return out;
}

// A -> B -> A within `window` seconds, counted by hand (independent of the study's counter).
int reversals(const FollowerRun& run, double window) {
  int n = 0;
  const auto c = changes(run);
  for (std::size_t k = 1; k < c.size(); ++k) {
    const PrimitiveCode before = k >= 2 ? c[k - 2].second : run.log.front().instructed;
    if (c[k].second == before && c[k].first - c[k - 1].first < window) ++n;
  }
  return n;
}

TEST(Instructor, AFollowerOfTheScreenCompletesTheTask) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  // The experts' cycle lasts 140 samples (5.6 s); 30 s leave room for 5 of them.
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 750, 1);
  EXPECT_GE(sweeps(run), 4);
  EXPECT_EQ(reversals(run, 0.5), 0);
  // Every instruction of the cycle appears, in the experts' order after a swing to b.
  std::vector<PrimitiveCode> seen;
  for (const auto& [t, c] : changes(run)) seen.push_back(c);
  for (const char* c : {"12", "21", "23", "32"}) {
    EXPECT_NE(std::find(seen.begin(), seen.end(), code(c)), seen.end()) << c;
  }
  const auto swing_b = std::find(seen.begin(), seen.end(), code("12"));
  ASSERT_NE(swing_b, seen.end());
  ASSERT_LT(swing_b + 1, seen.end());
  EXPECT_EQ(*(swing_b + 1), code("21")) << "at b the experts raise joint 1 next";
  // Never "hold still" without end: the machine never stands still for more than 0.5 s.
  int still = 0, longest = 0;
  for (std::size_t i = 1; i < run.q.size(); ++i) {
    still = (run.q[i] - run.q[i - 1]).norm() < 1e-9 ? still + 1 : 0;
    longest = std::max(longest, still);
  }
  EXPECT_LE(longest, 12);
}

TEST(Instructor, ALateFollowerStillCompletesTheTaskWithoutReversals) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 1000, 8);  // 0.32 s late
  EXPECT_GE(sweeps(run), 4);
  EXPECT_EQ(reversals(run, 0.5), 0);
}

TEST(Instructor, TheInstructionCarriesItsTargetAndProgress) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 60, 1);
  // The first instruction is the swing towards b: its target is a subgoal at object b, a chord
  // of 0.8 rad at the tool radius of 0.3 m away.
  const Instruction& first = run.log.front();
  ASSERT_EQ(first.instructed, code("12"));
  ASSERT_GE(first.target.subgoal, 0);
  EXPECT_EQ(first.target.object, 1u);
  EXPECT_NEAR(first.target.distance, 2 * 0.3 * std::sin(0.4), 0.02);
  EXPECT_EQ(first.target.progress, 0.0);
  EXPECT_FALSE(first.target.timed);
  // While it holds, the distance shrinks and the progress grows.
  double last_distance = first.target.distance, last_progress = 0.0;
  std::size_t i = 1;
  for (; i < run.log.size() && run.log[i].instructed == code("12"); ++i) {
    EXPECT_LE(run.log[i].target.distance, last_distance + 1e-12) << "sample " << i;
    EXPECT_GE(run.log[i].target.progress, last_progress - 1e-12) << "sample " << i;
    last_distance = run.log[i].target.distance;
    last_progress = run.log[i].target.progress;
  }
  ASSERT_LT(i, run.log.size()) << "the swing never ended";
  EXPECT_GT(last_progress, 0.8);
  EXPECT_LT(last_distance, 0.05);
  EXPECT_EQ(run.log[i].event, PlanEvent::kArrived);
  // What follows at b is announced while swinging: "21".
  ASSERT_FALSE(first.next_ranked.empty());
  EXPECT_EQ(first.next_ranked.front(), code("21"));
}

// A hold the experts make lasts as long as theirs, then the plan moves on (no dead end).
TEST(Instructor, AHoldLastsAsLongAsTheExpertsHeldThenMovesOn) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot, 25);  // 1.0 s at b after every swing
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 500, 1);
  std::size_t begin = 0;
  while (begin < run.log.size() && run.log[begin].instructed != stationary_primitive(2)) ++begin;
  ASSERT_LT(begin, run.log.size()) << "the experts' 1 s hold at b was never instructed";
  EXPECT_TRUE(run.log[begin].target.timed);
  EXPECT_NEAR(run.log[begin].target.time_remaining, 1.0, 0.1);
  std::size_t end = begin;
  while (end < run.log.size() && run.log[end].instructed == stationary_primitive(2)) ++end;
  ASSERT_LT(end, run.log.size()) << "the hold never ended";
  const double held = run.log[end].time - run.log[begin].time;
  EXPECT_NEAR(held, 1.0, 0.1);
  EXPECT_EQ(run.log[end].event, PlanEvent::kTimeUp);
  EXPECT_EQ(run.log[end].instructed, code("21"));
  EXPECT_GE(sweeps(run), 2);
}

// Holds shorter than min_hold are hesitations: never instructed.
TEST(Instructor, ShortExpertPausesAreNotInstructed) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot, 5);  // 0.2 s pauses
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 400, 1);
  for (const Instruction& i : run.log) ASSERT_NE(i.instructed, stationary_primitive(2));
  EXPECT_GE(sweeps(run), 2);
}

// A motion that would run into a joint limit is re-planned instead of being held there: the
// plan sees that the swing stops at the limit, short of b, and moves on.
TEST(Instructor, AMotionBlockedByAJointLimitIsReplanned) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  RobotModel limited = robot;
  limited.joints[0].max_position = 0.6;  // [rad] b is at 0.8 rad: the swing cannot get there
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, limited, objects, Eigen::Vector2d(0.0, 0.0), 300, 1);
  ASSERT_EQ(run.log.front().instructed, code("12"));
  std::size_t end = 0;
  while (end < run.log.size() && run.log[end].instructed == code("12")) ++end;
  ASSERT_LT(end, run.log.size()) << "the swing into the limit was instructed for ever";
  EXPECT_GT(run.q[end][0], 0.45) << "re-planned long before the limit";
  // At the limit the swing is never instructed for more than a sample.
  int at_limit = 0;
  for (std::size_t i = 0; i < run.log.size(); ++i) {
    if (run.q[i][0] >= 0.6 - 1e-9 && run.log[i].instructed == code("12")) ++at_limit;
  }
  EXPECT_LE(at_limit, 1);
  // The machine goes on working (joint 1 moves, the swing comes back) instead of standing.
  double joint1_travel = 0.0;
  for (std::size_t i = end + 1; i < run.q.size(); ++i) {
    joint1_travel += std::abs(run.q[i][1] - run.q[i - 1][1]);
  }
  EXPECT_GT(joint1_travel, 0.2);
  bool back_at_a = false;
  for (std::size_t i = end; i < run.q.size(); ++i) back_at_a = back_at_a || run.q[i][0] < 0.1;
  EXPECT_TRUE(back_at_a) << "the swing back to a never came";
}

TEST(Instructor, DesiredVelocityAndJoystickScaleWithMaxVelocityAndSign) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  RobotModel other = robot;
  other.joints[0].max_velocity = 2.0;       // [rad/s]
  other.control_patterns[0].axes[0].sign = -1.0;
  Instructor ins(p, other, "iso");
  ins.reset(test::sweep_demo(robot, 1).objects);
  const Eigen::Vector2d q(0.0, 0.0), v(0.0, 0.0);
  const Instruction& out = ins.step(0.0, q.data(), v.data());
  ASSERT_EQ(out.instructed, code("12"));
  // Far from b the speed is theta's mean of "12": 0.5 rad/s on joint 0, joint 1 still.
  EXPECT_NEAR(out.desired_velocity[0], 0.5, 1e-9);
  EXPECT_EQ(out.desired_velocity[1], 0.0);
  // Stick = sign * v / max_velocity = -1 * 0.5 / 2.0.
  EXPECT_NEAR(out.joystick[0], -0.25, 1e-9);
  EXPECT_EQ(out.joystick[1], 0.0);
  EXPECT_THROW(Instructor(p, robot, "no-such-pattern"), std::invalid_argument);
  EXPECT_THROW(Instructor(p, test::planar_robot(3), "iso"), std::invalid_argument);
}

// Near the target the instructed speed ramps down (never below min_speed_fraction of theta).
TEST(Instructor, SpeedRampsDownNearTheTarget) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 60, 1);
  double slowest = 1.0;
  for (const Instruction& i : run.log) {
    if (i.instructed != code("12")) break;
    slowest = std::min(slowest, i.desired_velocity[0] / 0.5);
  }
  EXPECT_LT(slowest, 0.9);
  EXPECT_GE(slowest, p.params.guidance.min_speed_fraction - 1e-9);
}

TEST(Instructor, FlagsAPrimitiveNoExpertExecuted) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const Demonstration d = test::sweep_demo(robot, 1);
  Instructor ins(p, robot, "iso");
  ins.reset(d.objects);
  const Eigen::VectorXd at_b = d.position.row(40).transpose();
  const Eigen::Vector2d still(0.0, 0.0);
  Instruction out;
  for (int i = 0; i < 10; ++i) out = ins.step(0.04 * i, at_b.data(), still.data());
  EXPECT_FALSE(out.erroneous);
  const Eigen::Vector2d wrong(0.5, 0.4);  // "11": never executed by the experts
  for (int i = 10; i < 20; ++i) out = ins.step(0.04 * i, at_b.data(), wrong.data());
  EXPECT_EQ(out.current, code("11"));
  EXPECT_TRUE(out.erroneous);
  EXPECT_FALSE(out.operator_matches);
}

// Expert replay: the forecast (the learned model's next primitive) matches what the expert did
// next at most boundaries of this deterministic task.
TEST(Instructor, ForecastPredictsTheExpertsNextPrimitive) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const Demonstration d = test::sweep_demo(robot, 2);
  Instructor ins(p, robot, "iso");
  ins.reset(d.objects);
  // Boundaries at samples 40, 55, 70, 110, 125 (then repeating every 140).
  const std::vector<std::pair<std::size_t, const char*>> expected = {
      {39, "21"}, {54, "23"}, {69, "32"}, {109, "21"}, {124, "23"}, {139, "12"}};
  std::size_t k = 0;
  for (std::size_t i = 0; i < 140; ++i) {
    const Eigen::VectorXd q = d.position.row(static_cast<Eigen::Index>(i)).transpose();
    const Eigen::VectorXd v = d.velocity.row(static_cast<Eigen::Index>(i)).transpose();
    const Instruction& out = ins.step(d.time[i], q.data(), v.data());
    if (k < expected.size() && i == expected[k].first) {
      ASSERT_FALSE(out.forecast.empty());
      EXPECT_EQ(out.forecast.front(), code(expected[k].second)) << "sample " << i;
      ++k;
    }
  }
}

// The sweep with joint 1 (the pitch joint of the planar robot: pitch = q1, wrapped) offset so
// that raising it carries the tool's pitch across +-pi: the subgoal at the top of the raise has
// pitch -pi + 0.14 while the raise starts at pi - 0.1.
Demonstration wrapped_sweep(const RobotModel& robot, int cycles, double offset) {
  Demonstration d = test::sweep_demo(robot, cycles);
  d.position.col(1).array() += offset;
  d.pose = poses_from_positions(robot, d.position);
  d.objects = {{"a", d.pose.row(0).head<3>().transpose()}, {"b", d.pose.row(40).head<3>().transpose()}};
  return d;
}

// Pitch differences are wrapped: across +-pi the instruction's pitch error is the short way
// round (|error| < 0.5 rad here), and a follower of the screen still completes the task.
TEST(Instructor, PitchErrorIsWrappedAcrossPi) {
  RobotModel robot = test::planar_robot(2);
  robot.joints[1].min_position = -1.0;
  robot.joints[1].max_position = 4.5;  // [rad] room for the raise past pi
  const double offset = std::numbers::pi - 0.1;
  std::vector<Demonstration> demos{wrapped_sweep(robot, 4, offset), wrapped_sweep(robot, 4, offset)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  const InstructionPolicy p = train_policy(robot, demos, params);
  const FollowerRun run =
      follow(p, robot, demos[0].objects, Eigen::Vector2d(0.0, offset), 750, 1);
  EXPECT_GE(sweeps(run), 4);
  int across = 0;
  for (std::size_t i = 0; i < run.log.size(); ++i) {
    const Instruction& ins = run.log[i];
    if (ins.target.subgoal < 0) continue;
    const double live = robot.forward_kinematics(run.q[i])[3];
    const double raw = ins.target.pose[3] - live;
    if (std::abs(raw) <= std::numbers::pi) continue;
    ++across;
    EXPECT_NEAR(ins.target.pitch_error, std::remainder(raw, 2 * std::numbers::pi), 1e-9) << i;
    EXPECT_LT(std::abs(ins.target.pitch_error), 0.5) << "sample " << i;
  }
  EXPECT_GT(across, 10) << "the run never had its target across +-pi";
}

// The confidence belongs to the instruction shown, recomputed at every decision (it is the
// chosen candidate's share of the feasible candidates' weight). The sweep (two subgoals, a and
// b; the raise and lower of joint 1 are timed moves inside them), by hand, with Lidstone 0.1 over
// the 4 primitives:
// - at a from rest only Pi decides, and only the swing leaves a: 1;
// - at b after the swing, pi(X_b)[12] = (21: 8, 23: 0, 32: 0) + 0.1 each: 8.1 / 8.3;
// - after the raise, pi(X_b)[21] = (23: 8) + 0.1, the raise itself excluded (just replaced),
//   32 0.1: 8.1 / 8.2;
// - back at a after the lower, pi(X_a)[23] = (12: 6) + 0.1, 21 0.1: 6.1 / 6.2.
TEST(Instructor, ConfidenceIsTheShareOfTheInstructionShown) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 200, 1);
  std::vector<std::pair<PrimitiveCode, double>> decisions;
  for (std::size_t i = 0; i < run.log.size(); ++i) {
    if (i == 0 || run.log[i].changed) {
      decisions.emplace_back(run.log[i].instructed, run.log[i].confidence);
    } else {
      EXPECT_EQ(run.log[i].confidence, run.log[i - 1].confidence) << "sample " << i;
    }
  }
  // The swings come once the wiggles have filled the experts' stay (1.2 s at b, 1.05 s at a):
  // the timed wiggles are no longer candidates then, and the swing is all that is left.
  const std::vector<std::pair<const char*, double>> expected = {
      {"12", 1.0}, {"21", 8.1 / 8.3}, {"23", 8.1 / 8.2}, {"32", 1.0},
      {"21", 8.1 / 8.3}, {"23", 8.1 / 8.2}, {"12", 1.0}};
  ASSERT_GE(decisions.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(decisions[k].first, code(expected[k].first)) << "decision " << k;
    EXPECT_NEAR(decisions[k].second, expected[k].second, 1e-9) << "decision " << k;
  }
}

// An operator who switches to the instruction on screen is never flagged, even on a sample on
// which the plan moves on: the erroneous-action rule judges the operator's new primitive
// against the instruction in force before that sample's re-planning. The operators here are
// erratic (three random seeds): each stretch of 3..10 samples one either does what the screen
// showed or one of the experts' primitives at random (0.4 rad/s per moving joint).
TEST(Instructor, FollowingTheInstructionIsNeverErroneous) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const double dt = 1.0 / robot.sample_rate;
  int flagged = 0, moved_on = 0;
  for (const std::uint64_t seed : {17u, 18u, 19u}) {  // three erratic operators
    Instructor ins(p, robot, "iso");
    ins.reset(objects);
    std::mt19937_64 rng(seed);
    Eigen::Vector2d q(0.0, 0.0), v(0.0, 0.0);
    PrimitiveCode doing = stationary_primitive(2);
    int left = 0;
    std::vector<Instruction> log;
    for (int i = 0; i < 6000; ++i) {
      log.push_back(ins.step(i * dt, q.data(), v.data()));
      if (left-- <= 0) {
        left = 3 + static_cast<int>(rng() % 8);
        doing = rng() % 2 ? log.back().instructed
                          : p.primitives[rng() % p.primitive_count()].code;
      }
      for (Eigen::Index j = 0; j < 2; ++j) {
        const Motion m = primitive_motion(doing, static_cast<std::size_t>(j));
        v[j] = m == Motion::kPositive ? 0.4 : m == Motion::kNegative ? -0.4 : 0.0;
        const JointSpec& s = robot.joints[static_cast<std::size_t>(j)];
        const double next = std::clamp(q[j] + v[j] * dt, s.min_position, s.max_position);
        v[j] = (next - q[j]) / dt;
        q[j] = next;
      }
    }
    for (std::size_t i = 1; i < log.size(); ++i) {
      flagged += log[i].erroneous;
      if (log[i].current == log[i - 1].current || log[i].current != log[i - 1].instructed) {
        continue;
      }
      EXPECT_FALSE(log[i].erroneous)
          << "operator " << seed << ", sample " << i << ": switched to the instruction shown";
      moved_on += log[i].instructed != log[i - 1].instructed;
    }
  }
  EXPECT_GT(flagged, 0) << "the erratic operators were never flagged: the check is vacuous";
  EXPECT_GT(moved_on, 0) << "the plan never moved on as an operator switched to it";
}

}  // namespace
}  // namespace coteach

namespace coteach {
namespace {

// The trained edge "12" (swing towards b) and the subgoal it starts from (at a).
const SubgoalEdge& swing_to_b(const InstructionPolicy& p) {
  const auto e = std::find_if(p.edges.begin(), p.edges.end(), [&](const SubgoalEdge& x) {
    return x.primitive == code("12") && x.to != x.from;
  });
  EXPECT_NE(e, p.edges.end());
  return *e;
}

// Edges in the order training stores them (from, primitive string, to).
void sort_edges(InstructionPolicy& p) {
  std::sort(p.edges.begin(), p.edges.end(), [&](const SubgoalEdge& x, const SubgoalEdge& y) {
    return std::tuple(x.from, primitive_to_string(x.primitive, 2), x.to) <
           std::tuple(y.from, primitive_to_string(y.primitive, 2), y.to);
  });
}

SubgoalEdge& edge_of(InstructionPolicy& p, std::size_t from, const char* primitive) {
  const auto e = std::find_if(p.edges.begin(), p.edges.end(), [&](const SubgoalEdge& x) {
    return x.from == from && x.primitive == code(primitive);
  });
  EXPECT_NE(e, p.edges.end()) << "no edge " << primitive << " out of subgoal " << from;
  return *e;
}

// Largest swing angle [rad] of the run.
double furthest_swing(const FollowerRun& run) {
  double m = -1e9;
  for (const Eigen::VectorXd& q : run.q) m = std::max(m, q[0]);
  return m;
}

// A timed move made inside a subgoal (here: the experts' many short swing segments at a, made
// into one 3 s "12" inside a) applies only while the machine stays there. Followed blindly for
// 3 s at 0.5 rad/s, it would carry the swing to 1.5 rad, 0.7 rad past b (0.8 rad). Once the
// pose leaves a's stay radius the plan moves on ("left") and the swing ends at b.
TEST(Instructor, ATimedMoveThatLeavesItsSubgoalIsReplanned) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const SubgoalEdge to_b = swing_to_b(p);
  SubgoalEdge inside = to_b;
  inside.to = inside.from;
  inside.count = 100;  // the experts' "12" at a stays inside a a hundred times more often
  inside.duration_mean = inside.duration_max = 3.0;
  inside.arrival_offset.setZero();
  // No angle the experts end it at (the copy's joint arrivals are those of the swing to b).
  inside.arrival_joints.resize(0);
  inside.arrival_joints_sd.resize(0);
  p.edges.push_back(inside);
  sort_edges(p);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;

  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 750, 1);
  const bool left = std::any_of(run.log.begin(), run.log.end(), [](const Instruction& i) {
    return i.event == PlanEvent::kLeft;
  });
  EXPECT_TRUE(left);
  EXPECT_LT(furthest_swing(run), 0.9) << "the timed swing was carried past b";
  EXPECT_GE(sweeps(run), 3);

  // The same policy with the stay radius out of reach: the timed swing runs its 3 s.
  InstructionPolicy unbounded = p;
  unbounded.params.guidance.stay_mahalanobis2 = 1e12;
  EXPECT_GT(furthest_swing(follow(unbounded, robot, objects, Eigen::Vector2d(0.0, 0.0), 750, 1)),
            1.2);
}

// "Until" is where the experts making this move arrived (the edge's arrival offset from the
// target subgoal's mean), not the subgoal's mean. b lies at swing 0.8 rad, radius 0.3 m. A
// swing angle of 0.6 rad is, in b's radial frame (x from the base towards b, y = z cross x),
// x = 0.3 cos(0.2) - 0.3 = -0.00599 m and y = -0.3 sin(0.2) = -0.05960 m, same height and pitch.
// With that offset on the edge, the swing towards b ends near 0.6 rad instead of 0.8 rad.
// Without the experts' joint arrivals (a policy trained on segments that carry no joint
// positions): the pose rules alone.
InstructionPolicy without_joint_arrivals(InstructionPolicy p) {
  for (SubgoalEdge& e : p.edges) {
    e.arrival_joints.resize(0);
    e.arrival_joints_sd.resize(0);
  }
  return p;
}

TEST(Instructor, TheInstructionLeadsToWhereTheExpertsArrived) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = without_joint_arrivals(sweep_policy(robot));
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  // The first swing only (60 samples = 2.4 s at 0.5 rad/s). It ends about 0.1 rad before its
  // point: the arrival is announced one reaction time early (prior 0.2 s) so that the
  // operator's stop lands there.
  const FollowerRun plain = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 60, 1);
  EXPECT_NEAR(furthest_swing(plain), 0.8 - 0.1, 0.03);

  const SubgoalEdge e = swing_to_b(p);
  for (SubgoalEdge& x : p.edges) {
    if (x.from == e.from && x.primitive == e.primitive && x.to == e.to) {
      x.arrival_offset << -0.00599, -0.05960, 0.0, 0.0;
    }
  }
  // The offset is relative to the subgoal's mean (which sits within millimetres of b).
  const double mean_y = p.subgoals[e.to].mean[1];
  const FollowerRun shifted = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 60, 1);
  EXPECT_NEAR(furthest_swing(shifted) - furthest_swing(plain), -0.2, 0.03);
  const Instruction& first = shifted.log.front();
  ASSERT_EQ(first.instructed, code("12"));
  EXPECT_NEAR(first.target.pose[1], mean_y - 0.05960, 1e-9) << "target pose = mean + offset";
}

// Where the experts stop a joint at one angle whatever the placement, and the subgoal's pose is
// the looser description (its spread, seen along that joint, is wider), the move goes on to that
// angle: the pose alone would end it early. Where the pose is the tighter one, the angle is
// not a goal.
TEST(Instructor, AJointTheExpertsStopAtOneAngleCarriesTheMoveThere) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const SubgoalEdge e = swing_to_b(p);
  ASSERT_EQ(e.arrival_joints.size(), 2) << "training stores the experts' joint arrivals";
  EXPECT_NEAR(e.arrival_joints[0], 0.8, 0.02) << "the sweep's experts stop the swing at b";
  EXPECT_LT(e.arrival_joints_sd[0], 0.02);
  // Say the experts stopped this swing at 1.0 rad (±0.01), past b, and b's subgoal is loose
  // (0.1 m, 0.1 rad): the swing goes on to 1.0 rad, where the pose alone ends it near b.
  InstructionPolicy wide = p;
  wide.subgoals[e.to].covariance = Eigen::Matrix4d::Identity() * 0.01;
  for (SubgoalEdge& x : wide.edges) {
    if (x.from == e.from && x.primitive == e.primitive && x.to == e.to) {
      x.arrival_joints[0] = 1.0;
      x.arrival_joints_sd[0] = 0.01;
      x.duration_max = 3.0;  // as long as such a swing takes
    }
  }
  const FollowerRun pose_only = follow(without_joint_arrivals(wide), robot, objects,
                                       Eigen::Vector2d(0.0, 0.0), 100, 1);
  const FollowerRun with_joints = follow(wide, robot, objects, Eigen::Vector2d(0.0, 0.0), 100, 1);
  EXPECT_NEAR(furthest_swing(pose_only), 0.75, 0.06) << "the pose ends the swing near b";
  // On to 0.99 rad (1.0 less one sd), the end announced a reaction time early (the measured
  // one, about 0.13 s here, at 0.5 rad/s).
  EXPECT_GT(furthest_swing(with_joints), 0.9)
      << "the swing goes on to where the experts stopped it";
  EXPECT_LE(furthest_swing(with_joints), 1.0);
  // Past b, still swinging: the progress shown is the joint's way to its goal, not the pose's
  // (which would fall as the pose leaves b behind).
  bool seen = false;
  for (std::size_t i = 1; i < with_joints.q.size() && !seen; ++i) {
    if (with_joints.q[i][0] < 0.9 || with_joints.log[i].instructed != code("12")) continue;
    const InstructionTarget& t = with_joints.log[i].target;
    EXPECT_GT(t.progress, 0.85);
    EXPECT_LT(t.progress, 1.0);
    EXPECT_GE(t.progress, with_joints.log[i - 1].target.progress);
    // The instruction says how much further: 0.99 rad less where the swing is.
    ASSERT_EQ(t.joint_to_go.size(), 2);
    EXPECT_NEAR(t.joint_to_go[0], 0.99 - with_joints.q[i][0], 1e-9);
    EXPECT_EQ(t.joint_to_go[1], 0.0);
    seen = true;
  }
  EXPECT_TRUE(seen) << "the swing was still instructed past 0.9 rad";
  // The experts' angles spread wider than the subgoal's pose does along the swing: no goal.
  InstructionPolicy loose = p;
  loose.subgoals[e.to].covariance = sweep_policy(robot).subgoals[e.to].covariance;
  for (SubgoalEdge& x : loose.edges) {
    if (x.from == e.from && x.primitive == e.primitive && x.to == e.to) {
      x.arrival_joints[0] = 1.2;
      x.arrival_joints_sd[0] = 0.14;
    }
  }
  const FollowerRun tight_pose = follow(loose, robot, objects, Eigen::Vector2d(0.0, 0.0), 60, 1);
  const FollowerRun plain = follow(without_joint_arrivals(loose), robot, objects,
                                   Eigen::Vector2d(0.0, 0.0), 60, 1);
  EXPECT_NEAR(furthest_swing(tight_pose), furthest_swing(plain), 1e-9);
}

// A move the experts make without leaving a subgoal is timed (it lasts their mean duration),
// but where they all ended it at one angle, that angle carries it: the sweep's experts raise
// joint 1 at a for 0.6 s at 0.4 rad/s (0.24 rad). Say they raised it to 0.45 rad (±0.01) and
// a's subgoal is loose (0.1 m, 0.1 rad): the raise goes on past 0.6 s to 0.44 rad (0.45 less
// one sd), where the timed move alone stops near 0.24 rad. (The backhoe's curl that retains the
// load is such a move: timed, it ended short of the retaining angle and the load spilled.)
TEST(Instructor, AMoveInsideASubgoalGoesOnToTheAngleTheExpertsEndedItAt) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const std::size_t a = swing_to_b(p).from;
  p.subgoals[a].covariance = Eigen::Matrix4d::Identity() * 0.01;
  SubgoalEdge& raise = edge_of(p, a, "21");
  ASSERT_EQ(raise.to, a) << "the raise at a stays inside a";
  ASSERT_GE(raise.count, 5u);
  EXPECT_NEAR(raise.duration_mean, 0.6, 0.05);
  raise.arrival_joints[1] = 0.45;
  raise.arrival_joints_sd[1] = 0.01;
  raise.duration_max = 1.5;
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  // The highest joint 1 reached while the raise at a was instructed, and the instruction's
  // "how much further" on the way.
  const auto highest_raise = [&](const FollowerRun& run, bool expect_to_go) {
    double m = -1e9;
    bool told = false;
    for (std::size_t i = 0; i < run.q.size(); ++i) {
      const Instruction& ins = run.log[i];
      if (ins.instructed != code("21") || ins.target.subgoal != static_cast<int>(a)) continue;
      m = std::max(m, run.q[i][1]);
      if (ins.target.joint_to_go.size() == 2 && run.q[i][1] > 0.3) {
        EXPECT_NEAR(ins.target.joint_to_go[1], 0.44 - run.q[i][1], 1e-9);
        told = true;
      }
    }
    EXPECT_EQ(told, expect_to_go) << "joint_to_go shown on the way past the mean duration";
    return m;
  };
  const FollowerRun timed = follow(without_joint_arrivals(p), robot, objects,
                                   Eigen::Vector2d(0.0, 0.0), 300, 1);
  const FollowerRun to_angle = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 300, 1);
  EXPECT_NEAR(highest_raise(timed, false), 0.24, 0.03) << "the timed raise lasts 0.6 s";
  const double reached = highest_raise(to_angle, true);
  // Its end is announced a reaction time early (the measured one, about 0.13 s here, at
  // 0.4 rad/s): 0.05 rad short.
  EXPECT_GT(reached, 0.44 - 0.07) << "the raise goes on to where the experts ended it";
  EXPECT_LT(reached, 0.44 + 0.02) << "and ends there";
  EXPECT_GE(sweeps(to_angle), 1) << "then the plan goes on";
}

// The experts wiggle joint 1 at a (timed "21" and "23" moves that stay inside a) before they
// swing to b; here they wiggle more often after "23" than they swing on, so the most likely move
// after every wiggle is another wiggle: a loop that never leaves a. A stay is filled with timed
// moves only for as long as the experts' stays lasted (their timed time at a per move that left
// it: (20 + 18) x 0.6 s / 8 = 2.85 s); then only the move that leads on is left.
// The counts are set by hand, so the edges' joint arrivals (from the demo's few segments) would
// read as 20 experts agreeing to the milliradian, and their joint stops (section 4.4, passed)
// would end each wiggle there: the pose rules alone here.
TEST(Instructor, TimedMovesFillAStayOnlyAsLongAsTheExpertsStayed) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = without_joint_arrivals(sweep_policy(robot));
  const std::size_t a = swing_to_b(p).from;
  edge_of(p, a, "21").count = 20;
  edge_of(p, a, "23").count = 18;
  const auto i21 = static_cast<Eigen::Index>(*p.primitive_index(code("21")));
  const auto i23 = static_cast<Eigen::Index>(*p.primitive_index(code("23")));
  p.transition_counts[a](i23, i21) = 12.0;  // after "23": another "21" 12 times, "12" 6 times
  p.transition_counts[a](i21, i23) = 20.0;
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;

  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 1500, 1);
  EXPECT_GE(sweeps(run), 4);
  // Every stay at a: from the first wiggle to the swing that leaves.
  std::vector<double> stays;
  double began = -1.0;
  for (const Instruction& i : run.log) {
    const bool wiggle = i.instructed == code("21") || i.instructed == code("23");
    const bool at_a = i.target.subgoal == static_cast<int>(a);
    if (wiggle && at_a && i.target.timed && began < 0.0) began = i.time;
    if (i.instructed == code("12") && began >= 0.0) {
      stays.push_back(i.time - began);
      began = -1.0;
    }
  }
  ASSERT_GE(stays.size(), 3u);
  for (const double t : stays) {
    EXPECT_GE(t, 2.85 - 0.1);  // as long as the experts' stays (5 wiggles of 0.6 s: 3.0 s)
    EXPECT_LE(t, 2.85 + 0.6 + 0.1);
  }
}

// The stay budget counts a stay at one subgoal: an operator's own move at another subgoal starts
// a stay there. At a, the plan fills the stay with the experts' wiggles (0.6 s "21" then "23":
// a's whole budget, 1.2 s) and then instructs the swing to b. On the second swing (the first
// one comes from the start, with no stay at a before it) this operator stops short of b, inside
// b's stay radius, and wiggles as the experts do on arriving at b: the plan follows (adopted),
// since a stay at b has used none of b's time yet.
TEST(Instructor, AnOperatorsOwnMoveAtTheNextSubgoalStartsAStayThere) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const std::size_t a = swing_to_b(p).from;
  const std::size_t b = swing_to_b(p).to;
  constexpr double kVar = 0.0025;  // b's subgoal: 0.05 m, 0.05 rad
  p.subgoals[b].covariance = Eigen::Matrix4d::Identity() * kVar;
  for (SubgoalEdge& e : p.edges) {
    if (e.from == a && e.to == b) e.arrival_offset.setZero();  // "until" is b's mean
    // The experts' wiggles at b are quicker: b's budget (0.6 s) is less than the 1.2 s the
    // plan's stay at a has used by the time it sends the operator to b.
    if (e.from == b && e.to == b) e.duration_mean = 0.3;
  }
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  Instructor ins(p, robot, "iso");
  ins.reset(objects);
  const double dt = 1.0 / robot.sample_rate;
  Eigen::Vector2d q(0.0, 0.0), v(0.0, 0.0);
  std::vector<double> sticks(ins.pattern().axes.size(), 0.0);
  int swings_to_b = 0, wiggle = -1;  // samples of the operator's own wiggle done, once begun
  bool adopted = false;
  for (int i = 0; i < 1500 && !adopted && wiggle < 30; ++i) {
    const Instruction& out = ins.step(i * dt, q.data(), v.data());
    const bool toward_b = out.instructed == code("12") && out.target.subgoal == static_cast<int>(b);
    if (out.changed && toward_b) ++swings_to_b;
    const double m2 = out.target.offset.squaredNorm() / kVar;
    if (wiggle < 0 && swings_to_b == 2 && toward_b && m2 < 9.0) {
      EXPECT_GT(m2, 3.36) << "stopped short of b's arrival";
      wiggle = 0;
    }
    if (wiggle >= 0) {
      adopted = out.event == PlanEvent::kAdopted && out.instructed == code("21") &&
                out.target.subgoal == static_cast<int>(b) && out.target.timed;
      v << 0.0, 0.4;  // the operator's own wiggle at b
      ++wiggle;
    } else {
      v.setZero();
      const ControlPattern& pattern = ins.pattern();
      for (std::size_t k = 0; k < pattern.axes.size(); ++k) {
        const StickAxis& ax = pattern.axes[k];
        v[static_cast<Eigen::Index>(ax.joint)] +=
            ax.sign * sticks[k] * robot.joints[ax.joint].max_velocity;
      }
      sticks = out.joystick;  // acted on one sample late
    }
    q += v * dt;
  }
  ASSERT_GE(wiggle, 0) << "the second swing to b never came within b's stay radius";
  EXPECT_TRUE(adopted) << "the operator's wiggle at b was not followed";
}

// b' is a second subgoal where b is (the experts pause there before swinging back: the
// hold's states made their own cluster). From b the experts went on to b', and the machine is
// already inside it: b' counts as reached, and what the experts do there follows (the 1 s hold,
// then the swing back), instead of steering toward a subgoal further on and skipping it.
TEST(Instructor, AlreadyInsideTheSubgoalTheExpertsWentToNextItCountsAsReached) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot, 25);  // 1.0 s hold at b after every swing
  const std::size_t b = swing_to_b(p).to;
  const std::size_t a = swing_to_b(p).from;
  const std::size_t b2 = p.subgoal_count();
  p.subgoals.push_back(p.subgoals[b]);
  const auto n = static_cast<Eigen::Index>(p.subgoal_count());
  p.subgoal_counts.conservativeResize(n, n);
  p.subgoal_counts.row(n - 1).setZero();
  p.subgoal_counts.col(n - 1).setZero();
  p.subgoal_counts(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(a)) = 0.0;
  p.subgoal_counts(static_cast<Eigen::Index>(b), n - 1) = 8.0;  // b -> b' -> a
  p.subgoal_counts(n - 1, static_cast<Eigen::Index>(a)) = 8.0;
  p.subgoal_start_counts.conservativeResize(n);
  p.subgoal_start_counts[n - 1] = 0.0;
  // At b' the experts hold, then swing back to a. At b they wiggle, then start the swing, which
  // they count as arriving at b' (its first samples lie in b'): from b, that move is "already
  // there", and nothing else leads on.
  const auto np = static_cast<Eigen::Index>(p.primitive_count());
  const auto index = [&](const char* c) {
    return static_cast<Eigen::Index>(*p.primitive_index(code(c)));
  };
  p.transition_counts.push_back(Eigen::MatrixXd::Zero(np, np));
  p.transition_counts.back()(index("23"), index("22")) = 8.0;  // the wiggle, the hold, the swing
  p.transition_counts.back()(index("22"), index("32")) = 8.0;
  SubgoalEdge hold = edge_of(p, b, "22");
  SubgoalEdge back = edge_of(p, b, "32");
  std::erase_if(p.edges,
                [&](const SubgoalEdge& e) { return e.from == b && e.primitive == code("22"); });
  edge_of(p, b, "32").to = b2;
  hold.from = hold.to = b2;
  back.from = b2;
  p.edges.push_back(hold);
  p.edges.push_back(back);
  sort_edges(p);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;

  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 600, 1);
  EXPECT_GE(sweeps(run), 2);
  std::size_t at = 0;  // the first instruction planned from b'
  while (at < run.log.size() && run.log[at].target.subgoal != static_cast<int>(b2)) ++at;
  ASSERT_LT(at, run.log.size()) << "b' was never reached";
  EXPECT_EQ(run.log[at].event, PlanEvent::kArrived);
  EXPECT_EQ(run.log[at].instructed, stationary_primitive(2));
  EXPECT_NEAR(run.log[at].target.time_remaining, 1.0, 0.1);
  std::size_t end = at;
  while (end < run.log.size() && run.log[end].instructed == stationary_primitive(2)) ++end;
  ASSERT_LT(end, run.log.size());
  EXPECT_EQ(run.log[end].instructed, code("32"));
  EXPECT_EQ(run.log[end].target.subgoal, static_cast<int>(a));
}

// The experts open with the swing to b and, at b, raise joint 1 ("21"). Here the episode
// starts with joint 1 raised 0.5 rad: the opening swing alone cannot reach b, and a correction
// ("23", joint 1 down: a_CL) brings the machine there. The experts never arrived at b with "23"
// (in this policy), so what they do after it says nothing; the plan goes on as the experts' own
// opening did at b (their "21"), not as if the episode were already on its way back (Pi's most
// likely next subgoal, a: the swing back).
TEST(Instructor, AnOpeningThatNeededACorrectionGoesOnAsTheExpertsOpeningsDid) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const std::size_t b = swing_to_b(p).to;
  const auto i23 = static_cast<Eigen::Index>(*p.primitive_index(code("23")));
  p.transition_counts[b].row(i23).setZero();  // no expert arrived at b with "23"
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.45, 0.5), 200, 1);
  std::vector<const Instruction*> seq;  // the instruction at the start and at every change
  for (const Instruction& i : run.log) {
    if (seq.empty() || i.changed) seq.push_back(&i);
  }
  ASSERT_GE(seq.size(), 3u);
  EXPECT_EQ(seq[0]->instructed, code("12")) << "the experts' opening";
  EXPECT_EQ(seq[1]->instructed, code("23")) << "the correction that brings the machine to b";
  EXPECT_EQ(seq[1]->event, PlanEvent::kNoProgress);
  EXPECT_EQ(seq[1]->target.subgoal, static_cast<int>(b));
  EXPECT_EQ(seq[2]->event, PlanEvent::kArrived);
  EXPECT_EQ(seq[2]->instructed, code("21")) << "what the experts did at b after their opening";
  EXPECT_EQ(seq[2]->target.subgoal, static_cast<int>(b));
}

// Rehearsal and the study reuse one Instructor over many placements, calling reset() between
// them: an episode after a reset is planned exactly as by a fresh Instructor, whatever the
// episode before it left behind (here one cut off 1.6 s after its start, after a correction,
// with visits, a stay and a measured reaction time of its own).
TEST(Instructor, AnEpisodeAfterAResetIsPlannedAsByAFreshInstructor) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const double dt = 1.0 / robot.sample_rate;
  // Follows the screen one sample late from q0 for n samples: the instructions given.
  const auto episode = [&](Instructor& ins, Eigen::Vector2d q, int n) {
    ins.reset(objects);
    std::vector<std::tuple<PrimitiveCode, PlanEvent, int, double, std::vector<double>>> log;
    Eigen::Vector2d v(0.0, 0.0);
    std::vector<double> sticks(ins.pattern().axes.size(), 0.0);
    for (int i = 0; i < n; ++i) {
      const Instruction& out = ins.step(i * dt, q.data(), v.data());
      log.emplace_back(out.instructed, out.event, out.target.subgoal, out.target.distance,
                       out.joystick);
      v.setZero();
      for (std::size_t k = 0; k < sticks.size(); ++k) {
        const StickAxis& ax = ins.pattern().axes[k];
        v[static_cast<Eigen::Index>(ax.joint)] +=
            ax.sign * sticks[k] * robot.joints[ax.joint].max_velocity;
      }
      sticks = out.joystick;
      q += v * dt;
    }
    return log;
  };
  Instructor reused(p, robot, "iso");
  const auto cut_off = episode(reused, Eigen::Vector2d(0.45, 0.5), 40);
  ASSERT_NE(std::get<0>(cut_off.back()), std::get<0>(cut_off.front()))
      << "the first episode ends after the plan changed its instruction";
  Instructor fresh(p, robot, "iso");
  const auto expected = episode(fresh, Eigen::Vector2d(0.0, 0.0), 600);
  const auto got = episode(reused, Eigen::Vector2d(0.0, 0.0), 600);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i], expected[i]) << "sample " << i << " differs from a fresh Instructor's";
  }
}

// An episode opens the way the experts opened theirs (SubgoalEdge::openings): here they began
// at a with the wiggle before the first swing, which the general rule at a never instructs
// first (by Pi, a leads to b: the swing). Later visits to a follow the general rule.
TEST(Instructor, AnEpisodeOpensTheWayTheExpertsOpenedTheirs) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = sweep_policy(robot);
  const std::size_t a = swing_to_b(p).from;
  const std::vector<TaskObject> objects = test::sweep_demo(robot, 1).objects;
  const FollowerRun plain = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 600, 1);
  EXPECT_EQ(plain.log.front().instructed, code("12"));

  edge_of(p, a, "21").openings = 2;
  edge_of(p, a, "23").openings = 2;
  edge_of(p, a, "12").openings = 1;
  const FollowerRun run = follow(p, robot, objects, Eigen::Vector2d(0.0, 0.0), 600, 1);
  EXPECT_EQ(run.log.front().instructed, code("21"));
  EXPECT_EQ(run.log.front().event, PlanEvent::kStart);
  EXPECT_TRUE(run.log.front().target.timed);
  EXPECT_NEAR(run.log.front().confidence, 0.4, 1e-9);  // 2 of the 5 openings
  EXPECT_GE(sweeps(run), 2);
  // Back at a after the first sweep, the plan is the general one again: as without openings.
  const auto back = [](const FollowerRun& r) {
    std::vector<PrimitiveCode> out;
    bool away = false;
    for (const Instruction& i : r.log) {
      if (i.instructed == code("32")) away = true;
      if (away && i.changed) out.push_back(i.instructed);
    }
    return out;
  };
  const std::vector<PrimitiveCode> later = back(run), later_plain = back(plain);
  ASSERT_GE(later.size(), 4u);
  EXPECT_TRUE(std::equal(later.begin(), later.begin() + 4, later_plain.begin()));
}

TEST(ObjectsInPolicyOrder, MatchesByNameInThePolicysOrder) {
  InstructionPolicy policy;
  policy.object_names = {"truck", "pile"};
  const std::vector<TaskObject> objects{{"pile", Eigen::Vector3d(1.0, 0.0, 0.0)},
                                        {"rock", Eigen::Vector3d(9.0, 0.0, 0.0)},
                                        {"truck", Eigen::Vector3d(2.0, 0.0, 0.0)},
                                        {"pile", Eigen::Vector3d(3.0, 0.0, 0.0)}};
  std::string missing = "unchanged";
  const auto ordered = objects_in_policy_order(policy, objects, &missing);
  ASSERT_TRUE(ordered.has_value());
  ASSERT_EQ(ordered->size(), 2u);  // "rock" is not the policy's; the first "pile" is taken
  EXPECT_EQ((*ordered)[0].name, "truck");
  EXPECT_EQ((*ordered)[0].position.x(), 2.0);
  EXPECT_EQ((*ordered)[1].name, "pile");
  EXPECT_EQ((*ordered)[1].position.x(), 1.0);
  EXPECT_EQ(missing, "unchanged");
}

TEST(ObjectsInPolicyOrder, NamesTheFirstMissingObject) {
  InstructionPolicy policy;
  policy.object_names = {"pile", "truck", "hopper"};
  const std::vector<TaskObject> objects{{"pile", Eigen::Vector3d::Zero()}};
  std::string missing;
  EXPECT_FALSE(objects_in_policy_order(policy, objects, &missing).has_value());
  EXPECT_EQ(missing, "truck");
  EXPECT_FALSE(objects_in_policy_order(policy, {}).has_value());  // no out-parameter needed
  policy.object_names.clear();
  const auto none = objects_in_policy_order(policy, objects);
  ASSERT_TRUE(none.has_value());
  EXPECT_TRUE(none->empty());
}

}  // namespace
}  // namespace coteach
