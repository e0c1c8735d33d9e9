// The inference rules of docs/algorithms.md section 4 pinned on a hand-made policy: nothing here
// is trained, every count is written below, so every probability the rules use is worked out by
// hand in the comments. Robot: the planar 2-joint robot of core_fixtures.hpp (joint 0 about z,
// joint 1 about -y, tool 0.3 m from the base at q = 0), 25 Hz.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core_fixtures.hpp"
#include "coteach/core/evaluation.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"

namespace coteach {
namespace {

PrimitiveCode code(const char* text) { return primitive_from_string(text, 2); }

// Both joints: positive N(0.5, 0.05^2), still N(0, 0.01^2), negative N(-0.5, 0.05^2) [rad/s], so
// +-0.5 rad/s is a motion and 0 is still.
SegmentationModel two_joint_classes() {
  SegmentationModel m;
  JointClassModel j;
  j.classes = {Gaussian1d{0.5, 0.0025, 0.3}, Gaussian1d{0.0, 1e-4, 0.4},
               Gaussian1d{-0.5, 0.0025, 0.3}};
  m.joints = {j, j};
  return m;
}

// A 2-joint policy on the one object "o" with the classes above, nothing learned yet.
InstructionPolicy empty_policy(const RobotModel& robot) {
  InstructionPolicy p;
  p.robot_name = robot.name;
  p.dof = 2;
  p.object_names = {"o"};
  p.segmentation = two_joint_classes();
  p.params.segmentation = p.segmentation.params;
  return p;
}

// A subgoal at the tool pose of joint positions q [rad], sd 1 cm in x, y, z, 0.055 rad in pitch.
Subgoal subgoal_at(const RobotModel& robot, const TaskObject& object, Eigen::Vector2d q) {
  Subgoal g;
  g.object = 0;
  g.mean = to_object_frame(robot.forward_kinematics(Eigen::VectorXd(q)), object.position);
  g.covariance = Eigen::Vector4d(1e-4, 1e-4, 1e-4, 3e-3).asDiagonal();
  g.members = 1;
  return g;
}

PrimitiveInfo primitive(const char* text, double v0, double v1) {
  PrimitiveInfo p;
  p.code = code(text);
  p.segments = 1;
  p.samples = 25;
  p.velocity_mean = Eigen::Vector2d(v0, v1);
  p.velocity_variance = Eigen::Vector2d(1e-4, 1e-4);
  return p;
}

SubgoalEdge edge(std::size_t from, const char* text, std::size_t to) {
  SubgoalEdge e;
  e.from = from;
  e.primitive = code(text);
  e.to = to;
  e.count = 1;
  e.duration_mean = 1.0;
  e.duration_max = 1.0;
  return e;
}

// Primitive indices (sorted by digit string) and subgoals of the hand policy.
enum : Eigen::Index { k11 = 0, k12 = 1, k21 = 2, k23 = 3, k32 = 4 };
enum : std::size_t { S0 = 0, T1 = 1, T2 = 2, T3 = 3, T4 = 4 };

const std::vector<TaskObject>& objects() {
  static const std::vector<TaskObject> o{{"o", Eigen::Vector3d(0.6, 0.0, 0.0)}};
  return o;
}

// Subgoal S0 at q = (0, 0); T1..T4 where one second of 12, 21, 32 and 23 (0.5 rad/s) from q = 0
// leads: q = (0.5, 0), (0, 0.5), (-0.5, 0), (0, -0.5). The experts' moves out of S0 are exactly
// those four (one edge each), out of T1 four moves back. Counts:
//   Pi row S0 (subgoal_counts): T1 5, T2 4, T3 3, T4 2;
//   pi(S0): after 32: 12 x8; after 23: 21 x5, 11 x3; after 11, 12, 21: nothing;
//   pi(T1): after 12: 21 x6, 23 x4, 32 x2, 11 x1.
InstructionPolicy hand_policy(const RobotModel& robot) {
  InstructionPolicy p = empty_policy(robot);
  p.primitives = {primitive("11", 0.5, 0.5), primitive("12", 0.5, 0.0), primitive("21", 0.0, 0.5),
                  primitive("23", 0.0, -0.5), primitive("32", -0.5, 0.0)};
  const TaskObject& o = objects()[0];
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.5, 0),
                                  Eigen::Vector2d(0, 0.5), Eigen::Vector2d(-0.5, 0),
                                  Eigen::Vector2d(0, -0.5)}) {
    p.subgoals.push_back(subgoal_at(robot, o, q));
  }
  p.subgoal_counts = Eigen::MatrixXd::Zero(5, 5);
  p.subgoal_counts.row(S0) << 0, 5, 4, 3, 2;
  p.subgoal_start_counts = Eigen::VectorXd::Zero(5);
  p.transition_counts.assign(5, Eigen::MatrixXd::Zero(5, 5));
  p.transition_counts[S0](k32, k12) = 8;
  p.transition_counts[S0](k23, k21) = 5;
  p.transition_counts[S0](k23, k11) = 3;
  p.transition_counts[T1](k12, k21) = 6;
  p.transition_counts[T1](k12, k23) = 4;
  p.transition_counts[T1](k12, k32) = 2;
  p.transition_counts[T1](k12, k11) = 1;
  p.global_counts = Eigen::MatrixXd::Zero(5, 5);
  p.edges = {edge(S0, "12", T1), edge(S0, "21", T2), edge(S0, "23", T4), edge(S0, "32", T3),
             edge(T1, "11", S0), edge(T1, "21", S0), edge(T1, "23", S0), edge(T1, "32", S0)};
  return p;
}

// Joint velocities [rad/s] of a primitive for the classifier: digit 1 -> +0.5, 3 -> -0.5.
Eigen::Vector2d velocity_of(const char* text) {
  Eigen::Vector2d v;
  for (int j = 0; j < 2; ++j) v[j] = text[j] == '1' ? 0.5 : text[j] == '3' ? -0.5 : 0.0;
  return v;
}

// Steps the Instructor at a fixed pose with the operator doing `primitive` for n samples.
struct Session {
  Instructor ins;
  Eigen::Vector2d q = Eigen::Vector2d::Zero();
  int sample = 0;
  Session(const InstructionPolicy& p, const RobotModel& r) : ins(p, r, "iso") {
    ins.reset(objects());
  }
  const Instruction& run(const char* primitive, int n) {
    const Eigen::Vector2d v = velocity_of(primitive);
    for (int i = 0; i < n; ++i) ins.step(0.04 * sample++, q.data(), v.data());
    return ins.last();
  }
};

