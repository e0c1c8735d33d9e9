// The robot description's own rules: stick deflections <-> joint velocities
// (ControlPattern::joint_velocities / deflections), the one place they are computed.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core_fixtures.hpp"
#include "coteach/core/robot.hpp"

namespace coteach {
namespace {

// Joint 0: 0.5 rad/s, axis sign -1; joint 1: 2 rad/s, sign +1. Deflections are clamped to
// [-1, 1]; a NaN deflection commands nothing.
RobotModel two_speed_robot() {
  RobotModel r = test::planar_robot(2);
  r.joints[0].max_velocity = 0.5;
  r.joints[1].max_velocity = 2.0;
  r.control_patterns[0].axes[0].sign = -1.0;
  return r;
}

TEST(ControlPattern, DeflectionsCommandSignTimesMaxVelocity) {
  const RobotModel r = two_speed_robot();
  const ControlPattern& p = r.control_patterns[0];
  const std::vector<double> d{0.4, -0.25};
  const Eigen::VectorXd v = p.joint_velocities(r.joints, d);
  ASSERT_EQ(v.size(), 2);
  EXPECT_DOUBLE_EQ(v[0], -0.4 * 0.5);
  EXPECT_DOUBLE_EQ(v[1], -0.25 * 2.0);
  const std::vector<double> clamped{3.0, std::numeric_limits<double>::quiet_NaN()};
  const Eigen::VectorXd w = p.joint_velocities(r.joints, clamped);
  EXPECT_DOUBLE_EQ(w[0], -0.5);
  EXPECT_EQ(w[1], 0.0);
  const std::vector<double> short_list{1.0};  // missing axes count as 0
  EXPECT_EQ(p.joint_velocities(r.joints, short_list)[1], 0.0);
}

TEST(ControlPattern, VelocitiesGiveBackTheirDeflections) {
  const RobotModel r = two_speed_robot();
  const ControlPattern& p = r.control_patterns[0];
  const std::vector<double> d = p.deflections(r.joints, Eigen::Vector2d(-0.2, 1.0));
  ASSERT_EQ(d.size(), 2u);
  EXPECT_DOUBLE_EQ(d[0], 0.4);  // -1 * -0.2 / 0.5
  EXPECT_DOUBLE_EQ(d[1], 0.5);  // 1.0 / 2
  EXPECT_EQ(p.deflections(r.joints, Eigen::Vector2d(0.0, 9.0))[1], 1.0);  // clamped
  const Eigen::VectorXd back = p.joint_velocities(r.joints, d);
  EXPECT_NEAR(back[0], -0.2, 1e-15);
  EXPECT_NEAR(back[1], 1.0, 1e-15);
}

}  // namespace
}  // namespace coteach
