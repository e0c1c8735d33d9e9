#include <gtest/gtest.h>

#include "core_fixtures.hpp"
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

TEST(Policy, CountsTransitionsPerSubgoal) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{test::sweep_demo(robot, 4), test::sweep_demo(robot, 3)};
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

  // Edges: every segment with a successor once. The swing "12" lasts 40 samples = 1.6 s in
  // every cycle and always ends where "21" starts (the subgoal at object b).
  std::size_t edge_total = 0;
  for (const SubgoalEdge& e : p.edges) edge_total += e.count;
  EXPECT_EQ(static_cast<double>(edge_total), p.global_counts.sum());
  const auto i21 = *p.primitive_index(primitive_from_string("21", 2));
  std::size_t swings = 0;
  for (const SubgoalEdge& e : p.edges) {
    if (e.primitive != primitive_from_string("12", 2)) continue;
    swings += e.count;
    EXPECT_NEAR(e.duration_mean, 1.6, 1e-9);
    EXPECT_NEAR(e.duration_max, 1.6, 1e-9);
    EXPECT_GT(p.transition_counts[e.to].col(static_cast<Eigen::Index>(i21)).sum(), 0.0);
  }
  EXPECT_EQ(swings, 7u);  // 4 + 3 cycles
}

TEST(Policy, RejectsInconsistentObjects) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{test::sweep_demo(robot, 1), test::sweep_demo(robot, 1)};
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
  std::vector<Demonstration> demos{test::sweep_demo(robot, 4), test::sweep_demo(robot, 3)};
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

// The edges' joint arrivals (docs/algorithms.md section 4) are the mean and sample standard
// deviation of the joint positions where each edge's segments were followed: over all edges,
// count x mean sums every arrival, and (count - 1) x sd^2 + count x mean^2 every squared one.
// An edge with a successor that carries no joint positions has none.
TEST(Policy, EdgesKeepTheExpertsJointArrivals) {
  const RobotModel robot = test::planar_robot(2);
  std::vector<Demonstration> demos{test::sweep_demo(robot, 4), test::sweep_demo(robot, 3)};
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  const SegmentationModel model = fit_segmentation(robot, demos, params.segmentation);
  std::vector<SegmentedDemo> segmented;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    segmented.push_back(segment_for_training(model, demos[d], d));
    for (const Segment& s : segmented.back().segments) {
      const Eigen::VectorXd q = demos[d].position.row(static_cast<Eigen::Index>(s.begin));
      EXPECT_EQ(s.start_position, q);
    }
  }
  // Arrivals that differ from segment to segment, so that every spread is not zero.
  int n = 0;
  for (SegmentedDemo& d : segmented) {
    for (Segment& s : d.segments) {
      s.start_position = Eigen::Vector2d(std::sin(n), 0.5 * std::cos(3 * n));
      ++n;
    }
  }
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), squares = Eigen::Vector2d::Zero();
  std::size_t arrivals = 0;
  for (const SegmentedDemo& d : segmented) {
    for (std::size_t i = 1; i < d.segments.size(); ++i) {
      sum += d.segments[i].start_position;
      squares += d.segments[i].start_position.cwiseAbs2();
      ++arrivals;
    }
  }
  const InstructionPolicy p = train_policy_from_segments(robot, model, segmented, params);
  Eigen::Vector2d got_sum = Eigen::Vector2d::Zero(), got_squares = Eigen::Vector2d::Zero();
  std::size_t got = 0;
  for (const SubgoalEdge& e : p.edges) {
    ASSERT_EQ(e.arrival_joints.size(), 2);
    ASSERT_EQ(e.arrival_joints_sd.size(), 2);
    const auto c = static_cast<double>(e.count);
    got_sum += c * e.arrival_joints;
    got_squares += (c - 1.0) * e.arrival_joints_sd.cwiseAbs2() + c * e.arrival_joints.cwiseAbs2();
    if (e.count == 1) {
      EXPECT_TRUE(e.arrival_joints_sd.isZero());
    }
    got += e.count;
  }
  EXPECT_EQ(got, arrivals);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(got_sum[j], sum[j], 1e-9);
    EXPECT_NEAR(got_squares[j], squares[j], 1e-9);
  }
  // One successor without joint positions: its edge has none, the others keep theirs.
  segmented[0].segments[1].start_position.resize(0);
  const InstructionPolicy q = train_policy_from_segments(robot, model, segmented, params);
  std::size_t without = 0;
  for (const SubgoalEdge& e : q.edges) without += e.arrival_joints.size() == 0 ? 1 : 0;
  EXPECT_EQ(without, 1u);
}

// An opening (SubgoalEdge::openings): a demonstration that begins with a pause and a wiggle of
// joint 1 at a before its first swing opens with the wiggle ("21", "23") and the swing ("12")
// that leaves a; the later wiggles and swings, and the initial pause, are not openings.
TEST(Policy, EdgesCountTheMovesThatOpenedEachDemonstration) {
  const RobotModel robot = test::planar_robot(2);
  auto demo = [&](int cycles) {
    std::vector<Eigen::RowVector2d> v;
    auto hold = [&](double a, double b, int n) {
      for (int i = 0; i < n; ++i) v.emplace_back(a, b);
    };
    hold(0.0, 0.0, 10);  // 22: the pause before anything happens
    hold(0.0, 0.4, 15);  // 21, 23: the wiggle at a
    hold(0.0, -0.4, 15);
    for (int c = 0; c < cycles; ++c) {
      hold(0.5, 0.0, 40);  // 12: to b
      hold(0.0, 0.4, 15);
      hold(0.0, -0.4, 15);
      hold(-0.5, 0.0, 40);  // 32: back to a
      hold(0.0, 0.4, 15);
      hold(0.0, -0.4, 15);
    }
    Eigen::MatrixXd m(static_cast<Eigen::Index>(v.size()), 2);
    for (std::size_t i = 0; i < v.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = v[i];
    Demonstration d = test::demo_from_velocity(robot, m);
    d.objects = {{"a", d.pose.row(0).transpose().head<3>()},
                 {"b", d.pose.row(80).transpose().head<3>()}};
    return d;
  };
  PolicyParams params;
  params.dpmirl.lambda = 0.002;
  const std::vector<Demonstration> demos{demo(3), demo(2)};
  const InstructionPolicy p = train_policy(robot, demos, params);
  std::size_t openings = 0;
  for (const SubgoalEdge& e : p.edges) {
    EXPECT_LE(e.openings, e.count);
    openings += e.openings;
    const std::string code = primitive_to_string(e.primitive, 2);
    if (e.openings > 0) {
      EXPECT_EQ(p.subgoals[e.from].object, 0u) << code << ": the openings are all at a";
      EXPECT_NE(e.primitive, stationary_primitive(2)) << "the first pause is not an opening";
    }
    if (code == "12") {
      EXPECT_EQ(e.openings, 2u) << "each demo's first swing opens it";
    }
    if (code == "32") {
      EXPECT_EQ(e.openings, 0u);
    }
  }
  EXPECT_EQ(openings, 6u);  // "21", "23" and "12" in each of the two
}

}  // namespace
}  // namespace coteach
