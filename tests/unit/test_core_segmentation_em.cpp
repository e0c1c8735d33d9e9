// The EM refinement of the class Gaussians (ClassFit::kEm, docs/algorithms.md §1) on small
// hand-made velocity sets whose k-means partition is worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core_fixtures.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/segmentation.hpp"

namespace coteach {
namespace {

// 600 stationary samples: -0.02, 0, +0.02 (200 each; mean 0, sd sqrt(0.0008/3) = 0.01633, the
// "sensor noise"); a positive motion spread evenly over 0.20, 0.21, ..., 1.00 (81 speeds x 4 =
// 324 samples: ramps and slow strokes included, mean 0.6, sd sqrt(1e-4 (81^2 - 1) / 12) = 0.2338)
// and its mirror image. 1248 values.
std::vector<double> slow_motion_values() {
  std::vector<double> v;
  for (const double x : {-0.02, 0.0, 0.02}) v.insert(v.end(), 200, x);
  for (int sign : {+1, -1}) {
    for (int i = 0; i <= 80; ++i) v.insert(v.end(), 4, sign * (0.20 + 0.01 * i));
  }
  return v;
}

// The values as one recording of a one-joint robot.
Demonstration one_joint_demo(const RobotModel& robot, const std::vector<double>& v) {
  Eigen::MatrixXd vel(static_cast<Eigen::Index>(v.size()), 1);
  for (std::size_t i = 0; i < v.size(); ++i) vel(static_cast<Eigen::Index>(i), 0) = v[i];
  return test::demo_from_velocity(robot, vel);
}

// k-means' fixed point, by hand: by symmetry the stationary mean is 0 and the boundary to the
// positive cluster lies at b = m+ / 2, where m+ is the mean of the speeds above b; speeds are
// uniform on [0.2, 1], so m+ = (b + 1) / 2 and b = 1/3. The speeds 0.20 ... 0.33 (14 x 4 = 56
// samples a side) fall into the stationary cluster: 712 samples, m+ = mean(0.34 ... 1.00) = 0.67
// (268 samples a side), and the stationary variance is
//   (400 * 0.02^2 + 2 * 4 * sum_{x=0.20..0.33} x^2) / 712 = (0.16 + 8 * 1.0059) / 712 = 0.011527,
// sd 0.1074: six and a half times the noise. That is the misassignment EM corrects.
TEST(EmMixture1d, KMeansGivesSlowMotionToTheStationaryCluster) {
  const std::vector<double> v = slow_motion_values();
  const KMeans1dResult km = kmeans3_1d(v, 200);
  EXPECT_EQ(km.counts[0], 268u);
  EXPECT_EQ(km.counts[1], 712u);
  EXPECT_EQ(km.counts[2], 268u);
  EXPECT_NEAR(km.clusters[1].mean, 0.0, 1e-12);
  EXPECT_NEAR(km.clusters[2].mean, 0.67, 1e-12);
  EXPECT_NEAR(km.clusters[1].variance, 0.011527, 1e-6);
}

// EM from that start: the motion components, broad (sd ~0.23), put a density of about
// 0.26 / (0.234 sqrt(2 pi)) exp(-0.5 (0.6 / 0.234)^2) = 0.0165 per side at v = 0, against
// 0.48 / (0.0163 sqrt(2 pi)) = 11.7 of the stationary one: the noise samples stay stationary
// (responsibility > 99.5 %) and the slow speeds, 12 noise sds out, go to the motions. So the
// maximum-likelihood mixture has a stationary component of the noise: weight just below
// 600 / 1248 = 0.4808 and sd just below 0.01633 (the motion tails take a few tenths of a percent
// of the noise samples, most of them at +-0.02), and motion components near the whole motion's
// mean +-0.6 and sd 0.234 (a Gaussian is not uniform, hence the loose bounds).
TEST(EmMixture1d, EmGivesTheSlowSamplesBackToTheMotion) {
  const std::vector<double> v = slow_motion_values();
  const KMeans1dResult km = kmeans3_1d(v, 200);
  const Mixture1dResult em = em_mixture3_1d(v, km, 1e-8, 500);
  EXPECT_TRUE(em.converged);
  EXPECT_GT(em.iterations, 1);
  EXPECT_LT(em.iterations, 500);
  const Gaussian1d& stat = em.components[1];
  EXPECT_NEAR(stat.mean, 0.0, 1e-6);
  EXPECT_LT(std::sqrt(stat.variance), 0.01633);
  EXPECT_GT(std::sqrt(stat.variance), 0.0160);
  EXPECT_LT(stat.weight, 0.4808);
  EXPECT_GT(stat.weight, 0.47);
  EXPECT_NEAR(em.components[2].mean, 0.6, 0.02);
  EXPECT_NEAR(em.components[0].mean, -0.6, 0.02);
  EXPECT_NEAR(std::sqrt(em.components[2].variance), 0.234, 0.02);
  double total = 0.0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(em.counts[k], em.components[k].weight * static_cast<double>(v.size()), 1e-9);
    total += em.components[k].weight;
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
}

// The same data as a recording of one joint (max velocity 1, so the motion floor is 0.05 rad/s):
// a slow sample of 0.25 rad/s is stationary under the k-means classes (15 noise sds inside the
// 0.107-wide stationary Gaussian, posterior > 0.5) and positive under EM's; a noise sample stays
// stationary under both; 0.9 is positive under both.
TEST(EmMixture1d, FitSegmentationWithEmClassifiesSlowMotionAsMotion) {
  const RobotModel robot = test::planar_robot(1);
  const std::vector<double> v = slow_motion_values();
  const std::vector<Demonstration> demos{one_joint_demo(robot, v)};
  SegmentationParams kp;
  kp.class_fit = ClassFit::kKMeans;
  SegmentationParams ep;
  ep.class_fit = ClassFit::kEm;
  const SegmentationModel km = fit_segmentation(robot, demos, kp);
  const SegmentationModel em = fit_segmentation(robot, demos, ep);
  EXPECT_EQ(km.joints[0].em_iterations, 0);
  EXPECT_GT(em.joints[0].em_iterations, 0);
  EXPECT_TRUE(em.joints[0].em_converged);
  EXPECT_EQ(em.joints[0].iterations, km.joints[0].iterations);  // the same k-means start
  EXPECT_LT(std::sqrt(em.joints[0].classes[1].variance), 0.0175);
  EXPECT_GT(std::sqrt(km.joints[0].classes[1].variance), 0.1);
  const MotionClassifier kc(km), ec(em);
  EXPECT_EQ(kc.classify(0, 0.25), Motion::kStationary);
  EXPECT_EQ(ec.classify(0, 0.25), Motion::kPositive);
  EXPECT_EQ(ec.classify(0, -0.25), Motion::kNegative);
  EXPECT_EQ(kc.classify(0, 0.02), Motion::kStationary);
  EXPECT_EQ(ec.classify(0, 0.02), Motion::kStationary);
  EXPECT_EQ(kc.classify(0, 0.9), Motion::kPositive);
  EXPECT_EQ(ec.classify(0, 0.9), Motion::kPositive);
}

// The cap is a documented stop: max_iterations EM steps, converged false, the last iterate
// (every component still holding samples); a cap below 1 is an error.
TEST(EmMixture1d, IterationCapStopsWithTheLastIterate) {
  const std::vector<double> v = slow_motion_values();
  const KMeans1dResult km = kmeans3_1d(v, 200);
  const Mixture1dResult one = em_mixture3_1d(v, km, 1e-8, 1);
  EXPECT_FALSE(one.converged);
  EXPECT_EQ(one.iterations, 1);
  for (int k = 0; k < 3; ++k) EXPECT_GE(one.counts[k], 1.0);
  // One EM step from k-means already narrows the stationary component (the slow samples' 
  // responsibilities move to the motions) but has not reached the fixed point.
  const Mixture1dResult full = em_mixture3_1d(v, km, 1e-8, 500);
  EXPECT_LT(one.components[1].variance, km.clusters[1].variance);
  EXPECT_GT(one.components[1].variance, full.components[1].variance);
  EXPECT_THROW(em_mixture3_1d(v, km, 1e-8, 0), std::invalid_argument);
  EXPECT_THROW(em_mixture3_1d(v, km, 0.0, 10), std::invalid_argument);

  // Through fit_segmentation: the cap is max_iterations and the joint reports the stop.
  const RobotModel robot = test::planar_robot(1);
  const std::vector<Demonstration> demos{one_joint_demo(robot, v)};
  SegmentationParams p;
  p.class_fit = ClassFit::kEm;
  p.max_iterations = km.iterations;  // just enough for k-means; EM needs more (full.iterations)
  ASSERT_GT(full.iterations, km.iterations);
  const SegmentationModel m = fit_segmentation(robot, demos, p);
  EXPECT_EQ(m.joints[0].em_iterations, km.iterations);
  EXPECT_FALSE(m.joints[0].em_converged);
}

// A start whose third component lies far from every value (mean 3, sd 0.1, all values within
// 0.02 of 0): its responsibilities sum to ~e^-400, less than one sample, so EM stops before
// emptying it and returns the start unchanged (variances floored), converged false.
TEST(EmMixture1d, NeverEmptiesAComponent) {
  std::vector<double> v;
  for (const double x : {-0.02, 0.0, 0.02}) v.insert(v.end(), 100, x);
  KMeans1dResult start;
  start.clusters = {Gaussian1d{-0.01, 1e-4, 0.4}, Gaussian1d{0.01, 1e-4, 0.4},
                    Gaussian1d{3.0, 0.01, 0.2}};
  start.counts = {120, 120, 60};
  const Mixture1dResult em = em_mixture3_1d(v, start, 1e-8, 100);
  EXPECT_FALSE(em.converged);
  EXPECT_EQ(em.iterations, 0);
  EXPECT_EQ(em.components[2].mean, 3.0);
  EXPECT_EQ(em.counts[2], 60.0);
}

// Deterministic: the same values give the same bits, and a single-cluster start (k-means found
// one cluster with data) is returned as the maximum-likelihood Gaussian it already is.
TEST(EmMixture1d, DeterministicAndTrivialCases) {
  const std::vector<double> v = slow_motion_values();
  const KMeans1dResult km = kmeans3_1d(v, 200);
  const Mixture1dResult a = em_mixture3_1d(v, km, 1e-8, 500);
  const Mixture1dResult b = em_mixture3_1d(v, km, 1e-8, 500);
  EXPECT_EQ(a.iterations, b.iterations);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.components[k].mean, b.components[k].mean);
    EXPECT_EQ(a.components[k].variance, b.components[k].variance);
    EXPECT_EQ(a.components[k].weight, b.components[k].weight);
  }
  KMeans1dResult one;
  one.clusters = {Gaussian1d{0.0, 1.0, 0.0}, Gaussian1d{0.5, 0.0, 1.0}, Gaussian1d{0.0, 1.0, 0.0}};
  one.counts = {0, 4, 0};
  const std::vector<double> same(4, 0.5);
  const Mixture1dResult r = em_mixture3_1d(same, one, 1e-6, 10);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.components[1].mean, 0.5);
  EXPECT_EQ(r.components[1].variance, 1e-6);  // floored
}

