#include <gtest/gtest.h>

#include "core_fixtures.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"

namespace coteach {
namespace {

TEST(Smoothing, RowsSumToOneWithZeroDiagonal) {
  Eigen::MatrixXd c(3, 3);
  c << 0, 3, 1, 0, 0, 0, 2, 2, 0;
  const Eigen::MatrixXd p = smoothed_transitions(c, 0.5);
  EXPECT_NEAR(p(0, 1), 3.5 / 5.0, 1e-12);
  EXPECT_NEAR(p(0, 2), 1.5 / 5.0, 1e-12);
  EXPECT_NEAR(p(1, 0), 0.5, 1e-12);  // no data: uniform over the others
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(p(i, i), 0.0);
    EXPECT_NEAR(p.row(i).sum(), 1.0, 1e-12);
  }
  EXPECT_EQ(smoothed_transitions(Eigen::MatrixXd::Zero(1, 1), 0.1)(0, 0), 1.0);
}

// A 2-joint robot sweeping joint 0 back and forth between two objects; at each object it moves
// joint 1 up then down. The primitive "21" follows "12" at object a but "32" at object b.
Demonstration sweep_demo(const RobotModel& robot, int cycles) {
  std::vector<Eigen::RowVector2d> v;
  auto hold = [&](double a, double b, int n) {
    for (int i = 0; i < n; ++i) v.emplace_back(a, b);
  };
  for (int c = 0; c < cycles; ++c) {
    hold(0.5, 0.0, 40);   // 12: swing + towards b
    hold(0.0, 0.4, 15);   // 21: joint 1 up
    hold(0.0, -0.4, 15);  // 23: joint 1 down
    hold(-0.5, 0.0, 40);  // 32: swing back towards a
    hold(0.0, 0.4, 15);   // 21
    hold(0.0, -0.4, 15);  // 23
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(v.size()), 2);
  for (std::size_t i = 0; i < v.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = v[i];
  Demonstration d = test::demo_from_velocity(robot, m);
  const Pose a = d.pose.row(0).transpose();
  const Pose b = d.pose.row(40).transpose();
  d.objects = {{"a", a.head<3>()}, {"b", b.head<3>()}};
  return d;
}

TEST(Policy, CountsTransitionsPerSubgoal) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{sweep_demo(robot, 4), sweep_demo(robot, 3)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  TrainingReport report;
  const InstructionPolicy p = train_policy(robot, demos, params, &report);
  EXPECT_EQ(p.summary.demos, 2u);
  EXPECT_EQ(p.summary.segments, report.segments[0].size() + report.segments[1].size());
  ASSERT_EQ(p.primitive_count(), 4u);  // 12 21 23 32 (sorted)
  EXPECT_EQ(primitive_to_string(p.primitives[0].code, 2), "12");
  EXPECT_EQ(primitive_to_string(p.primitives[3].code, 2), "32");
  EXPECT_NEAR(p.primitives[0].velocity_mean[0], 0.5, 1e-9);
  // Every consecutive pair is counted once globally and once under one subgoal.
  double per_subgoal = 0;
  for (const auto& m : p.transition_counts) per_subgoal += m.sum();
  EXPECT_DOUBLE_EQ(p.global_counts.sum(), double(p.summary.segments - 2));
  EXPECT_DOUBLE_EQ(per_subgoal, p.global_counts.sum());
  // Globally "23" is followed by "32" and by "12": ambiguous without subgoals.
  const auto i23 = *p.primitive_index(primitive_from_string("23", 2));
  const auto i12 = *p.primitive_index(primitive_from_string("12", 2));
  const auto i32 = *p.primitive_index(primitive_from_string("32", 2));
  EXPECT_GT(p.global_counts(i23, i12), 0);
  EXPECT_GT(p.global_counts(i23, i32), 0);
  // Under each subgoal where "23" ends, only one successor occurs.
  for (const auto& m : p.transition_counts) {
    EXPECT_FALSE(m(i23, i12) > 0 && m(i23, i32) > 0);
  }
  const Eigen::MatrixXd pi = p.subgoal_transitions();
  for (Eigen::Index r = 0; r < pi.rows(); ++r) EXPECT_NEAR(pi.row(r).sum(), 1.0, 1e-12);
}

TEST(Policy, RejectsInconsistentObjects) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{sweep_demo(robot, 1), sweep_demo(robot, 1)};
  demos[1].objects[1].name = "c";
  EXPECT_THROW(train_policy(robot, demos, PolicyParams{}, nullptr), std::invalid_argument);
}

TEST(VelocityStats, PooledSegmentsEqualTwoPassOverAllSamples) {
  // Uneven runs with very different means: the case where a naive sum-of-squares formula loses
  // digits. The pooled statistics must equal the two-pass ones over the concatenation.
  Eigen::MatrixXd v(9, 2);
  v << 1000.1, -3, 1000.2, -3.5, 1000.3, -2.5, 0.001, 7, 0.002, 7.5, 0.003, 6.5, 0.004, 7.25,
      -5, 0, -5.5, 0.5;
  VelocityStats pooled;
  for (auto [b, e] : {std::pair<std::size_t, std::size_t>{0, 3}, {3, 7}, {7, 7}, {7, 9}}) {
    pooled.add(VelocityStats::of_rows(v, b, e));
  }
  const VelocityStats all = VelocityStats::of_rows(v, 0, 9);
  EXPECT_EQ(pooled.count, 9u);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(pooled.mean[j], all.mean[j], 1e-12 * std::abs(all.mean[j]) + 1e-15);
    EXPECT_NEAR(pooled.m2[j], all.m2[j], 1e-10 * all.m2[j]);
  }
}

