#include <gtest/gtest.h>

#include <random>
#include <string>

#include "core_fixtures.hpp"
#include "coteach/core/segmentation.hpp"

namespace coteach {
namespace {

TEST(Primitive, StringRoundTripAndValidation) {
  const PrimitiveCode c = primitive_from_string("1223", 4);
  EXPECT_EQ(primitive_to_string(c, 4), "1223");
  EXPECT_EQ(primitive_motion(c, 0), Motion::kPositive);
  EXPECT_EQ(primitive_motion(c, 3), Motion::kNegative);
  EXPECT_EQ(primitive_to_string(stationary_primitive(6), 6), "222222");
  EXPECT_EQ(primitive_agreement(c, primitive_from_string("1323", 4), 4), 3u);
  EXPECT_THROW(primitive_from_string("124", 3), std::invalid_argument);
  EXPECT_THROW(primitive_from_string("12", 3), std::invalid_argument);
}

TEST(KMeans1d, FindsThreeSeparatedClusters) {
  std::vector<double> v;
  for (int i = 0; i < 300; ++i) v.push_back(-0.5 + 0.001 * (i % 7));
  for (int i = 0; i < 500; ++i) v.push_back(0.0 + 0.001 * (i % 5));
  for (int i = 0; i < 200; ++i) v.push_back(0.7 + 0.001 * (i % 3));
  const KMeans1dResult r = kmeans3_1d(v, 100);
  EXPECT_NEAR(r.clusters[0].mean, -0.497, 1e-3);
  EXPECT_NEAR(r.clusters[1].mean, 0.002, 1e-3);
  EXPECT_NEAR(r.clusters[2].mean, 0.701, 1e-3);
  EXPECT_EQ(r.counts[0], 300u);
  EXPECT_EQ(r.counts[1], 500u);
  EXPECT_EQ(r.counts[2], 200u);
  EXPECT_NEAR(r.clusters[1].weight, 0.5, 1e-12);
}

TEST(KMeans1d, LargeInputUsesSubsampleButConvergesOnAll) {
  // 100k values: the result must be a Lloyd fixed point of the full data.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.02);
  std::vector<double> v;
  for (int i = 0; i < 100000; ++i) {
    const int c = i % 4;
    v.push_back((c == 0 ? -0.6 : c == 3 ? 0.5 : 0.0) + n(rng));
  }
  const KMeans1dResult r = kmeans3_1d(v, 200);
  const double b01 = 0.5 * (r.clusters[0].mean + r.clusters[1].mean);
  const double b12 = 0.5 * (r.clusters[1].mean + r.clusters[2].mean);
  std::array<double, 3> sum{};
  std::array<double, 3> cnt{};
  for (double x : v) {
    const int k = (x >= b01) + (x >= b12);
    sum[k] += x;
    cnt[k] += 1;
  }
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.clusters[k].mean, sum[k] / cnt[k], 1e-12);
  EXPECT_EQ(cnt[1], 50000);
}

TEST(Segmentation, ClassifiesAndSegmentsHandMadeMotion) {
  const RobotModel robot = test::planar_robot(2);
  // joint 0: still 20, +0.5 for 30, still 20, -0.5 for 30; joint 1: +0.4 during samples 40..70
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(100, 2);
  for (int i = 20; i < 50; ++i) v(i, 0) = 0.5;
  for (int i = 70; i < 100; ++i) v(i, 0) = -0.5;
  for (int i = 40; i < 70; ++i) v(i, 1) = 0.4;
  for (int i = 0; i < 100; ++i) {
    v(i, 0) += 0.01 * ((i * 7) % 5 - 2);
    v(i, 1) += 0.01 * ((i * 3) % 5 - 2);
  }
  std::vector<Demonstration> demos{test::demo_from_velocity(robot, v)};
  const SegmentationModel m = fit_segmentation(robot, demos, SegmentationParams{});
  ASSERT_EQ(m.dof(), 2u);
  EXPECT_FALSE(m.joints[0].synthetic[0]);
  EXPECT_FALSE(m.joints[0].synthetic[2]);
  EXPECT_TRUE(m.joints[1].synthetic[2]) << "joint 1 never moves negatively";
  EXPECT_EQ(MotionClassifier(m).classify(0, 0.5), Motion::kPositive);
  EXPECT_EQ(MotionClassifier(m).classify(0, -0.5), Motion::kNegative);
  EXPECT_EQ(MotionClassifier(m).classify(0, 0.0), Motion::kStationary);
  EXPECT_EQ(MotionClassifier(m).classify(1, -0.5), Motion::kNegative) << "unseen direction still recognised";

  const std::vector<Segment> segs = segment_demo(m, demos[0], 0);
  std::vector<std::string> prims;
  for (const auto& s : segs) prims.push_back(primitive_to_string(s.primitive, 2));
  const std::vector<std::string> expected{"22", "12", "11", "21", "32"};
  EXPECT_EQ(prims, expected);
  ASSERT_EQ(segs.size(), 5u);
  EXPECT_EQ(segs[1].begin, 20u);
  EXPECT_EQ(segs[2].begin, 40u);
  EXPECT_DOUBLE_EQ(segs[1].start_time, 20 / 25.0);
  EXPECT_DOUBLE_EQ(segs[1].end_time, 40 / 25.0);
  EXPECT_DOUBLE_EQ(segs[4].end_time, 99 / 25.0);
  EXPECT_EQ(segs[2].start_pose, Pose(demos[0].pose.row(40).transpose()));
}

TEST(Segmentation, JointThatNeverMovesStaysStationary) {
  const RobotModel robot = test::planar_robot(2);
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(200, 2);
  for (int i = 0; i < 200; ++i) {
    v(i, 0) = (i / 50) % 2 ? 0.6 : 0.0;
    v(i, 1) = 0.005 * std::sin(0.7 * i);  // noise only
  }
  std::vector<Demonstration> demos{test::demo_from_velocity(robot, v)};
  const SegmentationModel m = fit_segmentation(robot, demos, SegmentationParams{});
  EXPECT_TRUE(m.joints[1].synthetic[0]);
  EXPECT_TRUE(m.joints[1].synthetic[2]);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(MotionClassifier(m).classify(1, v(i, 1)), Motion::kStationary) << i;
  const auto segs = segment_demo(m, demos[0], 0);
  EXPECT_EQ(segs.size(), 4u);
}

TEST(Segmentation, ShortRunsMergeIntoMostSimilarNeighbour) {
  const std::size_t dof = 3;
  auto p = [&](const char* s) { return primitive_from_string(s, dof); };
  // 10 x 122, 2 x 322 (chatter, 80 ms), 10 x 123, 1 x 222, 10 x 223
  std::vector<PrimitiveCode> labels;
  auto add = [&](const char* s, int n) { labels.insert(labels.end(), n, p(s)); };
  add("122", 10);
  add("322", 2);
  add("123", 10);
  add("222", 1);
  add("223", 10);
  std::vector<double> time;
  for (std::size_t i = 0; i < labels.size(); ++i) time.push_back(0.04 * static_cast<double>(i));
  const Eigen::MatrixXd pose = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(labels.size()), 4);
  const auto segs = segment_labels(labels, time, 0.2, 0, pose);
  ASSERT_EQ(segs.size(), 3u);
  // "322" agrees with "122" on 2 joints and with "123" on 1: joins the first run.
  EXPECT_EQ(segs[0].primitive, p("122"));
  EXPECT_EQ(segs[0].end, 12u);
  // "222" agrees with "123" on 1 joint and "223" on 2: joins the last run.
  EXPECT_EQ(segs[1].primitive, p("123"));
  EXPECT_EQ(segs[1].end, 22u);
  EXPECT_EQ(segs[2].primitive, p("223"));
  EXPECT_EQ(segs[2].begin, 22u);
  // Without a minimum duration every run is kept.
  EXPECT_EQ(segment_labels(labels, time, 0.0, 0, pose).size(), 5u);
}