// The direction rule: with a narrow fast positive class (0.8, sd 0.02) and a wide negative one
// (-0.3, sd 0.2), v = +0.1 is not stationary (10 sds of the 0.01-wide stationary class) and is
// far more probable under the negative class (z = 2) than the positive (z = 35): the k-means rule
// says negative, the EM rule the velocity's sign, positive. v = -0.1 is negative under both.
TEST(EmMixture1d, MovingDirectionIsTheVelocitySignUnderEm) {
  SegmentationModel m;
  JointClassModel j;
  j.classes = {Gaussian1d{0.8, 4e-4, 0.2}, Gaussian1d{0.0, 1e-4, 0.5},
               Gaussian1d{-0.3, 0.04, 0.3}};
  m.joints = {j};
  const MotionClassifier k(m);
  m.params.class_fit = ClassFit::kEm;
  const MotionClassifier e(m);
  EXPECT_EQ(k.classify(0, 0.1), Motion::kNegative);
  EXPECT_EQ(e.classify(0, 0.1), Motion::kPositive);
  EXPECT_EQ(k.classify(0, -0.1), Motion::kNegative);
  EXPECT_EQ(e.classify(0, -0.1), Motion::kNegative);
  EXPECT_EQ(e.classify(0, 0.001), Motion::kStationary);
  EXPECT_STREQ(class_fit_name(ClassFit::kEm), "em");
  EXPECT_STREQ(class_fit_name(ClassFit::kKMeans), "kmeans");
}

