// Reference excavator, its geometry, analytic IK and the object frame.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coteach/core/dpmirl.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/random.hpp"
#include "sim_fixtures.hpp"

namespace coteach::sim {
namespace {

Eigen::VectorXd random_configuration(const RobotModel& robot, Rng& rng) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(robot.dof()));
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    q[static_cast<Eigen::Index>(j)] =
        rng.uniform(robot.joints[j].min_position, robot.joints[j].max_position);
  }
  return q;
}

TEST(SimKinematics, DefaultExcavatorHasTheSpecifiedValues) {
  const RobotModel r = default_excavator();
  EXPECT_EQ(r.sample_rate, 25.0);
  ASSERT_EQ(r.dof(), 4u);
  const char* names[] = {"swing", "boom", "arm", "bucket"};
  const double lo[] = {-3.0, -0.6, -2.7, -2.2};
  const double hi[] = {3.0, 1.1, -0.3, 1.6};
  const double vmax[] = {0.8, 0.6, 0.8, 1.2};
  const Eigen::Vector3d origin[] = {{0, 0, 0.10}, {0.03, 0, 0.05}, {0.40, 0, 0}, {0.20, 0, 0}};
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_EQ(r.joints[j].name, names[j]);
    EXPECT_EQ(r.joints[j].min_position, lo[j]);
    EXPECT_EQ(r.joints[j].max_position, hi[j]);
    EXPECT_EQ(r.joints[j].max_velocity, vmax[j]);
    EXPECT_EQ(r.joints[j].origin, origin[j]);
    EXPECT_EQ(r.joints[j].axis, j == 0 ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, -1, 0));
  }
  EXPECT_EQ(r.tool, Eigen::Vector3d(0.10, 0, 0));
  EXPECT_NE(r.find_pattern("iso"), nullptr);
  EXPECT_NE(r.find_pattern("sae"), nullptr);

  // Straight out at zero angles; pitch is boom + arm + bucket; positive boom lifts the tool.
  const Pose zero = r.forward_kinematics(Eigen::VectorXd::Zero(4));
  EXPECT_NEAR(zero.x(), 0.73, 1e-12);
  EXPECT_NEAR(zero.z(), 0.15, 1e-12);
  Eigen::VectorXd q(4);
  q << 0.3, 0.4, -1.5, 0.2;
  EXPECT_NEAR(r.forward_kinematics(q)[3], 0.4 - 1.5 + 0.2, 1e-12);
  q << 0.0, 0.2, -0.5, 0.0;
  Eigen::VectorXd up = q;
  up[1] += 0.1;
  EXPECT_GT(r.forward_kinematics(up).z(), r.forward_kinematics(q).z());
}

TEST(SimKinematics, GeometryQualifiesOnlyExcavators) {
  const RobotModel r = default_excavator();
  const auto g = excavator_geometry(r);
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(g->pivot_radial, 0.03, 1e-15);
  EXPECT_NEAR(g->pivot_height, 0.15, 1e-15);
  EXPECT_NEAR(g->length[0], 0.40, 1e-15);
  EXPECT_NEAR(g->length[1], 0.20, 1e-15);
  EXPECT_NEAR(g->length[2], 0.10, 1e-15);
  EXPECT_EQ(g->lateral_offset, 0.0);

  EXPECT_FALSE(excavator_geometry(test::two_joint_robot()).has_value());
  EXPECT_FALSE(excavator_geometry(test::six_joint_robot()).has_value());
  RobotModel flipped = r;
  flipped.joints[2].axis = Eigen::Vector3d(0, 1, 0);
  EXPECT_FALSE(excavator_geometry(flipped).has_value());
  EXPECT_THROW(excavator_ik(test::two_joint_robot(), Eigen::Vector3d(0.5, 0, 0), 0.0),
               std::invalid_argument);
}