// At q = 0 the plan starts at S0 with no previous primitive, so Pi decides (section 4.5):
// weights Pi(S0 -> T) * 1 / 1 = (5, 4, 3, 2) + 0.1 each over 14 + 4 * 0.1 = 14.4:
// 12 -> T1 0.354, 21 -> T2 0.285, 32 -> T3 0.215, 23 -> T4 0.146. Each reaches its target after
// 1 s, well past the reaction time, so all four are feasible. `ranked` holds the best three,
// `confidence` = 5.1 / 14.4 = 0.3542.
// What follows at T1 after 12 (`next_ranked`): pi(T1)[12] = (21 6, 23 4, 32 2, 11 1) + 0.1 over
// 13.4: the best three 21, 23, 32.
// The forecast: the operator holds still ("22", no primitive of the policy, no previous one),
// so pi(S0) has no row for it: the primitives experts started at S0, column sums 12 8, 21 5,
// 11 3, 23 0, 32 0: the best three 12, 21, 11.
TEST(InferenceRules, RankingsHoldTheBestThreeInOrder) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  const Instruction& out = s.run("22", 1);
  EXPECT_EQ(out.subgoal, static_cast<int>(S0));
  EXPECT_TRUE(out.in_region);
  EXPECT_EQ(out.event, PlanEvent::kStart);
  EXPECT_EQ(out.instructed, code("12"));
  EXPECT_EQ(out.target.subgoal, static_cast<int>(T1));
  EXPECT_FALSE(out.target.timed);
  EXPECT_EQ(out.ranked, (std::vector<PrimitiveCode>{code("12"), code("21"), code("32")}));
  EXPECT_NEAR(out.confidence, 5.1 / 14.4, 1e-12);
  EXPECT_EQ(out.next_ranked, (std::vector<PrimitiveCode>{code("21"), code("23"), code("32")}));
  EXPECT_EQ(out.forecast, (std::vector<PrimitiveCode>{code("12"), code("21"), code("11")}));
  EXPECT_EQ(predicted_next(out), out.ranked) << "the operator is not doing the instruction yet";
  // Far from T1 (0.148 m = 14.8 sd away, 1 s at 0.5 rad/s) the speed is theta's mean; sticks
  // follow with sign +1 and max velocity 1 rad/s.
  EXPECT_NEAR(out.desired_velocity[0], 0.5, 1e-12);
  EXPECT_EQ(out.desired_velocity[1], 0.0);
  EXPECT_NEAR(out.joystick[0], 0.5, 1e-12);
  EXPECT_EQ(out.joystick[1], 0.0);
  EXPECT_NEAR(out.target.distance, 2 * 0.3 * std::sin(0.25), 1e-9);  // chord of 0.5 rad at 0.3 m
  EXPECT_EQ(out.target.progress, 0.0);
}

// The erroneous-action rule (section 4.6) branch by branch, at S0 (q held at 0) while the
// instruction is 12. pi(S0) rows (smoothing 0.1 on the 4 off-diagonal entries):
//   after 32: 12 8.1 / 8.4 = 0.964, every other 0.1 / 8.4 = 0.0119;
//   after 23: 21 5.1 / 8.4 = 0.607, 11 3.1 / 8.4 = 0.369, 12 and 32 0.0119;
//   after 21: no data.
// A primitive is accepted after 2 samples (min_duration 0.08 s at 25 Hz).
TEST(InferenceRules, AnUnlikelySuccessorIsErroneousAndTheFlagHoldsUntilTheOperatorMatches) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  s.run("22", 1);
  EXPECT_FALSE(s.run("32", 2).erroneous) << "after a hold (no primitive of the policy): no data";
  // 32 -> 21: 0.0119 < 0.02.
  const Instruction& out = s.run("21", 2);
  ASSERT_EQ(out.current, code("21"));
  ASSERT_EQ(out.instructed, code("12"));
  EXPECT_TRUE(out.erroneous);
  EXPECT_FALSE(out.operator_matches);
  // It holds while the action lasts (0.4 s more; 21 is not adopted: 0.0119 < 0.02)...
  EXPECT_TRUE(s.run("21", 10).erroneous);
  EXPECT_EQ(s.ins.last().instructed, code("12"));
  // ...and clears once the operator does what the screen says.
  const Instruction& matched = s.run("12", 2);
  EXPECT_TRUE(matched.operator_matches);
  EXPECT_FALSE(matched.erroneous);
}

TEST(InferenceRules, TheErrorThresholdIsTheSmoothedProbability) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.params.error_probability = 0.01;  // below 0.0119: 32 -> 21 is now a possible expert move
  Session s(p, robot);
  s.run("22", 1);
  s.run("32", 2);
  EXPECT_FALSE(s.run("21", 2).erroneous);
}

// 23 -> 21: 0.607 >= 0.02, a move experts make here: not erroneous, though not the instruction.
TEST(InferenceRules, ALikelySuccessorIsNotErroneous) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  s.run("22", 1);
  s.run("23", 2);
  const Instruction& out = s.run("21", 2);
  ASSERT_EQ(out.current, code("21"));
  ASSERT_NE(out.instructed, code("21"));
  EXPECT_FALSE(out.erroneous);
}

// After 21 the experts' data at S0 has no transitions: no evidence, not erroneous, even with a
// threshold (0.3) above the uniform 1/4 a row without data smooths to.
TEST(InferenceRules, NoDataForThePreviousPrimitiveIsNoEvidence) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.params.error_probability = 0.3;
  Session s(p, robot);
  s.run("22", 1);
  s.run("21", 2);
  const Instruction& out = s.run("32", 2);
  ASSERT_EQ(out.current, code("32"));
  ASSERT_NE(out.instructed, code("32"));
  EXPECT_FALSE(out.erroneous);
}

// A primitive no expert executed ("33") is erroneous whatever came before; holding still
// ("22", not a primitive of this policy either) never is; doing the instruction never is, even
// when the data calls it unlikely (23 -> 12: 0.0119).
TEST(InferenceRules, UnknownPrimitivesAreErroneousHoldsAndTheInstructionNever) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  {
    Session s(p, robot);
    s.run("22", 1);
    s.run("21", 2);  // previous without data: only the "never executed" branch can flag
    EXPECT_TRUE(s.run("33", 2).erroneous);
  }
  {
    Session s(p, robot);
    s.run("22", 1);
    s.run("32", 2);
    const Instruction& out = s.run("22", 2);
    ASSERT_EQ(out.current, code("22"));
    EXPECT_FALSE(out.erroneous);
  }
  {
    Session s(p, robot);
    s.run("22", 1);
    s.run("23", 2);
    const Instruction& out = s.run("12", 2);
    ASSERT_EQ(out.current, code("12"));
    ASSERT_EQ(out.instructed, code("12"));
    EXPECT_FALSE(out.erroneous);
  }
  {
    // Before the first instruction nothing is judged: the first sample's action is not a
    // response to the screen.
    Session s(p, robot);
    EXPECT_FALSE(s.run("33", 1).erroneous);
    EXPECT_FALSE(s.run("33", 3).erroneous);
  }
}

// The action is judged against the instruction the operator was looking at, before this
// sample re-plans. Here pi(T1) also has a row after 23 (21 x8, so 23 -> 12 is 0.1 / 8.4 =
// 0.0119 there). The operator does 23, then 12 -- the instruction -- and is accepted doing it
// at q0 = 0.46 rad, 0.08 s short of T1 (inside T1's region, outside S0's), where the plan arrives
// and moves on to 32 in the same sample (arrival within the measured reaction time 0.176 s:
// 0.2 + 0.3 * (0.12 - 0.2)). Doing what the screen said is not erroneous, though it no longer
// matches the new instruction.
TEST(InferenceRules, AnActionIsJudgedAgainstTheInstructionOnTheScreen) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.transition_counts[T1](k23, k21) = 8;
  Session s(p, robot);
  s.run("22", 1);
  s.run("23", 2);
  ASSERT_EQ(s.run("12", 1).instructed, code("12"));  // t = 0.12 s: the response
  s.q = Eigen::Vector2d(0.46, 0.0);
  const Instruction& out = s.run("12", 1);
  ASSERT_EQ(out.current, code("12"));
  ASSERT_EQ(out.subgoal, static_cast<int>(T1));
  ASSERT_EQ(out.event, PlanEvent::kArrived);
  ASSERT_EQ(out.instructed, code("32"));
  EXPECT_FALSE(out.erroneous);
  EXPECT_FALSE(out.operator_matches);
}

