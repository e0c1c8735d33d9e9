#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coteach/core/dpmeans.hpp"
#include "coteach/core/dpmirl.hpp"

namespace coteach {
namespace {

TEST(DpMeans, LambdaControlsClusterCount) {
  Eigen::MatrixXd pts(6, 2);
  pts << 0, 0, 0.1, 0, 0, 0.1, 5, 5, 5.1, 5, 5, 5.1;
  const DpMeansResult two = dp_means(pts, 1.0);
  EXPECT_TRUE(two.converged);
  ASSERT_EQ(two.centers.rows(), 2);
  EXPECT_EQ(two.labels[0], two.labels[2]);
  EXPECT_NE(two.labels[0], two.labels[3]);
  EXPECT_NEAR(two.centers(two.labels[3], 0), 5.0333333333, 1e-9);
  // A huge penalty keeps one cluster at the global mean.
  const DpMeansResult one = dp_means(pts, 1e6);
  ASSERT_EQ(one.centers.rows(), 1);
  EXPECT_NEAR(one.centers(0, 0), 2.5333333333, 1e-9);
  // A tiny penalty gives every distinct point its own cluster.
  EXPECT_EQ(dp_means(pts, 1e-6).centers.rows(), 6);
  EXPECT_THROW(dp_means(pts, 0.0), std::invalid_argument);
}

TEST(DpMeans, LambdaIsASquaredDistance) {
  Eigen::MatrixXd pts(2, 1);
  pts << 0.0, 1.0;  // each point is 0.5 from the global mean: squared distance 0.25
  EXPECT_EQ(dp_means(pts, 0.26).centers.rows(), 1);
  EXPECT_EQ(dp_means(pts, 0.24).centers.rows(), 2);
}

TEST(Dpmirl, ObjectFrameIsRadial) {
  // Object at bearing 90 degrees: base-frame +y is the object frame's +x.
  const Eigen::Vector3d obj(0.0, 0.5, 0.1);
  const ObjectState s = to_object_frame(Pose(0.05, 0.6, 0.2, -0.3), obj);
  EXPECT_NEAR(s[0], 0.1, 1e-12);
  EXPECT_NEAR(s[1], -0.05, 1e-12);
  EXPECT_NEAR(s[2], 0.1, 1e-12);
  EXPECT_NEAR(s[3], -0.3, 1e-12);
}

TEST(Dpmirl, ClustersPerNearestObjectAndBuildsGaussians) {
  const std::vector<TaskObject> objects{{"pile", {0.5, 0, 0}}, {"truck", {0, 0.5, 0.1}}};
  std::vector<DpmirlInput> in;
  std::vector<Pose> poses = {
      {0.55, 0.0, 0.02, -1.0}, {0.56, 0.01, 0.02, -1.0}, {0.44, 0.0, 0.03, 0.3},
      {0.45, 0.0, 0.04, 0.3},  {0.0, 0.5, 0.2, 0.3},     {0.01, 0.5, 0.2, 0.32}};
  for (const auto& p : poses) in.push_back({p, objects});
  DpmirlParams params;
  params.lambda = 0.002;
  const DpmirlResult r = dpmirl(in, 2, params);
  ASSERT_EQ(r.subgoals.size(), 3u);
  EXPECT_EQ(r.subgoals[0].object, 0u);
  EXPECT_EQ(r.subgoals[1].object, 0u);
  EXPECT_EQ(r.subgoals[2].object, 1u);
  EXPECT_EQ(r.assignment[0], r.assignment[1]);
  EXPECT_NE(r.assignment[0], r.assignment[2]);
  EXPECT_EQ(r.assignment[4], 2);
  const Subgoal& g = r.subgoals[static_cast<std::size_t>(r.assignment[0])];
  EXPECT_EQ(g.members, 2u);
  EXPECT_NEAR(g.mean[0], 0.055, 1e-12);
  EXPECT_NEAR(g.covariance(0, 0), 0.005 * 0.005 + params.covariance_floor[0], 1e-12);
  // The subgoal's own mean is more likely under it than under the other pile subgoal.
  const Pose at(0.555, 0.005, 0.02, -1.0);
  EXPECT_GT(subgoal_log_likelihood(g, at, objects),
            subgoal_log_likelihood(r.subgoals[static_cast<std::size_t>(r.assignment[2])], at,
                                   objects));
}

TEST(Dpmirl, SubgoalLikelihoodIsAGaussianDensity) {
  Subgoal g;
  g.object = 0;
  g.mean = ObjectState(0.1, 0, 0, 0);
  g.covariance = Eigen::Matrix4d::Identity() * 0.01;
  const std::vector<TaskObject> objects{{"o", {1.0, 0, 0}}};
  const double ll = subgoal_log_likelihood(g, Pose(1.1, 0, 0, 0), objects);
  EXPECT_NEAR(ll, -0.5 * (4 * std::log(0.01) + 4 * std::log(2 * std::numbers::pi)), 1e-9);
}

// Pitch is an angle in (-pi, pi] (forward kinematics' atan2): bucket angles of +3.1 and -3.1 rad
// are 0.083 rad apart, not 6.2 rad.
TEST(DpMeans, PeriodicAxisWrapsDistancesAndMeans) {
  Eigen::MatrixXd pts(2, 1);
  pts << 3.1, -3.1;
  const Eigen::VectorXd period = Eigen::VectorXd::Constant(1, 2 * std::numbers::pi);
  const DpMeansResult r = dp_means(pts, 0.01, 100, period);
  ASSERT_EQ(r.centers.rows(), 1);  // 0.083^2 = 0.0069 < 0.01 from each other
  EXPECT_NEAR(std::abs(r.centers(0, 0)), std::numbers::pi, 1e-12);
  // Without the period they are 6.2 rad apart: two clusters.
  EXPECT_EQ(dp_means(pts, 0.01).centers.rows(), 2);
  // Away from the wrap the periodic mean is the plain mean, to the last bit.
  const std::vector<double> plain{-1.0, -1.25, -0.5};
  EXPECT_EQ(periodic_mean(plain, 2 * std::numbers::pi), (-1.0 - 1.25 - 0.5) / 3.0);
  const std::vector<double> across{3.0, -3.0, 2.9};  // -3.0 = 3.2832 - 2 pi
  EXPECT_NEAR(periodic_mean(across, 2 * std::numbers::pi),
              (3.0 + (2 * std::numbers::pi - 3.0) + 2.9) / 3.0, 1e-12);
  EXPECT_EQ(wrap_periodic(-std::numbers::pi, 2 * std::numbers::pi), std::numbers::pi);
  EXPECT_NEAR(wrap_periodic(-6.2, 2 * std::numbers::pi), 2 * std::numbers::pi - 6.2, 1e-12);
  EXPECT_THROW(dp_means(pts, 0.01, 100, Eigen::VectorXd::Zero(2)), std::invalid_argument);
}

// Segment starts at one position with the bucket at +3.1 and -3.1 rad form one subgoal whose
// mean pitch is pi (an arithmetic mean would give 0, a bucket angle no member had) and whose
// pitch variance is their wrapped spread, (pi - 3.1)^2, plus the floor.
TEST(Dpmirl, PitchEitherSideOfPiIsOneSubgoal) {
  const std::vector<TaskObject> objects{{"pile", {0.5, 0, 0}}};
  const std::vector<DpmirlInput> in{{Pose(0.55, 0.0, 0.02, 3.1), objects},
                                    {Pose(0.55, 0.0, 0.02, -3.1), objects}};
  for (const double lambda : {0.01, 1.0}) {
    DpmirlParams params;  // pitch weight 0.1 m/rad: 0.0083 m apart, squared 6.9e-5
    params.lambda = lambda;
    const DpmirlResult r = dpmirl(in, 1, params);
    ASSERT_EQ(r.subgoals.size(), 1u) << "lambda " << lambda;
    const Subgoal& g = r.subgoals[0];
    EXPECT_EQ(g.members, 2u);
    EXPECT_NEAR(std::abs(g.mean[3]), std::numbers::pi, 1e-12) << "lambda " << lambda;
    EXPECT_NEAR(g.mean[0], 0.05, 1e-12);
    const double spread = std::numbers::pi - 3.1;  // 0.0416 rad
    EXPECT_NEAR(g.covariance(3, 3), spread * spread + params.covariance_floor[3], 1e-12);
    EXPECT_NEAR(g.covariance(0, 3), 0.0, 1e-12);
  }
}

// The likelihood takes the pitch difference wrapped: a pose at -3.1 rad under a subgoal at
// +3.1 rad is 2 pi - 6.2 = 0.0832 rad off, not 6.2 rad.
TEST(Dpmirl, SubgoalLikelihoodWrapsPitch) {
  Subgoal g;
  g.object = 0;
  g.mean = ObjectState(0.1, 0, 0, 3.1);
  g.covariance = Eigen::Matrix4d::Identity() * 0.01;
  const std::vector<TaskObject> objects{{"o", {1.0, 0, 0}}};
  const double d = 2 * std::numbers::pi - 6.2;
  const double ll = subgoal_log_likelihood(g, Pose(1.1, 0, 0, -3.1), objects);
  EXPECT_NEAR(ll, -0.5 * (d * d / 0.01 + 4 * std::log(0.01) + 4 * std::log(2 * std::numbers::pi)),
              1e-9);
}

}  // namespace
}  // namespace coteach
