// The policy server's instruction on the wire (services/policy_server/instruction_wire.*): joints
// and sticks follow the operator's control pattern. No DDS traffic.
#include <gtest/gtest.h>

#include "coteach/sim/excavator_sim.hpp"
#include "instruction_wire.hpp"

namespace coteach {
namespace {

TEST(PolicyServerConvert, JointsAndSticksFollowThePattern) {
  const RobotModel robot = sim::default_excavator();
  Instruction in;
  in.instructed = primitive_from_string("2312", 4);
  in.current = primitive_from_string("2222", 4);
  in.ranked = {in.instructed};
  in.desired_velocity = Eigen::Vector4d(0.0, -0.3, 0.4, 0.0);
  in.joystick = {0.0, 0.5, 0.5, 0.0};
  in.confidence = 0.7;
  in.next_ranked = {primitive_from_string("2232", 4)};
  in.event = PlanEvent::kArrived;
  in.target.subgoal = 3;
  in.target.object = 1;
  in.target.pose = ObjectState(0.1, -0.02, 0.3, 0.5);
  in.target.offset = ObjectState(0.06, 0.0, -0.08, 0.2);
  in.target.distance = 0.1;
  in.target.pitch_error = 0.2;
  in.target.progress = 0.4;
  msg::Instruction out;
  policy_server::fill_instruction(in, robot, *robot.find_pattern("iso"), {"pile", "truck"}, out);
  EXPECT_EQ(out.instructed_primitive(), "2312");
  ASSERT_EQ(out.joints().size(), 4u);
  EXPECT_EQ(out.joints()[1].joint(), "boom");
  EXPECT_EQ(out.joints()[1].direction(), -1);
  EXPECT_DOUBLE_EQ(out.joints()[1].magnitude(), 0.3);
  EXPECT_EQ(out.joints()[2].direction(), 1);
  EXPECT_EQ(out.joints()[0].direction(), 0);
  ASSERT_EQ(out.sticks().size(), 4u);
  EXPECT_EQ(out.sticks()[1].stick(), "left");
  EXPECT_EQ(out.sticks()[1].axis(), "y");
  EXPECT_DOUBLE_EQ(out.sticks()[1].deflection(), 0.5);
  // The target: object by name from the policy's list, poses in that object's frame.
  EXPECT_EQ(out.target().subgoal(), 3);
  EXPECT_EQ(out.target().object(), "truck");
  EXPECT_EQ(out.target().pose().x(), 0.1);
  EXPECT_EQ(out.target().pose().pitch(), 0.5);
  EXPECT_EQ(out.target().offset().z(), -0.08);
  EXPECT_EQ(out.target().distance(), 0.1);
  EXPECT_EQ(out.target().pitch_error(), 0.2);
  EXPECT_EQ(out.target().progress(), 0.4);
  EXPECT_FALSE(out.target().timed());
  EXPECT_EQ(out.next_primitive(), "2232");
  EXPECT_EQ(out.plan_event(), "arrived");

  // No target yet, a timed instruction, nothing to follow: empty object and next primitive.
  in.target = InstructionTarget{};
  in.next_ranked.clear();
  in.event = PlanEvent::kStart;
  policy_server::fill_instruction(in, robot, *robot.find_pattern("iso"), {"pile", "truck"}, out);
  EXPECT_EQ(out.target().subgoal(), -1);
  EXPECT_EQ(out.target().object(), "");
  EXPECT_EQ(out.next_primitive(), "");
  EXPECT_EQ(out.plan_event(), "start");
  in.target.subgoal = 0;
  in.target.object = 5;  // not in the list: no name rather than a wrong one
  in.target.timed = true;
  in.target.time_remaining = 0.6;
  policy_server::fill_instruction(in, robot, *robot.find_pattern("iso"), {"pile", "truck"}, out);
  EXPECT_EQ(out.target().object(), "");
  EXPECT_TRUE(out.target().timed());
  EXPECT_EQ(out.target().time_remaining(), 0.6);
}

}  // namespace
}  // namespace coteach