// The flag clears when the operator matches the instruction, also when it is the instruction
// that comes to match the operator. A subgoal T5 at q = (0.5, 0.5) where the experts' 21 from
// T1 leads (the edge T1 -21-> T5 replaces T1 -21-> S0). The operator does 32 then 21 at S0:
// erroneous (0.0119). Still doing 21, the machine is at T1: the plan arrives and instructs
// pi(T1)[12]'s most likely feasible move, 21 (6.1 / 13.4), now the operator's own: cleared.
TEST(InferenceRules, TheFlagClearsWhenTheInstructionComesToMatchTheOperator) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.subgoals.push_back(subgoal_at(robot, objects()[0], Eigen::Vector2d(0.5, 0.5)));
  p.subgoal_counts.conservativeResize(6, 6);
  p.subgoal_counts.row(5).setZero();
  p.subgoal_counts.col(5).setZero();
  p.subgoal_start_counts = Eigen::VectorXd::Zero(6);
  p.transition_counts.push_back(Eigen::MatrixXd::Zero(5, 5));
  for (SubgoalEdge& e : p.edges) {
    if (e.from == T1 && e.primitive == code("21")) e.to = 5;
  }
  Session s(p, robot);
  s.run("22", 1);
  s.run("32", 2);
  ASSERT_TRUE(s.run("21", 2).erroneous);
  s.q = Eigen::Vector2d(0.5, 0.0);
  const Instruction& out = s.run("21", 1);
  ASSERT_EQ(out.event, PlanEvent::kArrived);
  ASSERT_EQ(out.instructed, code("21"));
  EXPECT_TRUE(out.operator_matches);
  EXPECT_FALSE(out.erroneous);
}

// A new primitive is accepted once it has lasted min_duration: 0.08 s = 2 samples at 25 Hz
// (section 4.1). One sample of 32 between holds changes nothing; two do.
TEST(InferenceRules, APrimitiveIsAcceptedAfterTwoSamples) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  s.run("22", 1);
  const Instruction& one = s.run("32", 1);
  EXPECT_EQ(one.raw, code("32"));
  EXPECT_EQ(one.current, code("22"));
  EXPECT_EQ(s.run("22", 1).current, code("22"));
  EXPECT_EQ(s.run("32", 1).current, code("22"));
  EXPECT_EQ(s.run("32", 1).current, code("32"));
}

// A primitive replaced less than reversal_window (0.5 s) ago is not instructed again (section
// 4.4). With an edge S0 -11-> S0 (a move within S0 that lasts 0.1 s), the operator's own 11 is
// adopted after 0.2 s (started-here share of 11 at S0: 3.1 / 16.5 = 0.19 >= 0.02), replacing
// 12. When that timed move is up, 0.1 s later, the plan starts again at S0: by Pi, 12 -> T1
// would be first (0.354), but it was replaced 0.1 s ago, so 21 -> T2 (0.285) is instructed.
TEST(InferenceRules, AReplacedInstructionIsNotGivenBackWithinTheReversalWindow) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  SubgoalEdge within = edge(S0, "11", S0);
  within.duration_mean = within.duration_max = 0.1;
  p.edges.insert(p.edges.begin(), within);
  Session s(p, robot);
  ASSERT_EQ(s.run("22", 1).instructed, code("12"));
  s.run("11", 2);  // accepted at t = 0.08 s
  const Instruction& adopted = s.run("11", 5);  // t = 0.28 s
  ASSERT_EQ(adopted.event, PlanEvent::kAdopted);
  ASSERT_EQ(adopted.instructed, code("11"));
  ASSERT_TRUE(adopted.target.timed);
  const Instruction& out = s.run("11", 3);  // t = 0.40 s: past 0.28 + 0.1
  EXPECT_EQ(out.event, PlanEvent::kTimeUp);
  EXPECT_EQ(out.instructed, code("21"));
  EXPECT_EQ(out.target.subgoal, static_cast<int>(T2));
}

// Arrival is anticipated along the operator's own motion, not theta's (section 4.4). The
// operator responds at 0.2 s (reaction stays 0.2 s) at twice theta's speed, 1 rad/s, from
// q0 = 0.34 rad: T1 is 0.16 s ahead at that speed (within 0.2 s: arrived), though 0.32 s ahead
// at theta's 0.5 rad/s (the instructed motion alone would not be done yet).
TEST(InferenceRules, ArrivalIsAnticipatedAlongTheOperatorsOwnMotion) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  ASSERT_EQ(s.run("22", 5).instructed, code("12"));  // t = 0 .. 0.16 s
  s.q = Eigen::Vector2d(0.34, 0.0);
  const Eigen::Vector2d fast(1.0, 0.0);
  const Instruction& out = s.ins.step(0.2, s.q.data(), fast.data());
  EXPECT_EQ(out.event, PlanEvent::kArrived);
  EXPECT_EQ(out.instructed, code("32"));
}

// `confidence` belongs to the instruction on the screen: each decision sets it (issue: it used
// to stay from the decision before when decide() returned early). At q = 0: 12 -> T1 with
// 5.1 / 14.4 (above). Arrived at T1, the only move that brings the tool 20 % closer to S0 is
// 32 (11, 21 and 23 do not): one candidate, so its share, the confidence, is 1.
TEST(InferenceRules, EachDecisionSetsTheConfidenceOfItsInstruction) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  const Instruction& first = s.run("22", 5);
  ASSERT_EQ(first.instructed, code("12"));
  EXPECT_NEAR(first.confidence, 5.1 / 14.4, 1e-12);
  s.q = Eigen::Vector2d(0.5, 0.0);
  const Instruction& out = s.run("12", 1);
  ASSERT_EQ(out.event, PlanEvent::kArrived);
  ASSERT_EQ(out.instructed, code("32"));
  EXPECT_EQ(out.ranked, (std::vector<PrimitiveCode>{code("32")}));
  EXPECT_EQ(out.confidence, 1.0);
}

// A timed move into a joint limit is re-planned at once (section 4.4, blocked). Joint 0 stops
// at 0.05 rad; the operator's own 11, a move within S0 lasting 1 s (edge S0 -11-> S0), is
// adopted at 0.28 s; at q0 = 0.04 rad one more sample of 0.5 rad/s would pass the limit
// (0.06 >= 0.05): blocked, long before the second is up.
TEST(InferenceRules, ATimedMoveIntoAJointLimitIsReplanned) {
  const RobotModel robot = test::planar_robot(2);
  RobotModel limited = robot;
  limited.joints[0].max_position = 0.05;
  InstructionPolicy p = hand_policy(robot);
  SubgoalEdge within = edge(S0, "11", S0);
  within.duration_mean = within.duration_max = 1.0;
  p.edges.insert(p.edges.begin(), within);
  Session s(p, limited);
  ASSERT_EQ(s.run("22", 1).instructed, code("21"));  // 12 cannot reach T1 past the limit
  s.run("11", 2);
  const Instruction& adopted = s.run("11", 5);  // t = 0.28 s
  ASSERT_EQ(adopted.event, PlanEvent::kAdopted);
  ASSERT_TRUE(adopted.target.timed);
  s.q = Eigen::Vector2d(0.04, 0.0);
  const Instruction& out = s.run("11", 1);
  EXPECT_EQ(out.event, PlanEvent::kBlocked);
  EXPECT_NE(out.instructed, code("11"));
}

