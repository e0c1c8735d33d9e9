#include "coteach/core/evaluation.hpp"

#include <algorithm>
#include <stdexcept>

#include "coteach/core/inference.hpp"

namespace coteach {
namespace {

void score(TopKAccuracy& acc, const std::vector<PrimitiveCode>& ranked, PrimitiveCode truth) {
  ++acc.boundaries;
  for (std::size_t r = 0; r < ranked.size() && r < 3; ++r) {
    if (ranked[r] == truth) {
      if (r == 0) ++acc.top1;
      ++acc.top3;
      return;
    }
  }
}

std::vector<PrimitiveCode> baseline_ranked(const InstructionPolicy& policy,
                                           const Eigen::MatrixXd& global, PrimitiveCode current) {
  std::vector<PrimitiveCode> ranked;
  const auto i = policy.primitive_index(current);
  if (!i) return ranked;
  Eigen::VectorXd row = global.row(static_cast<Eigen::Index>(*i)).transpose();
  row[static_cast<Eigen::Index>(*i)] = -1.0;
  for (int r = 0; r < 3; ++r) {
    Eigen::Index best = -1;
    for (Eigen::Index n = 0; n < row.size(); ++n) {
      if (row[n] >= 0.0 && (best < 0 || row[n] > row[best])) best = n;
    }
    if (best < 0) break;
    ranked.push_back(policy.primitives[static_cast<std::size_t>(best)].code);
    row[best] = -1.0;
  }
  return ranked;
}

}  // namespace

EvaluationResult evaluate_next_primitive(const InstructionPolicy& policy, const RobotModel& robot,
                                         std::span<const Demonstration> held_out) {
  EvaluationResult result;
  const Eigen::MatrixXd global = policy.global_transitions();
  Instructor instructor(policy, robot, robot.control_patterns.front().name);
  for (std::size_t d = 0; d < held_out.size(); ++d) {
    const Demonstration& demo = held_out[d];
    const std::vector<Segment> segs = segment_demo(policy.segmentation, demo, d);
    instructor.reset(demo.objects);
    std::size_t next_boundary = 0;  // index of the segment whose last sample comes next
    for (std::size_t i = 0; i < demo.size(); ++i) {
      const Eigen::VectorXd q = demo.position.row(static_cast<Eigen::Index>(i)).transpose();
      const Eigen::VectorXd v = demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
      const Instruction& ins = instructor.step(demo.time[i], q.data(), v.data());
      while (next_boundary + 1 < segs.size() && segs[next_boundary].end - 1 == i) {
        const PrimitiveCode truth = segs[next_boundary + 1].primitive;
        score(result.policy, ins.forecast, truth);
        score(result.plan, predicted_next(ins), truth);
        score(result.baseline, baseline_ranked(policy, global, segs[next_boundary].primitive),
              truth);
        ++next_boundary;
      }
    }
  }
  return result;
}

}  // namespace coteach

namespace coteach {

LabelAgreement label_agreement(const std::vector<PrimitiveCode>& pred,
                               const std::vector<PrimitiveCode>& truth, std::size_t tolerance) {
  LabelAgreement a;
  const std::size_t n = std::min(pred.size(), truth.size());
  a.samples = n;
  // Samples within `tolerance` of a ground-truth change (either side).
  std::vector<bool> near_change(n, false);
  for (std::size_t i = 1; i < n; ++i) {
    if (truth[i] != truth[i - 1]) {
      // The change lies between samples i-1 and i: `tolerance` samples on each side.
      const std::size_t lo = i >= tolerance ? i - tolerance : 0;
      const std::size_t hi = std::min(n, i + tolerance);
      for (std::size_t k = lo; k < hi; ++k) near_change[k] = true;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (pred[i] == truth[i]) {
      ++a.exact;
      ++a.tolerant;
      continue;
    }
    if (!near_change[i]) continue;
    const std::size_t lo = i >= tolerance ? i - tolerance : 0;
    const std::size_t hi = std::min(n - 1, i + tolerance);
    for (std::size_t k = lo; k <= hi; ++k) {
      if (truth[k] == pred[i]) {
        ++a.tolerant;
        break;
      }
    }
  }
  return a;
}

CalibrationResult calibrate_segmentation(const RobotModel& robot,
                                         std::span<const Demonstration> demos,
                                         const std::vector<std::vector<PrimitiveCode>>& labels,
                                         const SegmentationParams& base,
                                         const std::vector<double>& eta_grid,
                                         const std::vector<double>& duration_grid,
                                         std::size_t tolerance) {
  if (labels.size() != demos.size()) {
    throw std::invalid_argument("calibration needs one label sequence per demonstration");
  }
  for (std::size_t d = 0; d < demos.size(); ++d) {
    if (labels[d].size() != demos[d].size()) {
      throw std::invalid_argument("labels of '" + demos[d].name + "' have " +
                                  std::to_string(labels[d].size()) + " samples, the recording " +
                                  std::to_string(demos[d].size()));
    }
  }
  SegmentationModel model = fit_segmentation(robot, demos, base);
  CalibrationResult result;
  bool first = true;
  for (const double eta : eta_grid) {
    model.params.eta = eta;
    std::vector<std::vector<PrimitiveCode>> raw;
    for (const auto& d : demos) raw.push_back(classify_samples(model, d.velocity));
    for (const double dur : duration_grid) {
      CalibrationPoint pt{eta, dur, {}};
      for (std::size_t d = 0; d < demos.size(); ++d) {
        const auto segs = segment_labels(raw[d], demos[d].time, dur, d, demos[d].pose);
        pt.agreement += label_agreement(labels_from_segments(segs, demos[d].size()), labels[d],
                                        tolerance);
      }
      const auto key = [](const CalibrationPoint& p) {
        return std::make_pair(p.agreement.tolerant, p.agreement.exact);
      };
      if (first || key(pt) > key(result.best)) result.best = pt;
      first = false;
      result.table.push_back(pt);
    }
  }
  return result;
}

}  // namespace coteach