TEST(Segmentation, RejectsBadParameters) {
  const RobotModel robot = test::planar_robot(1);
  std::vector<Demonstration> demos{test::demo_from_velocity(robot, Eigen::MatrixXd::Zero(10, 1))};
  SegmentationParams bad;
  bad.eta = 1.5;
  EXPECT_THROW(fit_segmentation(robot, demos, bad), std::invalid_argument);
}

// Run lengths are judged in samples, with one tolerance offline and live: 60 identical
// 2-sample bursts (2 samples last 2 periods = 0.08 s = min_duration at 25 Hz) at different
// positions of one recording all survive the merge, whatever the rounding of t[i+2] - t[i]. With
// a plain `duration < min_duration` 35 of them were merged away.
TEST(Segmentation, DurationThresholdCountsSamplesNotRounding) {
  const PrimitiveCode still = primitive_from_string("22", 2), burst = primitive_from_string("12", 2);
  std::vector<PrimitiveCode> labels;
  std::vector<double> time;
  for (int b = 0; b < 60; ++b) {
    for (int i = 0; i < 3 + b % 7; ++i) labels.push_back(still);
    labels.push_back(burst);
    labels.push_back(burst);
  }
  labels.push_back(still);
  labels.push_back(still);
  labels.push_back(still);
  for (std::size_t i = 0; i < labels.size(); ++i) time.push_back(0.04 * static_cast<double>(i));
  const Eigen::MatrixXd pose = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(labels.size()), 4);
  const auto segs = segment_labels(labels, time, 0.08, 0, pose);
  std::size_t bursts = 0;
  for (const Segment& s : segs) {
    if (s.primitive == burst) {
      ++bursts;
      EXPECT_EQ(s.end - s.begin, 2u);
    }
  }
  EXPECT_EQ(bursts, 60u);
  // Live: the same 2 samples are what the debounce needs.
  EXPECT_EQ(min_duration_samples(0.08, 1.0 / 25.0), 2);
  EXPECT_EQ(min_duration_samples(0.08, 0.04), 2);
  EXPECT_EQ(min_duration_samples(0.081, 0.04), 3);
  EXPECT_EQ(min_duration_samples(0.0, 0.04), 1);
  EXPECT_EQ(min_duration_samples(0.08, 1.0 / 30.0), 3);
}

