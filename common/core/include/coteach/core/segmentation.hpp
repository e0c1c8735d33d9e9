#pragma once
// Action-primitive segmentation (paper section III.A-B): per joint, k-means (k = 3) on the pooled
// joint velocities (optionally refined to the maximum-likelihood mixture by EM), one Gaussian per
// class, per-sample classification with threshold eta, and maximal runs of equal primitives with
// short runs merged away.
#include <Eigen/Core>
#include <array>
#include <span>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/primitive.hpp"
#include "coteach/core/robot.hpp"

namespace coteach {

/// [s] Timestamps carry rounding (t[i+2] - t[i] of a 25 Hz recording is 0.08 +- 1e-17): a run
/// counts as lasting min_duration when it falls short of it by less than this. The one tolerance
/// for the offline merge and the live debounce, so both keep the same runs.
inline constexpr double kDurationTolerance = 1e-6;

/// Samples a live run needs to last min_duration [s] at the given sample period [s] (a run of k
/// samples lasts k periods), at least 1.
int min_duration_samples(double min_duration, double sample_period);

/// How the three class Gaussians of a joint are fitted (docs/algorithms.md §1).
enum class ClassFit {
  kKMeans,  ///< one Gaussian per k-means cluster (hard partition)
  kEm,      ///< the k-means fit refined by EM to the maximum-likelihood 3-component mixture
  /// Training only: EM when the hard partition widened some joint's stationary class more than
  /// kAutoWidthRatio times over the mixture's, else k-means. fit_segmentation resolves it, so a
  /// fitted model (and a policy file) always names kmeans or em.
  kAuto,
};

/// ClassFit::kAuto's rule: k-means stationary sd / EM stationary sd, largest over the joints.
inline constexpr double kAutoWidthRatio = 2.0;

/// "kmeans" / "em" / "auto" (the YAML spelling).
const char* class_fit_name(ClassFit fit);

struct SegmentationParams {
  /// Stationary when the posterior p(r_j = 2 | v) exceeds eta (0 < eta < 1).
  double eta = 0.5;
  /// [s] runs shorter than this are merged into a neighbour (chatter suppression); 0 disables.
  double min_duration = 0.08;
  /// A motion cluster whose mean speed is below this fraction of the joint's max velocity is not
  /// a motion: the joint is treated as never moving that way (see docs/algorithms.md).
  double min_motion_fraction = 0.05;
  /// Lloyd passes cap per joint; with ClassFit::kEm also the EM iterations cap per joint.
  int max_iterations = 200;
  /// kKMeans here, so that a model built by hand is what it was before kAuto existed; the
  /// training default (PolicyParams) is kAuto.
  ClassFit class_fit = ClassFit::kKMeans;
};

struct Gaussian1d {
  double mean = 0.0;      ///< [rad/s]
  double variance = 1.0;  ///< [(rad/s)^2], > 0
  double weight = 0.0;    ///< prior: fraction of pooled samples in the cluster
};

/// Class Gaussians of one joint, indexed by Motion - 1 (0 positive, 1 stationary, 2 negative).
struct JointClassModel {
  std::array<Gaussian1d, 3> classes;
  /// True when that motion cluster was not observed (never moved that way): a synthetic
  /// Gaussian stands in for it so live motion that way is still recognised.
  std::array<bool, 3> synthetic = {false, false, false};
  int iterations = 0;  ///< Lloyd iterations k-means took
  /// EM iterations (ClassFit::kEm; 0 for k-means) and how EM stopped. Not serialised: the
  /// class Gaussians are the model, these only report the fit.
  int em_iterations = 0;
  bool em_converged = true;
};

struct SegmentationModel {
  /// As fitted: class_fit is kKMeans or kEm (kAuto resolved).
  SegmentationParams params;
  std::vector<JointClassModel> joints;
  /// Largest k-means / EM stationary sd ratio over the joints when both were fitted (class_fit
  /// kAuto or kEm), else 0. Not serialised: it reports why kAuto chose.
  double stationary_width_ratio = 0.0;

  std::size_t dof() const { return joints.size(); }
};

/// The per-sample rule of a SegmentationModel with its constants (log weights, normalisers,
/// log-odds of eta) computed once: no logarithm per sample, no allocation. Immutable after
/// construction, so one instance may be shared by threads.
class MotionClassifier {
 public:
  explicit MotionClassifier(const SegmentationModel& model);
  Motion classify(std::size_t joint, double v) const;
  PrimitiveCode classify(const double* velocity) const;
  std::size_t dof() const { return joints_.size(); }

