#pragma once
// Next-primitive accuracy on held-out demonstrations.
#include <span>
#include <vector>

#include "coteach/core/policy.hpp"

namespace coteach {

struct TopKAccuracy {
  std::size_t boundaries = 0;  ///< segment boundaries evaluated
  std::size_t top1 = 0;
  std::size_t top3 = 0;
  double top1_rate() const { return boundaries ? double(top1) / double(boundaries) : 0.0; }
  double top3_rate() const { return boundaries ? double(top3) / double(boundaries) : 0.0; }
};

struct EvaluationResult {
  /// The Instructor's forecast (pi(X_k) after the expert's current primitive) on the last sample
  /// before a boundary: the learned model's next-primitive prediction.
  TopKAccuracy policy;
  /// The goal-directed plan's own next step there (predicted_next): the instruction, or what
  /// follows it. Pauses are never instructed, so boundaries into a pause always miss.
  TopKAccuracy plan;
  TopKAccuracy baseline;  ///< one global primitive transition matrix, no subgoals
};

/// Segments each held-out demo with the policy's segmentation model; at every boundary between
/// consecutive segments, compares the instruction given on the sample just before the boundary
/// with the primitive the expert executed next.
EvaluationResult evaluate_next_primitive(const InstructionPolicy& policy, const RobotModel& robot,
                                         std::span<const Demonstration> held_out);

}  // namespace coteach

namespace coteach {

/// Per-sample agreement of predicted primitives with ground-truth labels.
struct LabelAgreement {
  std::size_t samples = 0;
  std::size_t exact = 0;     ///< predicted == truth at the same sample
  std::size_t tolerant = 0;  ///< same, or, within `tolerance` samples of a ground-truth change,
                             ///< equal to the truth at some sample of that window
  double exact_rate() const { return samples ? double(exact) / double(samples) : 0.0; }
  double tolerant_rate() const { return samples ? double(tolerant) / double(samples) : 0.0; }
  LabelAgreement& operator+=(const LabelAgreement& o) {
    samples += o.samples;
    exact += o.exact;
    tolerant += o.tolerant;
    return *this;
  }
};

/// pred and truth have equal length. tolerance: samples either side of a ground-truth change
/// where the onset of a motion is ambiguous (ramps, sensor noise).
LabelAgreement label_agreement(const std::vector<PrimitiveCode>& pred,
                               const std::vector<PrimitiveCode>& truth, std::size_t tolerance);

struct CalibrationPoint {
  double eta = 0.0;
  double min_duration = 0.0;  ///< [s]
  LabelAgreement agreement;
};

struct CalibrationResult {
  CalibrationPoint best;                ///< highest tolerant agreement; ties: exact, then order
  std::vector<CalibrationPoint> table;  ///< every grid point, eta-major
};

/// Chooses eta and the minimum duration on labelled demonstrations: the class Gaussians do not
/// depend on either, so they are fitted once with `base` and every grid point only re-labels.
CalibrationResult calibrate_segmentation(const RobotModel& robot,
                                         std::span<const Demonstration> demos,
                                         const std::vector<std::vector<PrimitiveCode>>& labels,
                                         const SegmentationParams& base,
                                         const std::vector<double>& eta_grid,
                                         const std::vector<double>& duration_grid,
                                         std::size_t tolerance);

}  // namespace coteach