// The iteration cap never yields an unfinished partition: either the result is a Lloyd fixed
// point of the full data with every cluster populated, or the fit fails naming the cap. (With
// the warm start on subsamples consuming the shared cap, a 100k-value fit capped at 2 passes
// used to return three empty clusters.)
TEST(KMeans1d, IterationCapGivesAFixedPointOrAnError) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.03);
  std::vector<double> v;
  for (int i = 0; i < 100000; ++i) {
    const int c = i % 5;
    v.push_back((c == 0 ? -0.6 : c == 4 ? 0.5 : c == 3 ? 0.15 : 0.0) + noise(rng));
  }
  EXPECT_THROW(kmeans3_1d(v, 1), std::runtime_error) << "one pass cannot confirm a fixed point";
  EXPECT_THROW(kmeans3_1d(v, 0), std::invalid_argument);
  int converged = 0;
  for (const int cap : {2, 3, 4, 6, 10, 200}) {
    KMeans1dResult r;
    try {
      r = kmeans3_1d(v, cap);
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("max_iterations"), std::string::npos) << e.what();
      continue;
    }
    ++converged;
    const double b01 = 0.5 * (r.clusters[0].mean + r.clusters[1].mean);
    const double b12 = 0.5 * (r.clusters[1].mean + r.clusters[2].mean);
    std::array<double, 3> sum{};
    std::array<std::size_t, 3> cnt{};
    for (const double x : v) {
      const int k = (x >= b01) + (x >= b12);
      sum[k] += x;
      ++cnt[k];
    }
    for (int k = 0; k < 3; ++k) {
      ASSERT_GT(r.counts[k], 0u) << "cap " << cap << ", cluster " << k;
      EXPECT_EQ(r.counts[k], cnt[k]) << "cap " << cap;
      EXPECT_NEAR(r.clusters[k].mean, sum[k] / static_cast<double>(cnt[k]), 1e-12) << "cap " << cap;
    }
  }
  EXPECT_GE(converged, 1);
}

}  // namespace
}  // namespace coteach