TEST(Policy, TrainsFromSegmentsAsFromSamples) {
  // Theta of every primitive equals the mean and variance over all samples of its segments,
  // and training from segments (what the trainer service receives) equals train_policy.
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{sweep_demo(robot, 4), sweep_demo(robot, 3)};
  for (auto& d : demos) {
    for (Eigen::Index i = 0; i < d.velocity.rows(); ++i) d.velocity(i, 0) += 0.01 * ((i * 7) % 5);
  }
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  TrainingReport report;
  const InstructionPolicy p = train_policy(robot, demos, params, &report);
  for (const PrimitiveInfo& info : p.primitives) {
    std::vector<Eigen::VectorXd> samples;
    for (std::size_t d = 0; d < demos.size(); ++d) {
      for (const Segment& s : report.segments[d]) {
        if (s.primitive != info.code) continue;
        for (std::size_t i = s.begin; i < s.end; ++i) {
          samples.push_back(demos[d].velocity.row(static_cast<Eigen::Index>(i)).transpose());
        }
      }
    }
    ASSERT_EQ(samples.size(), info.samples);
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(2);
    for (const auto& x : samples) mean += x;
    mean /= static_cast<double>(samples.size());
    Eigen::VectorXd var = Eigen::VectorXd::Zero(2);
    for (const auto& x : samples) var += (x - mean).cwiseProduct(x - mean);
    var = (var / static_cast<double>(samples.size())).cwiseMax(1e-12);
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(info.velocity_mean[j], mean[j], 1e-12);
      EXPECT_NEAR(info.velocity_variance[j], var[j], 1e-12);
    }
  }
  const SegmentationModel model = fit_segmentation(robot, demos, params.segmentation);
  std::vector<SegmentedDemo> segmented;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    segmented.push_back(segment_for_training(model, demos[d], d));
  }
  PolicyParams other = params;
  other.segmentation.eta = 0.9;  // replaced by the model's own parameters
  const InstructionPolicy q = train_policy_from_segments(robot, model, segmented, other);
  EXPECT_EQ(q.params.segmentation.eta, params.segmentation.eta);
  ASSERT_EQ(q.primitive_count(), p.primitive_count());
  for (std::size_t k = 0; k < p.primitive_count(); ++k) {
    EXPECT_EQ(q.primitives[k].velocity_mean, p.primitives[k].velocity_mean);
    EXPECT_EQ(q.primitives[k].velocity_variance, p.primitives[k].velocity_variance);
  }
  EXPECT_EQ(q.global_counts, p.global_counts);
  EXPECT_EQ(q.summary.samples, p.summary.samples);
  EXPECT_EQ(q.summary.duration, p.summary.duration);

  // Statistics that do not belong to the segments are rejected, not pooled.
  segmented[1].velocity[2].count += 1;
  EXPECT_THROW(train_policy_from_segments(robot, model, segmented, params), std::invalid_argument);
}

