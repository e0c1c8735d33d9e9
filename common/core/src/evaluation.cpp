#include "coteach/core/evaluation.hpp"

#include <algorithm>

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
      const Eigen::VectorXd v = demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
      const Pose pose = demo.pose.row(static_cast<Eigen::Index>(i)).transpose();
      const Instruction& ins = instructor.step(demo.time[i], v.data(), pose);
      while (next_boundary + 1 < segs.size() && segs[next_boundary].end - 1 == i) {
        const PrimitiveCode truth = segs[next_boundary + 1].primitive;
        score(result.policy, ins.ranked.empty() ? std::vector<PrimitiveCode>{ins.instructed}
                                                : ins.ranked,
              truth);
        score(result.baseline, baseline_ranked(policy, global, segs[next_boundary].primitive),
              truth);
        ++next_boundary;
      }
    }
  }
  return result;
}

}  // namespace coteach