// A timed move ends where the experts ended it (section 4.4, passed). The edge S0 -11-> S0 now
// has 5 segments whose arrivals agree: both joints at 0.1 +- 0.03 rad, so its joint stop is
// 0.1 + 2 * 0.03 = 0.16 rad. S0 is made wider (2 cm, 0.11 rad) so that the poses below stay
// inside its stay radius and `left` cannot end the move. The operator's 11 is adopted at 0.28 s;
// no reaction has been measured (the operator was doing 11 already), so the plan expects the
// 0.2 s prior and the joints a reaction time on are q + 0.1 rad. At q = 0.045 rad that is 0.145:
// past one standard deviation (0.13), short of the stop, and the move goes on. At q = 0.07 rad
// it is 0.17, past the stop: the move ends long before the experts' 1 s is up.
TEST(InferenceRules, ATimedMoveEndsWhereTheExpertsEndedIt) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.subgoals[S0].covariance = Eigen::Vector4d(4e-4, 4e-4, 4e-4, 1.2e-2).asDiagonal();
  SubgoalEdge within = edge(S0, "11", S0);
  within.count = 5;
  within.arrival_joints = Eigen::Vector2d(0.1, 0.1);
  within.arrival_joints_sd = Eigen::Vector2d(0.03, 0.03);
  p.edges.insert(p.edges.begin(), within);
  Session s(p, robot);
  s.run("22", 1);
  s.run("11", 2);
  const Instruction& adopted = s.run("11", 5);  // t = 0.28 s
  ASSERT_EQ(adopted.event, PlanEvent::kAdopted);
  ASSERT_TRUE(adopted.target.timed);
  s.q = Eigen::Vector2d(0.045, 0.045);
  const Instruction& short_of_it = s.run("11", 3);
  EXPECT_EQ(short_of_it.instructed, code("11"));
  EXPECT_EQ(short_of_it.event, PlanEvent::kAdopted);
  s.q = Eigen::Vector2d(0.07, 0.07);
  const Instruction& out = s.run("11", 1);  // t = 0.44 s
  EXPECT_STREQ(plan_event_name(out.event), "passed");
  EXPECT_NE(out.instructed, code("11"));
}

// Outputs (section 4.7): the desired velocity is theta's mean speed with the primitive's sign,
// never below the motion floor (min_motion_fraction 0.05 * max velocity); a stick is
// sign * v / max_velocity clipped to [-1, 1].
TEST(InferenceRules, SticksScaleBySignAndMaxVelocityAndClip) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  {
    // Joint 0 max 0.25 rad/s, axis sign -1: -1 * 0.5 / 0.25 = -2, clipped to -1.
    RobotModel slow = robot;
    slow.joints[0].max_velocity = 0.25;
    slow.control_patterns[0].axes[0].sign = -1.0;
    Session s(p, slow);
    const Instruction& out = s.run("22", 1);
    ASSERT_EQ(out.instructed, code("12"));
    EXPECT_NEAR(out.desired_velocity[0], 0.5, 1e-12);
    EXPECT_EQ(out.joystick[0], -1.0);
  }
  {
    // Joint 0 max 20 rad/s: the floor 0.05 * 20 = 1 rad/s exceeds theta's 0.5, so the desired
    // speed is 1 rad/s (T1 is then 0.5 s away, beyond the ramp of at most 0.3 s) and the stick
    // 1 / 20 = 0.05; axis sign -1 makes it -0.05.
    RobotModel fast = robot;
    fast.joints[0].max_velocity = 20.0;
    fast.control_patterns[0].axes[0].sign = -1.0;
    Session s(p, fast);
    const Instruction& out = s.run("22", 1);
    ASSERT_EQ(out.instructed, code("12"));
    EXPECT_NEAR(out.desired_velocity[0], 1.0, 1e-12);
    EXPECT_NEAR(out.joystick[0], -0.05, 1e-12);
  }
}

// Near the target the speed ramps down: scale = time to go / window, the window being the
// operator's reaction time as the plan has it, at most approach_time (0.3 s). Nothing measured
// yet: the 0.2 s prior. At q0 = 0.36 rad, 0.14 rad short of T1 (chord 0.6 sin 0.07 = 4.197 cm =
// D 4.197 sd; one sample of 12 later 0.6 sin 0.06 = 3.598 sd), the arrival radius
// sqrt(3.36) = 1.833 sd:
//   rate of D^2 = (3.598^2 - 4.197^2) / 0.04 = -116.68 /s, speed of D = 116.68 / (2 * 4.197) =
//   13.90 sd/s, time to go = (4.197 - 1.833) / 13.90 = 0.1700 s, scale 0.850, v = 0.425 rad/s.
TEST(InferenceRules, SpeedRampsDownByTheTimeToGo) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  ASSERT_EQ(s.run("22", 1).instructed, code("12"));
  s.q = Eigen::Vector2d(0.36, 0.0);
  const Instruction& out = s.run("22", 1);
  ASSERT_EQ(out.instructed, code("12"));
  EXPECT_NEAR(out.desired_velocity[0], 0.5 * 0.1700 / 0.2, 1e-3);
  EXPECT_NEAR(out.joystick[0], out.desired_velocity[0], 1e-12);
  // Progress: from D 14.83 sd at the start to 4.197, of the way to the arrival radius 1.833:
  // (14.83 - 4.197) / (14.83 - 1.833) = 0.818.
  EXPECT_NEAR(out.target.progress, 0.818, 2e-3);
}

// The ramp slows only the joints that stop there: a joint that the experts' most likely next
// move at the target keeps moving the same way (`next_ranked` front) keeps its speed. With
// pi(T1)[12] given 11 x10 (so 11 10.1, 21 6.1, 23 4.1, 32 2.1 over 22.4: 11 first), 11 moves
// joint 0 the same way as 12 (+): at the same q0 = 0.36 as above, where the ramp gives 0.425
// rad/s, joint 0 keeps theta's 0.5 rad/s (stick 0.5 / 1.0). When the next move is the reverse
// (32 first, by 32 x10), joint 0 is ramped as above.
TEST(InferenceRules, AJointTheNextMoveContinuesKeepsItsSpeed) {
  const RobotModel robot = test::planar_robot(2);
  for (const bool continues : {true, false}) {
    InstructionPolicy p = hand_policy(robot);
    p.transition_counts[T1](k12, continues ? k11 : k32) = 10;
    Session s(p, robot);
    ASSERT_EQ(s.run("22", 1).instructed, code("12"));
    s.q = Eigen::Vector2d(0.36, 0.0);
    const Instruction& out = s.run("22", 1);
    ASSERT_EQ(out.instructed, code("12"));
    ASSERT_FALSE(out.next_ranked.empty());
    EXPECT_EQ(out.next_ranked.front(), code(continues ? "11" : "32"));
    EXPECT_NEAR(out.desired_velocity[0], continues ? 0.5 : 0.5 * 0.1700 / 0.2, 1e-3) << continues;
    EXPECT_EQ(out.desired_velocity[1], 0.0);
    EXPECT_NEAR(out.joystick[0], out.desired_velocity[0], 1e-12);
  }
}

// The ramp's window is the operator's measured reaction time, at most approach_time (0.3 s).
// A prompt operator, who follows 12 at once (0.04 s: reaction 0.2 + 0.3 (0.04 - 0.2) = 0.152 s),
// is slowed only within 0.152 s of the arrival: at q0 = 0.36 (time to go 0.1700 s, as above) not
// at all; at q0 = 0.4 (D 0.6 sin 0.05 = 2.999 sd, a sample later 0.6 sin 0.04 = 2.399 sd: rate of
// D^2 -80.95 /s, speed of D 13.50 sd/s, time to go 0.0864 s) by 0.0864 / 0.152 = 0.568. A slow
// one, who holds still for 0.6 s before following (reaction 0.32 s), gets the 0.3 s cap: at
// q0 = 0.33 (D 0.6 sin 0.085 = 5.094 sd, a sample later 4.496 sd: rate of D^2 -143.4 /s, speed of
// D 14.08 sd/s, time to go 0.2316 s) by 0.2316 / 0.3 = 0.772 (over its own 0.32 s it would be
// 0.724). The slow operator holds still there, so the plan does not take the arrival as due.
TEST(InferenceRules, TheRampLastsTheOperatorsReactionTimeUpToApproachTime) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session prompt(p, robot);
  ASSERT_EQ(prompt.run("22", 1).instructed, code("12"));
  prompt.run("12", 1);  // t = 0.04 s: the response
  prompt.q = Eigen::Vector2d(0.36, 0.0);
  EXPECT_NEAR(prompt.run("22", 1).desired_velocity[0], 0.5, 1e-9);
  prompt.q = Eigen::Vector2d(0.4, 0.0);
  const Instruction& near = prompt.run("22", 1);
  ASSERT_EQ(near.instructed, code("12"));
  EXPECT_NEAR(near.desired_velocity[0], 0.5 * 0.0864 / 0.152, 2e-3);

  Session slow(p, robot);
  ASSERT_EQ(slow.run("22", 15).instructed, code("12"));  // t = 0 .. 0.56 s
  slow.run("12", 1);                                     // t = 0.6 s: the response
  slow.q = Eigen::Vector2d(0.33, 0.0);
  const Instruction& capped = slow.run("22", 1);
  ASSERT_EQ(capped.instructed, code("12"));
  EXPECT_NEAR(capped.desired_velocity[0], 0.5 * 0.2316 / 0.3, 2e-3);
}

