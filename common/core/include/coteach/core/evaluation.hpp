#pragma once
// Next-primitive accuracy on held-out demonstrations.
#include <span>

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
  TopKAccuracy policy;    ///< the Instructor's instruction on the last sample before a boundary
  TopKAccuracy baseline;  ///< one global primitive transition matrix, no subgoals
};

/// Segments each held-out demo with the policy's segmentation model; at every boundary between
/// consecutive segments, compares the instruction given on the sample just before the boundary
/// with the primitive the expert executed next.
EvaluationResult evaluate_next_primitive(const InstructionPolicy& policy, const RobotModel& robot,
                                         std::span<const Demonstration> held_out);

}  // namespace coteach
