#pragma once
// Instruction policy (paper section III.D): subgoal transitions Pi, per-subgoal primitive
// transitions pi(X), and a Gaussian over actuator velocities per primitive theta.
#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "coteach/core/bnirl.hpp"
#include "coteach/core/demonstration.hpp"
#include "coteach/core/dpmirl.hpp"
#include "coteach/core/primitive.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/core/segmentation.hpp"

namespace coteach {

/// Run-time guidance (docs/algorithms.md, section 4): how the goal-directed instruction moves
/// from target to target. Read by the Instructor only; training ignores it.
struct GuidanceParams {
  /// The target subgoal is reached inside this squared Mahalanobis radius of its Gaussian: 3.36,
  /// the median of a 4-D Gaussian (chi-square, 4 dof), i.e. as close as the median expert.
  double arrive_mahalanobis2 = 3.36;
  /// A timed instruction (a hold, a move the experts make without leaving the subgoal) applies
  /// only while the pose stays inside this squared Mahalanobis radius of its subgoal: 13.28, the
  /// 99 % quantile of a 4-D Gaussian, where nearly all the experts' own states there lie.
  /// Outside it, the experts' data for "inside the subgoal" no longer describes the state.
  double stay_mahalanobis2 = 13.28;
  /// [s] Within this predicted time of arrival, or within the operator's measured reaction time
  /// where that is shorter, the instructed speed ramps down linearly...
  double approach_time = 0.3;
  /// ...but never below this fraction of theta's mean speed (slower motions are not recognised).
  double min_speed_fraction = 0.35;
  /// [s] Expert holds shorter than this are hesitations and are not instructed.
  double min_hold = 0.5;
  /// [s] An instruction that was just replaced is not given again within this time (no A-B-A).
  double reversal_window = 0.5;
  /// [s] An operator's own move that experts also make here is adopted after lasting this long.
  double adopt_time = 0.2;
  /// [s] Prior of the operator's reaction time (instruction change to visible motion), until
  /// measured; the next instruction is given this long before the target is predicted reached.
  double reaction_prior = 0.2;
  /// [s] An instruction toward a target that the operator has not been doing for this long,
  /// while the machine came no closer to the target, is given up: the plan starts over as an
  /// episode does (0: never).
  double restart_time = 3.0;
};

struct PolicyParams {
  /// Training asks for ClassFit::kAuto by default; a trained policy's copy holds the fit that
  /// fit_segmentation chose (kKMeans or kEm), as its segmentation model does.
  SegmentationParams segmentation = {.class_fit = ClassFit::kAuto};
  DpmirlParams dpmirl;
  /// The subgoal learner: DPMIRL (the paper's, the default) or the BNIRL baseline
  /// (docs/algorithms.md, §2b). BNIRL uses dpmirl.pitch_weight and dpmirl.covariance_floor too.
  /// Neither is written to the policy file: both give the same subgoals and assignment format.
  SubgoalMethod subgoal_method = SubgoalMethod::kDpmirl;
  BnirlParams bnirl;
  /// Additive (Lidstone) smoothing added to every off-diagonal transition count.
  double smoothing = 0.1;
  /// An operator primitive is erroneous when its smoothed probability from here is below this.
  double error_probability = 0.02;
  /// Squared Mahalanobis radius of a subgoal's region: 100 = 10 standard deviations. Subgoal
  /// covariances come from the experts' tight clusters; live operators stray much further
  /// (docs/algorithms.md, "Choice of the region radius").
  double gate_mahalanobis2 = 100.0;
  GuidanceParams guidance;
};

/// theta: diagonal Gaussian over joint velocities [rad/s] of the samples of one primitive.
struct PrimitiveInfo {
  PrimitiveCode code = 0;
  std::size_t segments = 0;        ///< training segments with this primitive
  std::size_t samples = 0;         ///< training samples in those segments
  Eigen::VectorXd velocity_mean;   ///< [rad/s] per joint
  Eigen::VectorXd velocity_variance;  ///< [(rad/s)^2] per joint
};

/// One kind of expert move between subgoals: segments with this primitive that started in
/// subgoal `from` and were followed by a segment that started in subgoal `to` (== from for holds
/// and moves too short to leave the subgoal). The run-time instruction's "until": do `primitive`
/// until you reach `to`.
struct SubgoalEdge {
  std::size_t from = 0;
  PrimitiveCode primitive = 0;
  std::size_t to = 0;
  std::size_t count = 0;       ///< training segments
  double duration_mean = 0.0;  ///< [s] mean duration of those segments
  double duration_max = 0.0;   ///< [s] longest of them
  /// Where those experts arrived, as an offset from `to`'s mean in its object frame: the mean
  /// start state of the segments that followed, minus the mean; x, y, z [m], pitch [rad]
  /// (wrapped). A subgoal pools the arrivals of every move that reaches it; this is the part of
  /// it that this move reached, the "until" of the instruction. Zero: the subgoal's mean.
  ObjectState arrival_offset = ObjectState::Zero();
  /// The experts' joint positions where those segments ended (the next segment's first sample),
  /// per joint: mean and standard deviation [rad]. Empty when unknown (a policy file without
  /// them, or segments that carry no joint positions).
  Eigen::VectorXd arrival_joints;
  Eigen::VectorXd arrival_joints_sd;
  /// Of those segments, how many opened a demonstration: its first motion and the moves after
  /// it while the expert was still in the subgoal where the demonstration began, up to the move
  /// that left it. 0 for most edges; a policy file without them has none.
  std::size_t openings = 0;
};

struct TrainingSummary {
  std::size_t demos = 0;
  std::size_t samples = 0;
  std::size_t segments = 0;
  double duration = 0.0;  ///< [s] total recorded time
};

struct InstructionPolicy {
  std::string robot_name;
  std::string robot_hash;  ///< content hash of the robot description it was trained for
  std::size_t dof = 0;
  std::vector<std::string> object_names;
  PolicyParams params;
  SegmentationModel segmentation;
  std::vector<Subgoal> subgoals;            ///< K
  std::vector<PrimitiveInfo> primitives;    ///< P, sorted by primitive string
  Eigen::MatrixXd subgoal_counts;           ///< K x K, consecutive distinct subgoals [from][to]
  Eigen::VectorXd subgoal_start_counts;     ///< K, subgoal of each demo's first segment
  /// Per subgoal k: P x P counts [prev][next] of consecutive segments whose second segment
  /// starts in subgoal k.
  std::vector<Eigen::MatrixXd> transition_counts;
  Eigen::MatrixXd global_counts;            ///< P x P, all consecutive segments (baseline)
  /// Expert moves between subgoals, sorted by (from, primitive string, to); every segment that
  /// has a successor in its demo counts once.
  std::vector<SubgoalEdge> edges;
  TrainingSummary summary;