// No reaction is measured for an instruction the operator is already executing (section 4.8).
// As in the arrival test below, the operator holds still for 0.6 s and then follows 12: reaction
// 0.32 s. Then it does 21 on its own; the experts make 21 from S0 (to T2), so after 0.2 s the
// plan adopts it. The operator was doing 21 already: had the next sample counted as a response
// (0.04 s), the reaction would be 0.32 + 0.3 (0.04 - 0.32) = 0.236 s. At q1 = 0.36 rad moving
// with 21, T2 is 0.28 s ahead: within the 0.32 s measured, so the plan arrives there and moves on;
// 0.236 s would be too short.
TEST(InferenceRules, AnInstructionTheOperatorAlreadyFollowsMeasuresNoReaction) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  ASSERT_EQ(s.run("22", 15).instructed, code("12"));
  s.run("12", 1);  // t = 0.6 s
  const Instruction& adopted = s.run("21", 8);
  ASSERT_EQ(adopted.event, PlanEvent::kAdopted);
  ASSERT_EQ(adopted.instructed, code("21"));
  ASSERT_EQ(adopted.target.subgoal, static_cast<int>(T2));
  s.run("21", 2);
  s.q = Eigen::Vector2d(0.0, 0.36);
  const Instruction& out = s.run("21", 1);
  EXPECT_EQ(out.event, PlanEvent::kArrived);
  EXPECT_NE(out.instructed, code("21"));
}

// A move must bring the machine at least 20 % closer to its target to be a candidate (section
// 4.5). With T4 moved to q = (0.45, -0.2), 23 from q = 0 only gets from m2 195 to 177 (9.5 %
// closer: joint 0's 0.45 rad stay): not feasible, so the feasible weights are 12, 21, 32 and the
// confidence 5.1 / (5.1 + 4.1 + 3.1) = 0.415 (with 23 it would be 5.1 / 14.4).
// A subgoal the experts pass through is passed, not returned to. The plan instructs 12 toward
// T1 (q = (0.5, 0)); the machine comes by with joint 1 at 0.1 rad, where 12 no longer gets
// closer: squared Mahalanobis distance (0.1 sin 0.1 / 1 cm)^2 + (0.1 / 0.055)^2 = 1.00 + 3.31 =
// 4.31 (the tool is 0.1 m beyond joint 1), over the arrival region's 3.36 and inside the stay
// radius's 13.28. Where the experts' most likely move after 12 at T1 is 11, which moves joint 0
// on the same way, T1 is arrived at and the plan goes on from it: 32, the only move from T1 that
// closes on S0. Where it is 21, which does not move joint 0, the plan corrects toward T1
// (no_progress, 23: 0.2 s to T1, longer than the reaction time) as before; and so it does,
// however the experts go on, with joint 1 at 0.2 rad (4.0 + 13.2 = 17.2, outside the stay
// radius).
TEST(InferenceRules, ASubgoalTheExpertsPassThroughIsPassed) {
  const RobotModel robot = test::planar_robot(2);
  for (const bool continues : {true, false}) {
    for (const double off : {0.1, 0.2}) {
      SCOPED_TRACE(std::to_string(continues) + " " + std::to_string(off));
      InstructionPolicy p = hand_policy(robot);
      p.transition_counts[T1](k12, continues ? k11 : k21) = 10;
      Session s(p, robot);
      ASSERT_EQ(s.run("22", 1).instructed, code("12"));
      ASSERT_EQ(s.ins.last().next_ranked.front(), code(continues ? "11" : "21"));
      s.q = Eigen::Vector2d(0.5, off);
      const Instruction& out = s.run("12", 1);
      if (continues && off < 0.15) {
        EXPECT_EQ(out.event, PlanEvent::kArrived);
        EXPECT_EQ(out.instructed, code("32"));
      } else {
        EXPECT_EQ(out.event, PlanEvent::kNoProgress);
        EXPECT_EQ(out.instructed, code("23"));
        EXPECT_EQ(out.target.subgoal, static_cast<int>(T1));
      }
    }
  }
}

// An instruction nobody follows is given up (guidance.restart_time, 3 s). At q = 0 the plan
// instructs 12 toward T1. The operator holds still instead: the instructed motion would still
// lead there (no no_progress), and holding still is no move of their own (no adoption, no
// rerouting), so before the rule the instruction stood for as long as the operator did. For
// 3 s (75 samples) it stands; at the next sample the plan starts over (event restarted) as an
// episode starts, from the subgoal of highest posterior, S0, without the instruction it gave
// up: Pi's next best, 21 toward T2. 3 s later that one is given up, and 12 toward T1 may be
// given again (only the last one given up is refused, until the plan reaches a subgoal). An
// operator who, doing something else, still brings the machine closer (a tenth in squared
// distance, here q0 0.1 rad further every 2 s) keeps the instruction; and so does one who
// follows it without getting closer, which no_progress and blocked deal with.
TEST(InferenceRules, AnInstructionNobodyFollowsIsGivenUp) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  {
    Session s(p, robot);
    ASSERT_EQ(s.run("22", 1).instructed, code("12"));  // t = 0
    EXPECT_EQ(s.run("22", 75).event, PlanEvent::kStart);  // t = 3.0 s: still the first plan
    const Instruction& out = s.run("22", 1);              // t = 3.04 s
    EXPECT_EQ(out.event, PlanEvent::kRestarted);
    EXPECT_STREQ(plan_event_name(out.event), "restarted");
    EXPECT_EQ(out.instructed, code("21"));
    EXPECT_EQ(out.target.subgoal, static_cast<int>(T2));
    const Instruction& again = s.run("22", 76);  // and again 3 s later
    EXPECT_EQ(again.event, PlanEvent::kRestarted);
    EXPECT_EQ(again.instructed, code("12"));
    EXPECT_EQ(again.target.subgoal, static_cast<int>(T1));
  }
  {
    Session s(p, robot);
    ASSERT_EQ(s.run("22", 1).instructed, code("12"));
    for (int i = 1; i <= 3; ++i) {
      EXPECT_EQ(s.run("22", 50).event, PlanEvent::kStart) << i;  // 2 s
      s.q[0] = 0.1 * i;
    }
  }
  {
    Session s(p, robot);
    ASSERT_EQ(s.run("22", 1).instructed, code("12"));
    EXPECT_EQ(s.run("12", 100).event, PlanEvent::kStart);  // 4 s doing it, going nowhere
  }
  {
    InstructionPolicy never = hand_policy(robot);
    never.params.guidance.restart_time = 0.0;
    Session s(never, robot);
    ASSERT_EQ(s.run("22", 1).instructed, code("12"));
    EXPECT_EQ(s.run("22", 200).event, PlanEvent::kStart);
  }
}