// ClassFit::kAuto (the training default): EM when the hard partition widened a joint's
// stationary class more than twice over the mixture's. On the slow-motion set k-means'
// stationary sd is 0.1074 and EM's just below 0.01633 (tests above): ratio about 6.6.
TEST(ClassFitAuto, ChoosesEmWhenKMeansWidensTheStationaryClass) {
  const RobotModel robot = test::planar_robot(1);
  const std::vector<double> v = slow_motion_values();
  const std::vector<Demonstration> demos{one_joint_demo(robot, v)};
  SegmentationParams ap;
  ap.class_fit = ClassFit::kAuto;
  SegmentationParams ep;
  ep.class_fit = ClassFit::kEm;
  const SegmentationModel a = fit_segmentation(robot, demos, ap);
  const SegmentationModel e = fit_segmentation(robot, demos, ep);
  EXPECT_EQ(a.params.class_fit, ClassFit::kEm);
  EXPECT_GT(a.stationary_width_ratio, 6.5);
  EXPECT_LT(a.stationary_width_ratio, 6.8);
  EXPECT_EQ(a.joints[0].classes[1].variance, e.joints[0].classes[1].variance);
  EXPECT_EQ(a.joints[0].classes[0].mean, e.joints[0].classes[0].mean);
  const std::string why = describe_class_fit(a, ClassFit::kAuto);
  EXPECT_EQ(why.rfind("em (auto: widest k-means stationary class 6.", 0), 0u) << why;
  EXPECT_NE(why.find("x the mixture's, over 2)"), std::string::npos) << why;
  EXPECT_EQ(describe_class_fit(e, ClassFit::kEm), "em");
}

