#pragma once
// Robots built in code and checks shared by the simulator unit tests.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "coteach/core/robot.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::test {

/// A 2-joint arm: shoulder about z, elbow about -y.
inline RobotModel two_joint_robot() {
  RobotModel r;
  r.name = "two-joint";
  r.sample_rate = 25.0;
  JointSpec a;
  a.name = "yaw";
  a.axis = Eigen::Vector3d::UnitZ();
  a.min_position = -1.5;
  a.max_position = 1.5;
  a.max_velocity = 1.0;
  JointSpec b = a;
  b.name = "pitch";
  b.axis = Eigen::Vector3d(0, -1, 0);
  b.origin = Eigen::Vector3d(0.5, 0, 0.2);
  b.min_position = -1.0;
  b.max_position = 1.2;
  b.max_velocity = 0.7;
  r.joints = {a, b};
  r.tool = Eigen::Vector3d(0.4, 0, 0);
  return r;
}

/// A 6-joint manipulator with mixed axes and limits.
inline RobotModel six_joint_robot() {
  RobotModel r;
  r.name = "six-joint";
  r.sample_rate = 25.0;
  const Eigen::Vector3d axes[6] = {{0, 0, 1}, {0, 1, 0}, {0, 1, 0},
                                   {1, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  const Eigen::Vector3d origins[6] = {{0, 0, 0.3},    {0, 0, 0.1}, {0.4, 0, 0},
                                      {0.1, 0, 0.05}, {0.3, 0, 0}, {0.08, 0, 0}};
  const double lo[6] = {-2.9, -1.8, -2.5, -3.0, -2.0, -3.0};
  const double hi[6] = {2.9, 1.8, 0.5, 3.0, 2.0, 3.0};
  const double vmax[6] = {1.5, 1.2, 1.5, 2.0, 2.0, 2.5};
  for (int j = 0; j < 6; ++j) {
    JointSpec s;
    s.name = "j" + std::to_string(j + 1);
    s.axis = axes[j];
    s.origin = origins[j];
    s.min_position = lo[j];
    s.max_position = hi[j];
    s.max_velocity = vmax[j];
    r.joints.push_back(s);
  }
  r.tool = Eigen::Vector3d(0.1, 0, 0);
  return r;
}

/// Invariants every simulated dataset must satisfy, whatever the expert.
inline void expect_dataset_invariants(const RobotModel& robot, const sim::SimulatedDataset& ds,
                                      std::size_t cycles, double position_noise) {
  const std::size_t phases = ds.phase_names.size();
  ASSERT_EQ(ds.phase_objects.size(), phases);
  for (const sim::SimulatedDemo& sd : ds.demos) {
    const Demonstration& d = sd.demo;
    const auto t = static_cast<Eigen::Index>(d.size());
    const auto n = static_cast<Eigen::Index>(robot.dof());
    ASSERT_GT(d.size(), 2u);
    ASSERT_EQ(d.position.rows(), t);
    ASSERT_EQ(d.position.cols(), n);
    ASSERT_EQ(d.velocity.rows(), t);
    ASSERT_EQ(d.pose.rows(), t);
    ASSERT_EQ(d.pose.cols(), 4);
    ASSERT_EQ(sd.true_position.rows(), t);
    ASSERT_EQ(sd.true_velocity.rows(), t);
    ASSERT_EQ(sd.true_primitive.size(), d.size());
    ASSERT_EQ(sd.phase.size(), d.size());
    ASSERT_EQ(d.objects.size(), ds.object_names.size());
    for (std::size_t o = 0; o < d.objects.size(); ++o)
      EXPECT_EQ(d.objects[o].name, ds.object_names[o]);

    // Time: exactly i / rate, strictly increasing.
    for (std::size_t i = 0; i < d.size(); ++i) {
      EXPECT_NEAR(d.time[i], static_cast<double>(i) / robot.sample_rate, 1e-12);
      if (i > 0) {
        ASSERT_GT(d.time[i], d.time[i - 1]);
      }
    }
    // Recorded pose = FK of the recorded (noisy) positions; true pose = FK of true positions.
    for (Eigen::Index i = 0; i < t; ++i) {
      const Eigen::VectorXd q = d.position.row(i).transpose();
      const Pose p = robot.forward_kinematics(q);
      ASSERT_LT((d.pose.row(i).transpose() - p).norm(), 1e-12) << d.name << " sample " << i;
      const Eigen::VectorXd qt = sd.true_position.row(i).transpose();
      ASSERT_LT((sd.true_pose.row(i).transpose() - robot.forward_kinematics(qt)).norm(), 1e-12);
    }
    // Joint limits: exactly for the true motion, within sensor noise for the recording.
    for (Eigen::Index j = 0; j < n; ++j) {
      const JointSpec& js = robot.joints[static_cast<std::size_t>(j)];
      EXPECT_GE(sd.true_position.col(j).minCoeff(), js.min_position) << js.name;
      EXPECT_LE(sd.true_position.col(j).maxCoeff(), js.max_position) << js.name;
      EXPECT_GE(d.position.col(j).minCoeff(), js.min_position - 6.0 * position_noise - 1e-12);
      EXPECT_LE(d.position.col(j).maxCoeff(), js.max_position + 6.0 * position_noise + 1e-12);
      EXPECT_LE(sd.true_velocity.col(j).cwiseAbs().maxCoeff(), js.max_velocity) << js.name;
    }
    // True velocity matches the true positions: central differences differ from the analytic
    // velocity only through the O(h^2) term of the short ramps, which grows with the speed.
    const Eigen::MatrixXd cd = central_differences(d.time, sd.true_position);
    for (Eigen::Index j = 0; j < n; ++j) {
      const Eigen::VectorXd err =
          (cd.col(j) - sd.true_velocity.col(j)).segment(1, t - 2).cwiseAbs();
      const double vmax = robot.joints[static_cast<std::size_t>(j)].max_velocity;
      EXPECT_LT(err.maxCoeff(), 0.03 + 0.06 * vmax) << d.name << " joint " << j;
      EXPECT_LT(err.mean(), 0.01 * vmax) << d.name << " joint " << j;
    }
    // Labels follow the documented threshold.
    for (Eigen::Index i = 0; i < t; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        const double v = sd.true_velocity(i, j);
        const double thr =
            sim::kMotionThresholdFraction * robot.joints[static_cast<std::size_t>(j)].max_velocity;
        const Motion m = primitive_motion(sd.true_primitive[static_cast<std::size_t>(i)],
                                          static_cast<std::size_t>(j));
        ASSERT_EQ(m, v > thr    ? Motion::kPositive
                     : v < -thr ? Motion::kNegative
                                : Motion::kStationary);
      }
    }
    // At rest for the first and last 0.5 s.
    const auto rest = static_cast<Eigen::Index>(0.5 * robot.sample_rate);
    EXPECT_EQ(sd.true_velocity.topRows(rest).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(sd.true_velocity.bottomRows(rest).cwiseAbs().maxCoeff(), 0.0);

    // Every phase occurs `cycles` times, in order, and the per-sample phase ids agree.
    ASSERT_EQ(sd.phase_starts.size(), cycles * phases);
    EXPECT_EQ(sd.phase_starts.front().sample, 0u);
    for (std::size_t k = 0; k < sd.phase_starts.size(); ++k) {
      const sim::PhaseStart& ps = sd.phase_starts[k];
      EXPECT_EQ(ps.phase, static_cast<int>(k % phases));
      EXPECT_EQ(ps.cycle, k / phases);
      EXPECT_EQ(ps.object, ds.phase_objects[k % phases]);
      if (k > 0) {
        ASSERT_GT(ps.sample, sd.phase_starts[k - 1].sample);
      }
      const std::size_t end =
          k + 1 < sd.phase_starts.size() ? sd.phase_starts[k + 1].sample : d.size();
      for (std::size_t i = ps.sample; i < end; ++i) ASSERT_EQ(sd.phase[i], ps.phase);
    }
  }
}

}  // namespace coteach::test