TEST(InferenceRules, AMoveThatGainsLessThanAFifthIsNoCandidate) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.subgoals[T4] = subgoal_at(robot, objects()[0], Eigen::Vector2d(0.45, -0.2));
  Session s(p, robot);
  const Instruction& out = s.run("22", 1);
  EXPECT_EQ(out.ranked, (std::vector<PrimitiveCode>{code("12"), code("21"), code("32")}));
  EXPECT_NEAR(out.confidence, 5.1 / 12.3, 1e-12);
}

// Candidates share a target's weight by the experts' counts (section 4.5): with an extra edge
// S0 -(11 x3)-> T1 beside S0 -(12 x1)-> T1, Pi(S0 -> T1) = 0.354 splits 3 : 1, so
//   21 0.285, 11 0.266, 32 0.215, 23 0.146, 12 0.089 (they still sum to 1):
// the best three are 21, 11, 32 and 21 is instructed with confidence 4.1 / 14.4 = 0.285.
// (11 from q = 0 passes within m2 ~ 60 of T1, less than 0.8 of 220: a feasible move.)
TEST(InferenceRules, ATargetsWeightIsSharedByTheExpertsCounts) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  SubgoalEdge e = edge(S0, "11", T1);
  e.count = 3;
  p.edges.insert(p.edges.begin(), e);  // (S0, "11") sorts first
  Session s(p, robot);
  const Instruction& out = s.run("22", 1);
  EXPECT_EQ(out.ranked, (std::vector<PrimitiveCode>{code("21"), code("11"), code("32")}));
  EXPECT_EQ(out.target.subgoal, static_cast<int>(T2));
  EXPECT_NEAR(out.confidence, 4.1 / 14.4, 1e-12);
}

// The forecast after a pause (section 4.9): holding still, the operator's previous primitive
// decides when the data has a row for it. After 32 then still, pi(S0)[32] ranks 12 (0.964),
// then 11, 21, 23 tied at 0.0119 (primitive order): 12, 11, 21. (Without the fallback the
// still "22", which has no row, would give the started-here order 12, 21, 11.)
TEST(InferenceRules, AfterAPauseTheForecastFollowsThePrimitiveBeforeIt) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  s.run("22", 1);
  EXPECT_EQ(s.run("32", 2).forecast,
            (std::vector<PrimitiveCode>{code("12"), code("11"), code("21")}));  // pi(S0)[32]
  const Instruction& out = s.run("22", 2);
  ASSERT_EQ(out.current, code("22"));
  EXPECT_EQ(out.forecast, (std::vector<PrimitiveCode>{code("12"), code("11"), code("21")}));
}

// Arrival is announced the operator's reaction time early, and that time is measured (section
// 4.8). The operator holds still for 0.6 s after the first instruction (12), then follows it:
// reaction = 0.2 + 0.3 * (0.6 - 0.2) = 0.32 s. Then at q0 = 0.36 rad moving with 12, T1
// (0.5 rad) is 0.28 s ahead: within 0.32 s, so the plan arrives and moves on (to 32, back
// towards S0: the only move from T1 that gets 20 % closer to it). With the 0.2 s prior 0.28 s
// would be too early.
TEST(InferenceRules, ArrivalComesTheMeasuredReactionTimeEarly) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = hand_policy(robot);
  Session s(p, robot);
  ASSERT_EQ(s.run("22", 15).instructed, code("12"));  // t = 0 .. 0.56 s
  ASSERT_EQ(s.run("12", 1).event, PlanEvent::kStart);  // t = 0.6 s: the response
  s.q = Eigen::Vector2d(0.36, 0.0);
  const Instruction& out = s.run("12", 1);
  EXPECT_EQ(out.event, PlanEvent::kArrived);
  EXPECT_TRUE(out.changed);
  EXPECT_EQ(out.instructed, code("32"));
  EXPECT_EQ(out.target.subgoal, static_cast<int>(S0));
}

// Subgoal regions with hysteresis (section 4.2). Two subgoals at q0 = 0 and q0 = 0.1 rad, equal
// covariances (sd 1 cm): with the tool at radius r = 0.3 m and joint 0 at theta,
//   m2(S0) - m2(S1) = (4 r^2 / sd^2) sin(0.05) sin(theta - 0.05) = 179.9 sin(theta - 0.05),
// and the log-likelihoods differ by half of it. The active region switches only when the other
// beats it by log 4, i.e. m2 differs by 2 log 4 = 2.773: at theta > 0.0654 going up, < 0.0346
// going down (the midpoint 0.05 would switch without hysteresis).
//   theta 0.060: 1.80 < 2.773 -> stays S0;   0.070: 3.60 -> S1;
//   theta 0.040: -1.80 -> stays S1;          0.030: -3.60 -> S0.
InstructionPolicy two_subgoals(const RobotModel& robot, double gate) {
  InstructionPolicy p = empty_policy(robot);
  p.params.gate_mahalanobis2 = gate;
  p.primitives = {primitive("12", 0.5, 0.0), primitive("32", -0.5, 0.0)};
  const TaskObject& o = objects()[0];
  p.subgoals = {subgoal_at(robot, o, Eigen::Vector2d(0, 0)),
                subgoal_at(robot, o, Eigen::Vector2d(0.1, 0))};
  p.subgoal_counts = Eigen::MatrixXd::Zero(2, 2);
  p.subgoal_start_counts = Eigen::VectorXd::Zero(2);
  p.transition_counts.assign(2, Eigen::MatrixXd::Zero(2, 2));
  p.global_counts = Eigen::MatrixXd::Zero(2, 2);
  return p;
}

TEST(InferenceRules, TheActiveSubgoalSwitchesOnlyByAFactorOfFour) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = two_subgoals(robot, 100.0);
  Session s(p, robot);
  auto at = [&](double theta) {
    s.q = Eigen::Vector2d(theta, 0.0);
    return s.run("22", 1).subgoal;
  };
  EXPECT_EQ(at(0.0), 0);
  EXPECT_EQ(at(0.060), 0) << "past the midpoint but within the factor 4";
  EXPECT_EQ(at(0.070), 1);
  EXPECT_EQ(at(0.040), 1) << "back past the midpoint but within the factor 4";
  EXPECT_EQ(at(0.030), 0);
  EXPECT_TRUE(s.ins.last().in_region);
}

// Hysteresis holds only while the pose is inside the active region: with the gate at 3.5, at
// theta = 0.063 the pose has left S0's region (m2 = (0.6 sin 0.0315)^2 / 1e-4 = 3.571 > 3.5)
// and S1's (m2 = (0.6 sin 0.0185)^2 / 1e-4 = 1.232) wins at once, though by less than the
// factor 4 (179.9 sin 0.013 = 2.339 < 2.773; with gate 100 it stays S0). Outside every region
// the most likely subgoal is reported, not in a region.
TEST(InferenceRules, LeavingTheActiveRegionSwitchesWithoutHysteresis) {
  const RobotModel robot = test::planar_robot(2);
  for (const double gate : {3.5, 100.0}) {
    const InstructionPolicy p = two_subgoals(robot, gate);
    Session s(p, robot);
    s.run("22", 1);
    s.q = Eigen::Vector2d(0.063, 0.0);
    EXPECT_EQ(s.run("22", 1).subgoal, gate < 4 ? 1 : 0) << "gate " << gate;
    EXPECT_TRUE(s.ins.last().in_region);
  }
  const InstructionPolicy p = two_subgoals(robot, 3.5);
  Session s(p, robot);
  s.q = Eigen::Vector2d(0.5, 0.0);  // 0.4 rad beyond S1: (0.6 sin 0.2)^2 / 1e-4 = 142 to S1
  const Instruction& far = s.run("22", 1);
  EXPECT_FALSE(far.in_region);
  EXPECT_EQ(far.subgoal, 1);
}

