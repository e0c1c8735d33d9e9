// The segmentation rules of docs/algorithms.md section 1, each pinned on a hand-made case whose
// expected answer is worked out in the comment (no fitting: the class Gaussians are written
// here, so every posterior below is arithmetic on them).
#include <gtest/gtest.h>

#include <cmath>

#include "coteach/core/segmentation.hpp"

namespace coteach {
namespace {

// One joint with three class Gaussians (positive, stationary, negative) [rad/s], (rad/s)^2.
SegmentationModel one_joint(Gaussian1d pos, Gaussian1d still, Gaussian1d neg, double eta) {
  SegmentationModel m;
  m.params.eta = eta;
  JointClassModel j;
  j.classes = {pos, still, neg};
  m.joints.push_back(j);
  return m;
}

Motion classify(const SegmentationModel& m, double v) { return MotionClassifier(m).classify(0, v); }

// Means +1, 0, -1 rad/s, all variances 0.0625 (sd 0.25), equal weights. Between 0 and 1 the
// posterior of "still" is 1 / (1 + exp(-(d1^2 - d2^2) / 0.125) + (negative term)):
//   v = 0.45: (0.55^2 - 0.45^2) / 0.125 = 0.8, negative term exp(-(1.45^2 - 0.45^2)/0.125) =
//             exp(-15.2) ~ 2.5e-7, so p(still) = 1 / (1 + e^-0.8) = 0.690;
//   v = 0.55: the same with -0.8: p(still) = 1 / (1 + e^0.8) = 0.310.
// Stationary iff p(still) > eta: a larger eta calls more velocities motion.
TEST(SegmentationRules, EtaMovesABorderlineVelocityTheExpectedWay) {
  const Gaussian1d pos{1.0, 0.0625, 1.0 / 3}, still{0.0, 0.0625, 1.0 / 3},
      neg{-1.0, 0.0625, 1.0 / 3};
  const SegmentationModel low = one_joint(pos, still, neg, 0.2);
  const SegmentationModel mid = one_joint(pos, still, neg, 0.5);
  const SegmentationModel high = one_joint(pos, still, neg, 0.8);
  // p(still) = 0.690: above 0.2 and 0.5, below 0.8.
  EXPECT_EQ(classify(low, 0.45), Motion::kStationary);
  EXPECT_EQ(classify(mid, 0.45), Motion::kStationary);
  EXPECT_EQ(classify(high, 0.45), Motion::kPositive);
  // p(still) = 0.310: above 0.2 only.
  EXPECT_EQ(classify(low, 0.55), Motion::kStationary);
  EXPECT_EQ(classify(mid, 0.55), Motion::kPositive);
  EXPECT_EQ(classify(high, 0.55), Motion::kPositive);
  // The model is symmetric: the same on the negative side.
  EXPECT_EQ(classify(low, -0.55), Motion::kStationary);
  EXPECT_EQ(classify(mid, -0.55), Motion::kNegative);
  EXPECT_EQ(classify(high, -0.45), Motion::kNegative);
}

// Where the quadratic bound does not decide, the exact posterior does. Means +1, 0, -1, equal
// weights, every variance s2 = 0.5 / ln 1.5 (so 2 s2 = 1 / ln 1.5 = 2.4663). At v = 0.05:
//   log p2/p1 = (0.95^2 - 0.05^2) / 2.4663 = 0.3649, log p2/p3 = (1.05^2 - 0.05^2) / 2.4663 = 0.4460
//   p(still) = 1 / (1 + e^-0.3649 + e^-0.4460) = 1 / (1 + 0.6943 + 0.6402) = 0.4284.
// Stationary iff p2 > eta, i.e. l2 + log((1-eta)/eta) > log(e^l1 + e^l3). With eta = 0.42 and
// 0.45 the left side exceeds max(l1, l3) = l1 by 0.3649 + 0.3228 = 0.688 and 0.3649 + 0.2007 =
// 0.566, both under ln 2 = 0.693: only the exact log-sum-exp tells 0.4284 > 0.42 from
// 0.4284 < 0.45.
TEST(SegmentationRules, TheExactPosteriorDecidesInsideTheBound) {
  const double s2 = 0.5 / std::log(1.5);
  const Gaussian1d pos{1.0, s2, 1.0 / 3}, still{0.0, s2, 1.0 / 3}, neg{-1.0, s2, 1.0 / 3};
  EXPECT_EQ(classify(one_joint(pos, still, neg, 0.42), 0.05), Motion::kStationary);
  EXPECT_EQ(classify(one_joint(pos, still, neg, 0.45), 0.05), Motion::kPositive);
  EXPECT_EQ(classify(one_joint(pos, still, neg, 0.45), -0.05), Motion::kNegative);
}

// "A velocity beyond the mean of a motion cluster is that motion whatever the Gaussian tails
// say": motion clusters N(+-0.5, 1e-4) (sd 0.01), still N(0, 1). At v = 0.6 the positive
// density is 1/3 * 39.9 * exp(-0.01 / 2e-4) = e^-47.4, the still one 1/3 * 0.399 * exp(-0.18) =
// e^-2.2: the tails alone would say still. The rule says positive.
TEST(SegmentationRules, BeyondAMotionMeanIsThatMotion) {
  const SegmentationModel m =
      one_joint({0.5, 1e-4, 1.0 / 3}, {0.0, 1.0, 1.0 / 3}, {-0.5, 1e-4, 1.0 / 3}, 0.5);
  EXPECT_EQ(classify(m, 0.6), Motion::kPositive);
  EXPECT_EQ(classify(m, 0.5), Motion::kPositive);  // at the mean itself
  EXPECT_EQ(classify(m, -0.6), Motion::kNegative);
  EXPECT_EQ(classify(m, -0.5), Motion::kNegative);
  EXPECT_EQ(classify(m, 0.4), Motion::kStationary);  // inside: the posterior decides (tails)
}

// Per-sample primitive codes: joint j in digit j. Two joints of the model above, joint 0 moving
// positive and joint 1 negative: "13".
TEST(SegmentationRules, PrimitiveDigitsFollowJointOrder) {
  SegmentationModel m =
      one_joint({0.5, 1e-4, 1.0 / 3}, {0.0, 1.0, 1.0 / 3}, {-0.5, 1e-4, 1.0 / 3}, 0.5);
  m.joints.push_back(m.joints[0]);
  const double v[2] = {0.7, -0.7};
  EXPECT_EQ(primitive_to_string(MotionClassifier(m).classify(v), 2), "13");
  Eigen::MatrixXd rows(2, 2);
  rows << 0.7, -0.7, 0.0, 0.7;
  const std::vector<PrimitiveCode> labels = classify_samples(m, rows);
  ASSERT_EQ(labels.size(), 2u);
  EXPECT_EQ(primitive_to_string(labels[0], 2), "13");
  EXPECT_EQ(primitive_to_string(labels[1], 2), "21");
}

struct Runs {
  std::vector<PrimitiveCode> labels;
  std::vector<double> time;
  void add(const char* code, int samples) {
    labels.insert(labels.end(), static_cast<std::size_t>(samples),
                  primitive_from_string(code, 2));
  }
  // 16 Hz: sample i at i / 16 s, exact in binary, so runs of equal length last exactly equally
  // long; min_duration 0.3 s makes runs of 1 to 4 samples (<= 0.25 s) short, 5 (0.3125 s) not.
  std::vector<Segment> segment(double min_duration = 0.3) {
    time.clear();
    for (std::size_t i = 0; i < labels.size(); ++i) time.push_back(static_cast<double>(i) / 16.0);
    const Eigen::MatrixXd pose = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(labels.size()), 4);
    return segment_labels(labels, time, min_duration, 0, pose);
  }
};

std::string describe(const std::vector<Segment>& segs) {
  std::string s;
  for (const Segment& g : segs) {
    s += primitive_to_string(g.primitive, 2) + "[" + std::to_string(g.begin) + "," +
         std::to_string(g.end) + ") ";
  }
  return s;
}

// A short run that agrees equally with both neighbours joins the longer one.
//   "12" x10, "22" x1, "32" x5: "22" agrees with "12" and with "32" on joint 1 only (1 joint
//   each): the longer neighbour, "12" (10 samples), takes it -> 12[0,11) 32[11,16).
//   "12" x5, "22" x1, "32" x10: the same with the longer neighbour after it -> 12[0,5) 32[5,16).
TEST(SegmentationRules, AnEqualAgreementTieGoesToTheLongerNeighbour) {
  Runs a;
  a.add("12", 10);
  a.add("22", 1);
  a.add("32", 5);
  EXPECT_EQ(describe(a.segment()), "12[0,11) 32[11,16) ");
  Runs b;
  b.add("12", 5);
  b.add("22", 1);
  b.add("32", 10);
  EXPECT_EQ(describe(b.segment()), "12[0,5) 32[5,16) ");
}

// Equal agreement and equal length: the earlier neighbour.
//   "12" x5, "22" x1, "32" x5 -> 12[0,6) 32[6,11).
TEST(SegmentationRules, AFullTieGoesToTheEarlierNeighbour) {
  Runs r;
  r.add("12", 5);
  r.add("22", 1);
  r.add("32", 5);
  EXPECT_EQ(describe(r.segment()), "12[0,6) 32[6,11) ");
}

// The shortest short run is merged first.
//   "11" x10, "12" x2, "22" x1, "32" x10.
//   First "22" (1 sample): it agrees with "12" and "32" on joint 1 (tie), "32" is longer (10 vs
//   2) -> "32" x11 from sample 12. Then "12" (2 samples): agrees with "11" on joint 0 and with
//   "32" on joint 1 (tie), "32" is longer (11 vs 10) -> 11[0,10) 32[10,23).
//   (Taking "12" first would give it to "11", the longer of "11" and "22", and end at 12.)
TEST(SegmentationRules, TheShortestShortRunIsMergedFirst) {
  Runs r;
  r.add("11", 10);
  r.add("12", 2);
  r.add("22", 1);
  r.add("32", 10);
  EXPECT_EQ(describe(r.segment()), "11[0,10) 32[10,23) ");
}

// Equally short runs: the earliest first.
//   "11" x10, "12" x1, "22" x1, "32" x10.
//   First "12": ties between "11" (joint 0) and "22" (joint 1), "11" longer -> "11" x11. Then
//   "22": agrees with "11" on no joint and with "32" on joint 1 -> 11[0,11) 32[11,22).
//   (The later one first would give "22" to "32" and then "12" to the longer "32": split at 10.)
TEST(SegmentationRules, EquallyShortRunsAreMergedEarliestFirst) {
  Runs r;
  r.add("11", 10);
  r.add("12", 1);
  r.add("22", 1);
  r.add("32", 10);
  EXPECT_EQ(describe(r.segment()), "11[0,11) 32[11,22) ");
}

// Equal neighbours coalesce once the run between them is gone: "11" x10, "21" x1, "11" x10 is
// one segment of 21 samples, not two of "11".
TEST(SegmentationRules, EqualNeighboursCoalesce) {
  Runs r;
  r.add("11", 10);
  r.add("21", 1);
  r.add("11", 10);
  EXPECT_EQ(describe(r.segment()), "11[0,21) ");
  Runs s;  // the short run at the end joins its only neighbour
  s.add("11", 10);
  s.add("21", 2);
  EXPECT_EQ(describe(s.segment()), "11[0,12) ");
  Runs t;  // and at the start
  t.add("21", 2);
  t.add("11", 10);
  EXPECT_EQ(describe(t.segment()), "11[0,12) ");
}

// A run of exactly min_duration is kept: 5 samples at 16 Hz last 0.3125 s (k samples last k
// periods, the last one too).
TEST(SegmentationRules, ARunOfExactlyTheMinimumDurationIsKept) {
  Runs r;
  r.add("11", 5);
  r.add("21", 5);
  r.add("11", 4);
  r.add("21", 10);
  // "11" x4 (0.25 s) is short: agrees with both "21" on joint 1, the longer (10) takes it, and
  // the two "21" runs coalesce.
  EXPECT_EQ(describe(r.segment(0.3125)), "11[0,5) 21[5,24) ");
}

// Class Gaussians from k-means (section 1) on a joint that moves one way only, at two speeds:
// 60 samples at 0, 70 at 0.3 and 70 at 0.6 rad/s (max velocity 1 rad/s, no noise). k-means
// starts at the 1/6, 1/2, 5/6 quantiles (0, 0.3, 0.6) and keeps them; 0 is stationary; the two
// positive clusters are pooled into one Gaussian: mean (70 * 0.3 + 70 * 0.6) / 140 = 0.45,
// variance E[v^2] - mean^2 = (0.09 + 0.36) / 2 - 0.2025 = 0.0225 (their spread, not the zero
// within-cluster variances), weight 140 / 200 = 0.7. The stationary variance 0 is floored at
// (1e-4 * 1)^2. The negative side was never seen: a
// synthetic Gaussian at -max(2 * 0.05, 4 * 1e-4) = -0.1 rad/s, sd 0.05, weight 1 / 1000.
TEST(SegmentationRules, TwoClustersOnOneSideArePooledIntoOneGaussian) {
  RobotModel robot;
  robot.name = "one";
  JointSpec j;
  j.name = "j0";
  j.min_position = -100.0;
  j.max_position = 100.0;
  j.max_velocity = 1.0;
  robot.joints = {j};
  Demonstration d;
  d.name = "d";
  d.velocity = Eigen::MatrixXd(200, 1);
  for (int i = 0; i < 200; ++i) d.velocity(i, 0) = i < 60 ? 0.0 : i < 130 ? 0.3 : 0.6;
  d.position = Eigen::MatrixXd::Zero(200, 1);
  d.pose = Eigen::MatrixXd::Zero(200, 4);
  for (int i = 0; i < 200; ++i) d.time.push_back(0.04 * i);
  const std::vector<Demonstration> demos{d};
  const SegmentationModel m = fit_segmentation(robot, demos, SegmentationParams{});
  const JointClassModel& c = m.joints[0];
  EXPECT_NEAR(c.classes[0].mean, 0.45, 1e-12);
  EXPECT_NEAR(c.classes[0].variance, 0.0225, 1e-12);
  EXPECT_NEAR(c.classes[0].weight, 0.7, 1e-12);
  EXPECT_FALSE(c.synthetic[0]);
  EXPECT_EQ(c.classes[1].mean, 0.0);
  EXPECT_NEAR(c.classes[1].variance, 1e-8, 1e-20);
  EXPECT_NEAR(c.classes[1].weight, 0.3, 1e-12);
  EXPECT_TRUE(c.synthetic[2]);
  EXPECT_NEAR(c.classes[2].mean, -0.1, 1e-12);
  EXPECT_NEAR(c.classes[2].variance, 0.0025, 1e-12);
  EXPECT_NEAR(c.classes[2].weight, 1e-3, 1e-15);
}

// k-means on an input of one value repeated: every cluster starts at that value and keeps it.
TEST(SegmentationRules, KMeansOfConstantInputKeepsTheValue) {
  const std::vector<double> v(10, 0.25);
  const KMeans1dResult r = kmeans3_1d(v, 50);
  std::size_t total = 0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(r.clusters[k].mean, 0.25);
    total += r.counts[k];
  }
  EXPECT_EQ(total, 10u);
  const KMeans1dResult empty = kmeans3_1d(std::vector<double>{}, 50);
  EXPECT_EQ(empty.counts[0] + empty.counts[1] + empty.counts[2], 0u);
}

}  // namespace
}  // namespace coteach