  std::size_t subgoal_count() const { return subgoals.size(); }
  std::size_t primitive_count() const { return primitives.size(); }
  std::optional<std::size_t> primitive_index(PrimitiveCode code) const;
  /// Pi: smoothed rows of subgoal_counts (diagonal 0, rows sum to 1).
  Eigen::MatrixXd subgoal_transitions() const;
  /// pi(k): smoothed rows of transition_counts[k] (diagonal 0, rows sum to 1).
  Eigen::MatrixXd primitive_transitions(std::size_t k) const;
  /// Smoothed rows of global_counts.
  Eigen::MatrixXd global_transitions() const;
};

/// Rows of counts + smoothing on the off-diagonal, normalised; the diagonal stays 0 (consecutive
/// segments always differ). A 1 x 1 matrix becomes [1].
Eigen::MatrixXd smoothed_transitions(const Eigen::MatrixXd& counts, double smoothing);

/// What training saw, for reports.
struct TrainingReport {
  std::vector<std::vector<Segment>> segments;  ///< per demo
  DpmirlResult dpmirl;  ///< the subgoal learner's subgoals and assignment, whichever ran
  BnirlResult bnirl;    ///< with SubgoalMethod::kBnirl, its whole result (the sampler's trace)
};

/// Joint velocity statistics of a run of samples: count, per-joint mean [rad/s] and sum of
/// squared deviations from that mean [(rad/s)^2]. Runs combine exactly (Chan et al.'s pairwise
/// update), so a trainer that only receives segments pools theta as if it saw every sample.
struct VelocityStats {
  std::size_t count = 0;
  Eigen::VectorXd mean;  ///< [rad/s]
  Eigen::VectorXd m2;    ///< [(rad/s)^2] sum of squared deviations from mean

  /// Two-pass statistics of rows [begin, end) of velocity (T x n).
  static VelocityStats of_rows(const Eigen::MatrixXd& velocity, std::size_t begin,
                               std::size_t end);
  /// Adds other's samples to this run.
  void add(const VelocityStats& other);
};

/// One demonstration as the trainer needs it: its segments, each with the velocity statistics
/// of its samples, and the task configuration. What the segmenter publishes per demo.
struct SegmentedDemo {
  std::string name;
  std::vector<TaskObject> objects;
  std::size_t samples = 0;        ///< samples in the demonstration
  double duration = 0.0;          ///< [s] last minus first sample time
  std::vector<Segment> segments;
  std::vector<VelocityStats> velocity;  ///< one per segment
};

/// Segments demo with model (segment_demo) and adds each segment's velocity statistics.
SegmentedDemo segment_for_training(const SegmentationModel& model, const Demonstration& demo,
                                   std::size_t demo_index);

/// DPMIRL and the policy from segmented demos (in dataset order) and the segmentation model that
/// produced them; params.segmentation is replaced by model.params. All demos must have the
/// robot's joint count and the same object names in the same order (throws
/// std::invalid_argument otherwise). The result depends only on its inputs, bit for bit.
InstructionPolicy train_policy_from_segments(const RobotModel& robot,
                                             const SegmentationModel& model,
                                             std::span<const SegmentedDemo> demos,
                                             PolicyParams params,
                                             TrainingReport* report = nullptr);

/// Fits the segmentation on demos, segments each (segment_for_training) and trains from the
/// segments: the same result as a segmenter and trainer connected over DDS. Validation as above.
InstructionPolicy train_policy(const RobotModel& robot, std::span<const Demonstration> demos,
                               const PolicyParams& params, TrainingReport* report = nullptr);

}  // namespace coteach