// Next-primitive accuracy counts a hit at rank 1, 2 or 3 for top-3, and only rank 1 for top-1.
// The baseline ranks by the global transitions: after 12, 21 x6, 23 x4, 32 x2, 11 x1, so its
// best three are 21, 23, 32. A held-out demo doing 12 for 1 s, then 32 for 1 s, has one boundary
// (12 -> 32) whose truth is the baseline's third: top-1 0 of 1, top-3 1 of 1.
TEST(EvaluationRules, TopThreeCountsTheThirdRankAndTopOneOnlyTheFirst) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = hand_policy(robot);
  p.global_counts(k12, k21) = 6;
  p.global_counts(k12, k23) = 4;
  p.global_counts(k12, k32) = 2;
  p.global_counts(k12, k11) = 1;
  Eigen::MatrixXd v(50, 2);
  for (Eigen::Index i = 0; i < 50; ++i) v.row(i) = i < 25 ? Eigen::RowVector2d(0.5, 0.0)
                                                          : Eigen::RowVector2d(-0.5, 0.0);
  const std::vector<Demonstration> held{test::demo_from_velocity(robot, v, objects())};
  const EvaluationResult r = evaluate_next_primitive(p, robot, held);
  ASSERT_EQ(r.baseline.boundaries, 1u);
  EXPECT_EQ(r.baseline.top1, 0u);
  EXPECT_EQ(r.baseline.top3, 1u) << "32 is the baseline's third choice after 12";
  EXPECT_EQ(r.policy.boundaries, 1u);
  EXPECT_EQ(r.plan.boundaries, 1u);
  // Where the third is no longer in the ranking, top-3 misses too.
  p.global_counts(k12, k11) = 3;  // 21, 23, 11 now; 32 fourth
  const EvaluationResult fourth = evaluate_next_primitive(p, robot, held);
  EXPECT_EQ(fourth.baseline.top3, 0u);
}

// The first plan of an episode starts from the posterior over subgoals with the experts' first
// subgoals as the prior (section 4.1). S0 at q = 0, S1 at q = (0.4, 0), each with edges that
// lead to the other (S0: 12 -> S1, S1: 32 -> S0). From q0 = 0.195 rad the tool is 0.0585 m from
// S0 and 0.0615 m from S1 (sd 1 cm): squared distances 34.2 and 37.8, so S0 is more likely by
// half the difference, 1.8 in log. With no start counts the plan starts at S0 (instructs 12);
// with 50 demos starting at S1 the prior's log(51 / 1) = 3.9 outweighs it (instructs 32).
TEST(InferenceRules, AnEpisodeStartsWhereTheExpertsStarted) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = two_subgoals(robot, 100.0);
  p.subgoals[1] = subgoal_at(robot, objects()[0], Eigen::Vector2d(0.4, 0));
  p.edges = {edge(0, "12", 1), edge(1, "32", 0)};
  for (const double starts_at_s1 : {0.0, 50.0}) {
    p.subgoal_start_counts = Eigen::Vector2d(0.0, starts_at_s1);
    Session s(p, robot);
    s.q = Eigen::Vector2d(0.195, 0.0);
    const Instruction& first = s.run("22", 1);
    EXPECT_EQ(first.event, PlanEvent::kStart);
    EXPECT_EQ(first.instructed, code(starts_at_s1 > 0 ? "32" : "12")) << starts_at_s1;
  }
}

// A loop the experts leave is left (section 4.6): A at q = 0, B at (0.5, 0), C at (0, 0.5).
// Pi and pi(X) favour A -> B -> A (10 : 1 over A -> C), so following the most likely move
// goes round A, B, A, B ... for ever. A subgoal reached twice in one visit to its object is
// not led to again: after B's second arrival the plan goes on to C. The follower here moves
// with the instructed primitive, one sample late.
TEST(InferenceRules, ALoopTheExpertsLeaveIsLeft) {
  const RobotModel robot = test::planar_robot(2);
  InstructionPolicy p = empty_policy(robot);
  p.primitives = {primitive("12", 0.5, 0.0), primitive("21", 0.0, 0.5), primitive("32", -0.5, 0.0)};
  enum : Eigen::Index { i12 = 0, i21 = 1, i32 = 2 };
  enum : std::size_t { A = 0, B = 1, C = 2 };
  for (const Eigen::Vector2d& q : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.5, 0),
                                  Eigen::Vector2d(0, 0.5)}) {
    p.subgoals.push_back(subgoal_at(robot, objects()[0], q));
  }
  p.subgoal_counts = Eigen::MatrixXd::Zero(3, 3);
  p.subgoal_counts(A, B) = 10;
  p.subgoal_counts(A, C) = 1;
  p.subgoal_counts(B, A) = 10;
  p.subgoal_start_counts = Eigen::Vector3d(1, 0, 0);
  p.transition_counts.assign(3, Eigen::MatrixXd::Zero(3, 3));
  p.transition_counts[A](i32, i12) = 10;
  p.transition_counts[A](i32, i21) = 1;
  p.transition_counts[B](i12, i32) = 10;
  p.global_counts = Eigen::MatrixXd::Zero(3, 3);
  p.edges = {edge(A, "12", B), edge(A, "21", C), edge(B, "32", A)};
  Instructor ins(p, robot, "iso");
  ins.reset(objects());
  Eigen::Vector2d q = Eigen::Vector2d::Zero();
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  int arrivals_at_b = 0;
  int previous_target = -1;
  bool went_to_c = false;
  for (int n = 0; n < 250 && !went_to_c; ++n) {  // 10 s
    const Instruction& in = ins.step(0.04 * n, q.data(), v.data());
    if (in.target.subgoal != previous_target && previous_target == static_cast<int>(B)) {
      ++arrivals_at_b;
    }
    previous_target = in.target.subgoal;
    went_to_c = in.target.subgoal == static_cast<int>(C);
    q += 0.04 * v;
    v = velocity_of(primitive_to_string(in.instructed, 2).c_str());
  }
  EXPECT_TRUE(went_to_c) << "still going round A-B after 10 s";
  EXPECT_EQ(arrivals_at_b, 2);
}

// How much (section 4.7): a move's joint speeds are aimed at its target within the experts'
// spread. One primitive 11, theta N((0.5, 0.5), 0.3^2 each) [rad/s]; from S0 at q = 0 the
// experts' edge 11 leads to T at q = (0.5, 0.2): at theta's mean the tool passes it on the
// diagonal q0 = q1, about 0.2 rad of joint motion (several cm, many sd) off, and never arrives;
// at (0.5, 0.2) rad/s, inside the spread, it would go through T after 1 s.
InstructionPolicy aimed_policy(const RobotModel& robot) {
  InstructionPolicy p = empty_policy(robot);
  PrimitiveInfo both = primitive("11", 0.5, 0.5);
  both.velocity_variance = Eigen::Vector2d(0.09, 0.09);
  p.primitives = {both};
  const TaskObject& o = objects()[0];
  p.subgoals = {subgoal_at(robot, o, Eigen::Vector2d(0, 0)),
                subgoal_at(robot, o, Eigen::Vector2d(0.5, 0.2))};
  p.subgoal_counts = Eigen::MatrixXd::Zero(2, 2);
  p.subgoal_counts(0, 1) = 1;
  p.subgoal_start_counts = Eigen::VectorXd::Zero(2);
  p.transition_counts.assign(2, Eigen::MatrixXd::Zero(1, 1));
  p.global_counts = Eigen::MatrixXd::Zero(1, 1);
  p.edges = {edge(0, "11", 1)};
  return p;
}