// Crisp strokes: noise -0.02 / 0 / +0.02 and motions at 0.55 ... 0.65 a side. The k-means
// partition separates them exactly, so its stationary class is the noise (sd 0.01633) and EM
// has nothing to give back: ratio about 1, and auto keeps the k-means classes.
TEST(ClassFitAuto, KeepsKMeansWhenThePartitionIsClean) {
  const RobotModel robot = test::planar_robot(1);
  std::vector<double> v;
  for (const double x : {-0.02, 0.0, 0.02}) v.insert(v.end(), 200, x);
  for (int sign : {+1, -1}) {
    for (int i = 0; i <= 10; ++i) v.insert(v.end(), 20, sign * (0.55 + 0.01 * i));
  }
  const std::vector<Demonstration> demos{one_joint_demo(robot, v)};
  SegmentationParams ap;
  ap.class_fit = ClassFit::kAuto;
  SegmentationParams kp;
  kp.class_fit = ClassFit::kKMeans;
  const SegmentationModel a = fit_segmentation(robot, demos, ap);
  const SegmentationModel k = fit_segmentation(robot, demos, kp);
  EXPECT_EQ(a.params.class_fit, ClassFit::kKMeans);
  EXPECT_GT(a.stationary_width_ratio, 0.9);
  EXPECT_LT(a.stationary_width_ratio, 1.1);
  EXPECT_NEAR(std::sqrt(k.joints[0].classes[1].variance), 0.01633, 1e-4);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(a.joints[0].classes[c].mean, k.joints[0].classes[c].mean);
    EXPECT_EQ(a.joints[0].classes[c].variance, k.joints[0].classes[c].variance);
  }
  EXPECT_EQ(a.joints[0].em_iterations, 0);  // the chosen model is k-means'
  EXPECT_EQ(k.stationary_width_ratio, 0.0);  // k-means alone fits no mixture
}

// A model must say which rule classifies with it: an unresolved one is refused.
TEST(ClassFitAuto, AnUnresolvedModelIsRefused) {
  SegmentationModel m;
  m.params.class_fit = ClassFit::kAuto;
  m.joints.resize(1);
  EXPECT_THROW(MotionClassifier{m}, std::invalid_argument);
  EXPECT_STREQ(class_fit_name(ClassFit::kAuto), "auto");
  EXPECT_EQ(PolicyParams{}.segmentation.class_fit, ClassFit::kAuto);
  EXPECT_EQ(SegmentationParams{}.class_fit, ClassFit::kKMeans);
}

}  // namespace
}  // namespace coteach