TEST(Instructor, InstructsTheContextualSuccessorAndFlagsErrors) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{sweep_demo(robot, 4), sweep_demo(robot, 4)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  const InstructionPolicy p = train_policy(robot, demos, params);
  Instructor ins(p, robot, "iso");
  ins.reset(demos[0].objects);
  const Demonstration& d = demos[0];
  const PrimitiveCode p12 = primitive_from_string("12", 2);
  const PrimitiveCode p32 = primitive_from_string("32", 2);
  int changes = 0;
  PrimitiveCode before_second_swing = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const Eigen::VectorXd v = d.velocity.row(static_cast<Eigen::Index>(i)).transpose();
    const Instruction& out = ins.step(d.time[i], v.data(), d.pose.row(static_cast<Eigen::Index>(i)).transpose());
    changes += out.changed ? 1 : 0;
    EXPECT_FALSE(out.erroneous) << "expert replay at sample " << i;
    if (i == 40 + 30 - 1) before_second_swing = out.instructed;  // last sample of "23" at b
    if (i == 140 - 1) {
      EXPECT_EQ(out.instructed, p12) << "after 23 at a, swing towards b";
    }
  }
  EXPECT_EQ(before_second_swing, p32) << "after 23 at b, swing back towards a";
  // One change per segment boundary at most (no flicker): 6 segments per cycle, 4 cycles.
  EXPECT_LE(changes, 24);

  // Joystick: instructed "32" = joint 0 negative; pattern maps joint 0 with sign +1.
  ins.reset(demos[0].objects);
  Eigen::Vector2d still(0, 0);
  const Pose at_b = d.pose.row(69).transpose();
  Instruction out;
  for (int i = 0; i < 10; ++i) out = ins.step(0.04 * i, still.data(), at_b);
  // The operator now swings the wrong way for longer than the minimum duration: erroneous.
  Eigen::Vector2d wrong(0.0, 0.0);
  wrong[0] = 0.5;
  wrong[1] = 0.4;  // "11": never executed by the expert
  for (int i = 10; i < 20; ++i) out = ins.step(0.04 * i, wrong.data(), at_b);
  EXPECT_EQ(out.current, primitive_from_string("11", 2));
  EXPECT_TRUE(out.erroneous);
  EXPECT_FALSE(out.operator_matches);
}

// Outside every subgoal region an operator who stops following the instruction gets a new one,
// planned from the most likely subgoal and what they now do; one who follows it keeps it.
TEST(Instructor, ReplansOutsideRegionsWhenTheOperatorDeviates) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{sweep_demo(robot, 4)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  const InstructionPolicy p = train_policy(robot, demos, params);
  Instructor ins(p, robot, "iso");
  ins.reset(demos[0].objects);
  const Pose far(5.0, 5.0, 5.0, 0.0);  // no region holds this pose
  Eigen::Vector2d v(0.0, 0.0);
  Instruction out = ins.step(0.0, v.data(), far);
  ASSERT_FALSE(out.in_region);
  const PrimitiveCode first = out.instructed;
  // Follow the instruction: it holds.
  for (std::size_t j = 0; j < 2; ++j) {
    const Motion m = primitive_motion(first, j);
    v[static_cast<Eigen::Index>(j)] = m == Motion::kPositive ? 0.5 : m == Motion::kNegative ? -0.5 : 0.0;
  }
  for (int i = 1; i < 10; ++i) out = ins.step(0.04 * i, v.data(), far);
  EXPECT_EQ(out.instructed, first);
  EXPECT_TRUE(out.operator_matches);
  // Deviate to a primitive the experts know ("23"): the instruction is re-planned from it; the
  // experts follow "23" by a swing ("12" or "32"), never by "21".
  const PrimitiveCode p23 = primitive_from_string("23", 2);
  ASSERT_NE(first, p23);
  v << 0.0, -0.4;
  for (int i = 10; i < 20; ++i) out = ins.step(0.04 * i, v.data(), far);
  EXPECT_EQ(out.current, p23);
  EXPECT_NE(out.instructed, first);
  EXPECT_TRUE(out.instructed == primitive_from_string("12", 2) ||
              out.instructed == primitive_from_string("32", 2))
      << primitive_to_string(out.instructed, 2);
}

TEST(Instructor, DesiredVelocityAndJoystickFollowTheInstruction) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{sweep_demo(robot, 3)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  const InstructionPolicy p = train_policy(robot, demos, params);
  Instructor ins(p, robot, "iso");
  ins.reset(demos[0].objects);
  const Demonstration& d = demos[0];
  for (std::size_t i = 0; i < 70; ++i) {
    const Eigen::VectorXd v = d.velocity.row(static_cast<Eigen::Index>(i)).transpose();
    ins.step(d.time[i], v.data(), d.pose.row(static_cast<Eigen::Index>(i)).transpose());
  }
  const Instruction& out = ins.last();
  for (std::size_t j = 0; j < 2; ++j) {
    const Motion m = primitive_motion(out.instructed, j);
    const double v = out.desired_velocity[static_cast<Eigen::Index>(j)];
    if (m == Motion::kStationary) {
      EXPECT_EQ(v, 0.0);
    } else if (m == Motion::kPositive) {
      EXPECT_GT(v, 0.0);
    } else {
      EXPECT_LT(v, 0.0);
    }
    EXPECT_NEAR(out.joystick[j], v / robot.joints[j].max_velocity, 1e-12);
  }
  EXPECT_THROW(Instructor(p, robot, "no-such-pattern"), std::invalid_argument);
  EXPECT_THROW(Instructor(p, test::planar_robot(3), "iso"), std::invalid_argument);
}

}  // namespace
}  // namespace coteach