void expect_round_trips(const RobotModel& robot, std::uint64_t seed, int count) {
  Rng rng(seed);
  int solved = 0;
  for (int k = 0; k < count; ++k) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    const Pose target = robot.forward_kinematics(q);
    const auto ik = excavator_ik(robot, target.head<3>(), target[3]);
    ASSERT_TRUE(ik.has_value()) << "q = " << q.transpose();
    ++solved;
    const Pose back = robot.forward_kinematics(*ik);
    EXPECT_LT((back.head<3>() - target.head<3>()).norm(), 1e-9) << "q = " << q.transpose();
    EXPECT_LT(std::abs(std::remainder(back[3] - target[3], 2 * std::numbers::pi)), 1e-9);
    // Every limit interval is shorter than 2 pi and the arm limits lie on the folded branch,
    // so the solution is unique: IK recovers the configuration itself.
    EXPECT_LT((*ik - q).cwiseAbs().maxCoeff(), 1e-7) << "q = " << q.transpose();
  }
  EXPECT_EQ(solved, count);
}

TEST(SimKinematics, IkRoundTripsOverRandomReachableTargets) {
  expect_round_trips(default_excavator(), 11, 5000);
}

TEST(SimKinematics, IkHandlesOffsetsReadFromTheModel) {
  // Lateral offsets, links with z components and a displaced swing axis.
  RobotModel r = default_excavator();
  r.joints[0].origin = Eigen::Vector3d(0.05, -0.02, 0.12);
  r.joints[1].origin = Eigen::Vector3d(0.04, 0.015, 0.06);
  r.joints[2].origin = Eigen::Vector3d(0.38, -0.01, 0.03);
  r.joints[3].origin = Eigen::Vector3d(0.21, 0.0, -0.02);
  r.tool = Eigen::Vector3d(0.09, 0.005, 0.03);
  ASSERT_TRUE(excavator_geometry(r).has_value());
  // The link offsets tilt the arm by less than its limits' distance from 0, so every
  // configuration is still on the folded branch and round-trips.
  expect_round_trips(r, 12, 2000);
}

TEST(SimKinematics, IkRejectsUnreachableTargets) {
  const RobotModel r = default_excavator();
  EXPECT_FALSE(excavator_ik(r, Eigen::Vector3d(2.0, 0.0, 0.0), 0.0).has_value());  // too far
  EXPECT_FALSE(excavator_ik(r, Eigen::Vector3d(0.0, 0.0, 0.5), 0.0).has_value());  // on the axis
  EXPECT_FALSE(
      excavator_ik(r, Eigen::Vector3d(0.5, 0.0, 0.0), std::numeric_limits<double>::quiet_NaN())
          .has_value());
  // Reachable point, but the bucket would have to pass its limit to point straight up.
  EXPECT_FALSE(excavator_ik(r, Eigen::Vector3d(0.45, 0.0, 0.05), 1.55).has_value());
  // Behind the robot needs a swing beyond +-3 rad.
  EXPECT_FALSE(excavator_ik(r, Eigen::Vector3d(-0.5, 0.0, 0.0), -1.0).has_value());
  EXPECT_TRUE(excavator_ik(r, Eigen::Vector3d(0.5, 0.1, 0.05), -1.0).has_value());
}

TEST(SimKinematics, ObjectFrameRoundTrip) {
  Rng rng(5);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d object(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 0.2));
    const Pose pose(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 0.3),
                    rng.uniform(-3, 3));
    const ObjectState s = to_object_frame(pose, object);
    EXPECT_LT((from_object_frame(s, object) - pose).norm(), 1e-12);
  }
  // x points away from the robot: an object on the left (+y) has its x axis along +y.
  const Pose p = from_object_frame(ObjectState(0.1, 0.0, 0.05, 0.3), Eigen::Vector3d(0, 0.5, 0));
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), 0.6, 1e-12);
  EXPECT_NEAR(p.z(), 0.05, 1e-12);
  EXPECT_EQ(p[3], 0.3);
}

}  // namespace
}  // namespace coteach::sim
