// Generic joint-space expert on robots other than the excavator.
#include <gtest/gtest.h>

#include <set>

#include "coteach/core/dpmirl.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "sim_fixtures.hpp"

namespace coteach::sim {
namespace {

// Joints moving (|v| above the label threshold) in a phase occurrence once the previous phase
// has certainly finished (0.2 s after the start).
std::set<std::size_t> moving_joints(const RobotModel& robot, const SimulatedDemo& sd,
                                    std::size_t k) {
  const PhaseStart& ps = sd.phase_starts[k];
  const std::size_t end =
      k + 1 < sd.phase_starts.size() ? sd.phase_starts[k + 1].sample : sd.demo.size();
  std::set<std::size_t> out;
  for (std::size_t i = ps.sample + 5; i < end; ++i) {
    for (std::size_t j = 0; j < robot.dof(); ++j) {
      if (primitive_motion(sd.true_primitive[i], j) != Motion::kStationary) out.insert(j);
    }
  }
  return out;
}

void check_robot(const RobotModel& robot, std::uint64_t seed) {
  GenericOptions o;
  o.demos = 4;
  o.cycles = 3;
  o.seed = seed;
  const SimulatedDataset ds = simulate_generic(robot, o);
  EXPECT_EQ(ds.phase_names, (std::vector<std::string>{"leave_a", "to_b", "leave_b", "to_a"}));
  EXPECT_EQ(ds.object_names, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(ds.demos.size(), 4u);
  test::expect_dataset_invariants(robot, ds, 3, o.position_noise);

  std::set<std::size_t> all_moving;
  for (const SimulatedDemo& sd : ds.demos) {
    // Phases 0 and 2 move the same 1-2 joints (A), phases 1 and 3 the other set (B).
    std::vector<std::set<std::size_t>> per_phase(4);
    for (std::size_t k = 0; k < sd.phase_starts.size(); ++k) {
      const auto moving = moving_joints(robot, sd, k);
      EXPECT_GE(moving.size(), 1u);
      EXPECT_LE(moving.size(), 2u);
      per_phase[k % 4].insert(moving.begin(), moving.end());
    }
    EXPECT_EQ(per_phase[0], per_phase[2]);
    EXPECT_EQ(per_phase[1], per_phase[3]);
    for (std::size_t j : per_phase[0]) EXPECT_EQ(per_phase[1].count(j), 0u);
    all_moving.insert(per_phase[0].begin(), per_phase[0].end());
    all_moving.insert(per_phase[1].begin(), per_phase[1].end());

    // Objects sit just below the tool at the waypoints where leave_a and leave_b start.
    for (const PhaseStart& ps : sd.phase_starts) {
      if (ps.phase != 0 && ps.phase != 2) continue;
      const Eigen::Vector3d object = sd.demo.objects[ps.phase == 0 ? 0 : 1].position;
      const Pose pose = sd.true_pose.row(static_cast<Eigen::Index>(ps.sample)).transpose();
      EXPECT_LT((pose.head<3>() - object).norm(), 0.1);
    }
  }
  EXPECT_GE(all_moving.size(), 2u);
  EXPECT_LE(all_moving.size(), 4u);

  const auto gt = ground_truth_subgoals(ds);
  ASSERT_EQ(gt.size(), 4u);
  for (const auto& g : gt) EXPECT_EQ(g.count, 4u * 3u);
  EXPECT_EQ(gt[0].object, "a");
  EXPECT_EQ(gt[2].object, "b");

  // Deterministic, and demo i independent of the number of demos.
  o.demos = 2;
  const SimulatedDataset again = simulate_generic(robot, o);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(again.demos[i].demo.position, ds.demos[i].demo.position);
    EXPECT_EQ(again.demos[i].true_primitive, ds.demos[i].true_primitive);
  }
  o.seed = seed + 1;
  EXPECT_NE(simulate_generic(robot, o).demos[0].demo.objects[0].position,
            ds.demos[0].demo.objects[0].position);
}

TEST(SimGeneric, TwoJointRobot) { check_robot(test::two_joint_robot(), 3); }

TEST(SimGeneric, SixJointRobot) {
  for (std::uint64_t seed : {1, 2, 3, 4}) check_robot(test::six_joint_robot(), seed);
}

TEST(SimGeneric, WorksOnTheExcavatorToo) { check_robot(default_excavator(), 5); }

TEST(SimGeneric, RejectsUnusableRobots) {
  RobotModel one = test::two_joint_robot();
  one.joints.pop_back();
  EXPECT_THROW(simulate_generic(one, GenericOptions{}), std::invalid_argument);
  RobotModel bad = test::two_joint_robot();
  bad.joints[1].max_position = bad.joints[1].min_position;
  EXPECT_THROW(simulate_generic(bad, GenericOptions{}), std::invalid_argument);
  bad = test::two_joint_robot();
  bad.joints[0].max_velocity = 0.0;
  EXPECT_THROW(simulate_generic(bad, GenericOptions{}), std::invalid_argument);
  GenericOptions o;
  o.cycles = 0;
  EXPECT_THROW(simulate_generic(test::two_joint_robot(), o), std::invalid_argument);
}

}  // namespace
}  // namespace coteach::sim