 private:
  struct Joint {
    std::array<double, 3> mean;
    std::array<double, 3> offset;  // log weight - log sqrt(2 pi variance)
    std::array<double, 3> inv_2var;
  };
  std::vector<Joint> joints_;
  double log_odds_ = 0.0;  // log((1 - eta) / eta)
  // ClassFit::kEm: a moving joint's direction is the sign of its velocity; k-means: the more
  // probable motion class.
  bool direction_by_sign_ = false;
};

/// 1-D k-means with k = 3, deterministic initialisation at the 1/6, 1/2 and 5/6 quantiles.
/// Returns the three clusters sorted by mean (ascending) and the iteration count.
struct KMeans1dResult {
  std::array<Gaussian1d, 3> clusters;  ///< ascending means; weight = fraction of samples
  std::array<std::size_t, 3> counts{};
  int iterations = 0;
};
/// Throws std::runtime_error when the full data reaches no Lloyd fixed point within
/// max_iterations passes (the subsample warm start has its own budget per level), and
/// std::invalid_argument when max_iterations < 1: it never returns an unfinished partition.
KMeans1dResult kmeans3_1d(std::span<const double> values, int max_iterations);

/// Three 1-D Gaussian components (ascending means) with their effective sample counts.
struct Mixture1dResult {
  std::array<Gaussian1d, 3> components;  ///< weight = mixing proportion
  std::array<double, 3> counts{};        ///< effective samples: n * weight
  int iterations = 0;                    ///< EM iterations run
  /// True when the log-likelihood gain of the last iteration fell below the tolerance. False:
  /// stopped at max_iterations, or because a component would have held less than one sample;
  /// either way the returned iterate is the last one with every component holding at least one
  /// sample (EM never lowers the likelihood, so it is at least as likely as the start).
  bool converged = false;
};

/// Maximum-likelihood 3-component Gaussian mixture by EM, started from `start` (a k-means fit
/// on the same values). Deterministic (fixed summation order); variances floored at
/// `variance_floor` (> 0) in every M-step. Stops when the mean log-likelihood per sample gains
/// less than 1e-10 nats, or after max_iterations (>= 1, else std::invalid_argument), or before a
/// component would hold less than one sample (see Mixture1dResult::converged). Components with
/// no k-means sample at the start are kept as they are (count 0) and take no part in EM.
Mixture1dResult em_mixture3_1d(std::span<const double> values, const KMeans1dResult& start,
                               double variance_floor, int max_iterations);

/// Fits the per-joint class model on the velocities of all demonstrations, pooled per joint.
SegmentationModel fit_segmentation(const RobotModel& robot, std::span<const Demonstration> demos,
                                   const SegmentationParams& params);

/// One line for logs: the fit a model was made with and, when `asked` was kAuto, why, e.g.
/// "em (auto: k-means stationary class 5.73x the mixture's on some joint, over 2)".
std::string describe_class_fit(const SegmentationModel& model, ClassFit asked);

/// Per-sample primitives (T entries) of one demonstration's velocities (T x n) [rad/s].
std::vector<PrimitiveCode> classify_samples(const SegmentationModel& model,
                                            const Eigen::MatrixXd& velocity);

/// A run of equal primitives: samples [begin, end), with the pose where it starts.
struct Segment {
  std::size_t demo = 0;      ///< index of the demonstration in the dataset
  std::size_t begin = 0;     ///< first sample index
  std::size_t end = 0;       ///< one past the last sample index
  double start_time = 0.0;   ///< [s] time of sample `begin`
  double end_time = 0.0;     ///< [s] time of sample `end` (next segment's start), or last sample
  PrimitiveCode primitive = 0;
  Pose start_pose = Pose::Zero();  ///< end-effector pose at `begin`
  /// Joint positions at `begin` [rad], one per joint; empty when not known.
  Eigen::VectorXd start_position;
};

/// Maximal runs of equal labels, then runs shorter than min_duration [s] merged away: the
/// shortest short run first (earliest on ties) joins the neighbour whose primitive agrees on more
/// joints (on ties the longer neighbour, then the earlier one); equal neighbours then coalesce.
std::vector<Segment> segment_labels(const std::vector<PrimitiveCode>& labels,
                                    const std::vector<double>& time, double min_duration,
                                    std::size_t demo_index, const Eigen::MatrixXd& pose);

/// Labels rewritten so that each sample carries its segment's primitive.
std::vector<PrimitiveCode> labels_from_segments(const std::vector<Segment>& segments,
                                                std::size_t size);

/// Full segmentation of a dataset with an already fitted model.
std::vector<Segment> segment_demo(const SegmentationModel& model, const Demonstration& demo,
                                  std::size_t demo_index);

}  // namespace coteach