// Closest squared Mahalanobis distance to subgoal k of the motion q = v t, 0 <= t <= 3 s.
double closest_m2(const RobotModel& robot, const Subgoal& g, const Eigen::Vector2d& v) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 300; ++i) {
    const Eigen::VectorXd q = Eigen::Vector2d(v * (0.01 * i));
    const ObjectState d =
        to_object_frame(robot.forward_kinematics(q), objects()[0].position) - g.mean;
    best = std::min(best, d.dot(g.covariance.inverse() * d));
  }
  return best;
}

TEST(InferenceRules, AMovesSpeedsAreAimedAtItsTargetWithinTheExpertsSpread) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = aimed_policy(robot);
  const double arrive = p.params.guidance.arrive_mahalanobis2;
  ASSERT_GT(closest_m2(robot, p.subgoals[1], Eigen::Vector2d(0.5, 0.5)), 5.0 * arrive)
      << "theta's mean would reach T: nothing to aim";
  Instructor ins(p, robot, "iso");
  ins.reset(objects());
  Eigen::Vector2d q = Eigen::Vector2d::Zero(), v = Eigen::Vector2d::Zero();
  const Instruction first = ins.step(0.0, q.data(), v.data());
  ASSERT_EQ(first.instructed, code("11"));
  ASSERT_EQ(first.target.subgoal, 1);
  const Eigen::Vector2d aimed = first.desired_velocity;
  for (int j = 0; j < 2; ++j) {
    EXPECT_GE(aimed[j], 0.2 - 1e-9) << "joint " << j << " below the experts' spread";
    EXPECT_LE(aimed[j], 0.8 + 1e-9) << "joint " << j << " above the experts' spread";
    EXPECT_NEAR(first.joystick[j], aimed[j], 1e-12);  // max velocity 1 rad/s, sign +1
  }
  EXPECT_LE(closest_m2(robot, p.subgoals[1], aimed), arrive) << aimed.transpose();
  // An operator who sets the sticks as shown, a sample late, is told of the arrival at T.
  bool arrived = false;
  for (int i = 1; i <= 60 && !arrived; ++i) {
    v = ins.last().desired_velocity;
    q += 0.04 * v;
    const Instruction& out = ins.step(0.04 * i, q.data(), v.data());
    arrived = out.event == PlanEvent::kArrived;
    if (!arrived) {  // a re-plan on the way aims again from where the machine is, at T
      ASSERT_EQ(out.instructed, code("11")) << "t = " << 0.04 * i;
      ASSERT_EQ(out.target.subgoal, 1) << "t = " << 0.04 * i;
    }
  }
  ASSERT_TRUE(arrived) << "the follower never arrived at T";
  // Announced a reaction time (the 0.2 s prior) early: moving on at the sticks it came with,
  // the tool enters T within it.
  double nearest = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 6; ++i) {
    const Eigen::VectorXd at = Eigen::Vector2d(q + 0.04 * i * v);
    const ObjectState d =
        to_object_frame(robot.forward_kinematics(at), objects()[0].position) - p.subgoals[1].mean;
    nearest = std::min(nearest, d.dot(p.subgoals[1].covariance.inverse() * d));
  }
  EXPECT_LE(nearest, arrive);
}

// Another route (section 4.4, rerouted): the plan follows the operator who got somewhere else
// on their own. The hand policy plus a subgoal T5 at q = (0.5, 0.5) from which the experts go
// on with 32 to T2 (edge T5 -32-> T2, pi(T5) after 11: 32 x5). At q = 0 the plan starts with
// 12 -> T1. The operator does 11 instead, which no expert does from S0 (no edge: not adopted),
// and is at T5 (the pose jumps there): after one sample the instructed 12 no longer approaches
// T1 and a correction toward T1 follows (23, a_CL). Once the operator's 11, begun under that
// instruction, has lasted adopt_time (0.2 s), the plan goes on from T5 with 11 as the previous
// primitive: 32 -> T2. The same 11 done at S0, where the plan comes from, changes nothing.
InstructionPolicy policy_with_t5(const RobotModel& robot) {
  InstructionPolicy p = hand_policy(robot);
  p.subgoals.push_back(subgoal_at(robot, objects()[0], Eigen::Vector2d(0.5, 0.5)));
  p.subgoal_counts.conservativeResize(6, 6);
  p.subgoal_counts.row(5).setZero();
  p.subgoal_counts.col(5).setZero();
  p.subgoal_counts(5, T2) = 5;
  p.subgoal_start_counts = Eigen::VectorXd::Zero(6);
  p.transition_counts.push_back(Eigen::MatrixXd::Zero(5, 5));
  p.transition_counts[5](k11, k32) = 5;
  p.edges.push_back(edge(5, "32", T2));
  return p;
}

TEST(InferenceRules, AnOperatorWhoTookAnotherRouteIsGuidedOnFromWhereTheMachineIs) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = policy_with_t5(robot);
  Session s(p, robot);
  ASSERT_EQ(s.run("22", 1).instructed, code("12"));
  s.q = Eigen::Vector2d(0.5, 0.5);
  const Instruction& corrected = s.run("11", 1);
  ASSERT_EQ(corrected.event, PlanEvent::kNoProgress);
  ASSERT_EQ(corrected.instructed, code("23"));
  ASSERT_EQ(corrected.target.subgoal, static_cast<int>(T1));
  ASSERT_EQ(corrected.subgoal, 5);
  ASSERT_TRUE(corrected.in_region);
  // 11 is accepted at the second sample (0.12 s) and has lasted 0.2 s five samples later.
  const Instruction& before = s.run("11", 5);
  EXPECT_EQ(before.target.subgoal, static_cast<int>(T1)) << "rerouted before adopt_time";
  const Instruction& out = s.run("11", 1);
  EXPECT_EQ(out.event, PlanEvent::kRerouted);
  EXPECT_STREQ(plan_event_name(out.event), "rerouted");
  EXPECT_EQ(out.instructed, code("32"));
  EXPECT_EQ(out.target.subgoal, static_cast<int>(T2));

  Session here(p, robot);
  here.run("22", 1);
  const Instruction& at_origin = here.run("11", 25);  // 1 s of 11 at S0
  EXPECT_EQ(at_origin.instructed, code("12"));
  EXPECT_EQ(at_origin.event, PlanEvent::kStart);
}

// A late operator still finishing the instruction that was replaced has not taken another
// route. At T1 (the pose jumps there while the operator holds still) the plan arrives and
// instructs 32 back to S0, replacing 12. The operator, late, now does 12 and the pose is at T5:
// 12 is the replaced instruction, so the plan stays on 32; an own move (11) there is rerouted.
TEST(InferenceRules, ALateOperatorFinishingTheReplacedInstructionIsNotRerouted) {
  const RobotModel robot = test::planar_robot(2);
  const InstructionPolicy p = policy_with_t5(robot);
  for (const char* own : {"12", "11"}) {
    Session s(p, robot);
    ASSERT_EQ(s.run("22", 1).instructed, code("12"));
    s.q = Eigen::Vector2d(0.5, 0.0);
    const Instruction& arrived = s.run("22", 1);
    ASSERT_EQ(arrived.event, PlanEvent::kArrived);
    ASSERT_EQ(arrived.instructed, code("32"));
    s.q = Eigen::Vector2d(0.5, 0.5);
    const Instruction& out = s.run(own, 8);  // accepted at the 2nd sample, 0.2 s at the 7th
    if (std::string(own) == "12") {
      EXPECT_EQ(out.instructed, code("32")) << "the late 12 was taken for a route of its own";
      EXPECT_NE(out.event, PlanEvent::kRerouted);
    } else {
      EXPECT_EQ(out.event, PlanEvent::kRerouted);
    }
  }
}

}  // namespace
}  // namespace coteach
