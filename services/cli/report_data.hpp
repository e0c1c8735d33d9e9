#pragma once
// What `coteach report` shows, as pure data (no files, no programs, no clock): the series and
// primitive bands of each demonstration, the velocity histograms with the fitted class Gaussians
// and the classifier's decision boundaries, the segment start states in the object frames with
// each subgoal's 2-sigma ellipse, the subgoal transition graph and the tables. The gnuplot
// scripts, the dot graph and the HTML are made from these by report_render.hpp.
//
// Units: time [s], joint positions [rad], joint velocities [rad/s], positions [m], pitch [rad].
#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/evaluation.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/segmentation.hpp"

namespace coteach::report {

inline constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

/// Colour ("#rrggbb") of primitive `index` of a policy; the all-stationary primitive is grey
/// and kNone (a primitive the policy does not know) dark grey.
std::string primitive_colour(std::size_t index, PrimitiveCode code, std::size_t dof);
/// Colour ("#rrggbb") of subgoal `index` (a fixed palette of 12, repeated).
std::string subgoal_colour(std::size_t index);

/// A stretch of time with one segment primitive.
struct Band {
  double start = 0.0;             ///< [s]
  double end = 0.0;               ///< [s]
  std::size_t primitive = kNone;  ///< index into InstructionPolicy::primitives, kNone if unknown
};

/// One trajectory figure: which samples to draw, the bands behind them and the axis limits.
struct TrajectoryPlot {
  std::string demo;
  double t_begin = 0.0, t_end = 0.0;  ///< [s] time window shown
  std::size_t stride = 1;             ///< every stride-th sample of the window is drawn
  std::vector<std::size_t> rows;      ///< sample indices drawn
  std::vector<Band> bands;            ///< segments clipped to the window
  std::size_t segments = 0;           ///< segments overlapping the window
};

/// The samples of demo in [t_begin, t_end] (every ceil(n / max_points)-th, so at most about
/// max_points) and its segments clipped to the window, primitives matched to the policy's.
TrajectoryPlot trajectory_plot(const Demonstration& demo, const std::vector<Segment>& segments,
                               const InstructionPolicy& policy, double t_begin, double t_end,
                               std::size_t max_points);

/// Where the classifier of one joint changes its answer as the velocity grows.
struct DecisionBoundary {
  double velocity = 0.0;  ///< [rad/s]
  Motion below = Motion::kStationary;  ///< class just below the boundary
  Motion above = Motion::kStationary;  ///< class just above it
};

/// Every change of MotionClassifier::classify(joint, v) for v in [lo, hi]: a grid of `grid`
/// steps, each change refined by bisection to 1e-9 of the range. Ascending.
std::vector<DecisionBoundary> decision_boundaries(const MotionClassifier& classifier,
                                                  std::size_t joint, double lo, double hi,
                                                  std::size_t grid = 2000);

struct JointHistogram {
  std::string joint;
  std::size_t samples = 0;      ///< pooled velocities of every demo
  std::size_t outside = 0;      ///< of them outside [lo, hi] (not drawn)
  double lo = 0.0, hi = 0.0;    ///< [rad/s] range drawn
  double bin_width = 0.0;       ///< [rad/s]
  std::vector<double> density;  ///< per bin: count / (samples * bin_width) [s/rad]
  std::vector<double> grid;     ///< [rad/s] where the curves are evaluated
  /// Per class (0 positive, 1 stationary, 2 negative): weight * N(v | mean, variance) on grid,
  /// so that the three curves add up to the fitted mixture [s/rad].
  std::array<std::vector<double>, 3> component;
  std::array<Gaussian1d, 3> classes;
  std::array<bool, 3> synthetic = {false, false, false};
  std::vector<DecisionBoundary> boundaries;  ///< inside [lo, hi]
};

/// Histogram of one joint's pooled velocities with the model's class Gaussians and decision
/// boundaries. The range is the 0.1 % to 99.9 % quantiles widened by 5 % (so a few outliers do
/// not squeeze the picture), then widened to take in every class mean.
JointHistogram joint_histogram(const SegmentationModel& model, std::size_t joint,
                               const std::string& joint_name,
                               std::span<const Demonstration> demos, std::size_t bins = 120);

/// A segment's start state in the frame of its subgoal's object.
struct StartPoint {
  std::size_t demo = 0;
  std::size_t object = 0;   ///< index into the policy's object names
  std::size_t subgoal = 0;  ///< index into the policy's subgoals
  ObjectState state = ObjectState::Zero();
};

/// The subgoal of a segment start pose, the way DPMIRL assigns it: the nearest object, then the
/// nearest of that object's subgoal means in the DP-means metric (pitch scaled by the policy's
/// pitch weight, pitch differences wrapped). kNone when the object has no subgoal. objects in
/// the policy's order.
std::size_t assign_subgoal(const InstructionPolicy& policy, const Pose& pose,
                           std::span<const TaskObject> objects);

/// Closed curve (n + 1 points, the last equal to the first) of mean + k sigma of the 2-D
/// Gaussian with covariance cov, along its principal axes.
std::vector<Eigen::Vector2d> sigma_ellipse(const Eigen::Vector2d& mean,
                                           const Eigen::Matrix2d& cov, double k = 2.0,
                                           int n = 72);

/// The task space as drawn: per object, in that object's frame (docs/report.md).
struct ObjectView {
  std::string object;
  std::vector<StartPoint> points;    ///< segment starts assigned to this object's subgoals
  std::vector<std::size_t> subgoals; ///< the policy's subgoals of this object
  /// Per demo: the robot base and the other objects, in this object's frame.
  std::vector<ObjectState> robot_bases;
  std::vector<std::pair<std::string, ObjectState>> others;
};

/// Segment start states of every demo (objects in the policy's order, segments per demo).
std::vector<ObjectView> object_views(const InstructionPolicy& policy,
                                     std::span<const Demonstration> demos,
                                     const std::vector<std::vector<Segment>>& segments);

/// An edge of the subgoal transition graph Pi: observed transitions only.
struct GraphEdge {
  std::size_t from = 0, to = 0;
  double count = 0.0;        ///< consecutive distinct subgoals in training
  double probability = 0.0;  ///< smoothed Pi(from, to)
};
std::vector<GraphEdge> subgoal_graph_edges(const InstructionPolicy& policy);

/// A primitive transition under one subgoal: "arriving with prev, the experts switched to next".
struct PrimitiveTransition {
  std::size_t prev = 0, next = 0;  ///< indices into the policy's primitives
  double count = 0.0;
  double probability = 0.0;  ///< smoothed pi(X_k)[prev][next]
};
/// The `n` most frequent observed transitions under subgoal k (count descending, then
/// probability descending, then prev, next ascending).
std::vector<PrimitiveTransition> top_primitive_transitions(const InstructionPolicy& policy,
                                                           std::size_t k, std::size_t n = 3);

/// Per-joint operator words of the robot (the display's, make_layout: the description's
/// actions, "<joint> positive" where it has none): [joint][0] positive, [joint][1] negative.
std::vector<std::array<std::string, 2>> joint_words(const RobotModel& robot);

/// theta of a primitive in operator words: "boom up 0.42 rad/s, arm in 0.40 rad/s" (the mean
/// speed of each joint the primitive moves, 2 decimals), "hold still" when it moves none.
std::string theta_words(const PrimitiveInfo& info, std::size_t dof,
                        const std::vector<std::array<std::string, 2>>& words);

/// The primitive in operator words ("boom up, arm in"; "hold still"): display::primitive_words.
std::string primitive_words(const RobotModel& robot, PrimitiveCode code);

}  // namespace coteach::report
