#include "coteach/core/policy.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace coteach {

std::optional<std::size_t> InstructionPolicy::primitive_index(PrimitiveCode code) const {
  // primitives are sorted by their digit string, which for a fixed dof is the order of codes
  // compared joint by joint from joint 0: a linear scan is fine for the tens of primitives seen.
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    if (primitives[i].code == code) return i;
  }
  return std::nullopt;
}

Eigen::MatrixXd smoothed_transitions(const Eigen::MatrixXd& counts, double smoothing) {
  const Eigen::Index n = counts.rows();
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(n, n);
  if (n == 1) {
    p(0, 0) = 1.0;
    return p;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    double total = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i != j) total += counts(i, j) + smoothing;
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      p(i, j) = total > 0.0 ? (counts(i, j) + smoothing) / total : 1.0 / static_cast<double>(n - 1);
    }
  }
  return p;
}

Eigen::MatrixXd InstructionPolicy::subgoal_transitions() const {
  return smoothed_transitions(subgoal_counts, params.smoothing);
}

Eigen::MatrixXd InstructionPolicy::primitive_transitions(std::size_t k) const {
  return smoothed_transitions(transition_counts.at(k), params.smoothing);
}

Eigen::MatrixXd InstructionPolicy::global_transitions() const {
  return smoothed_transitions(global_counts, params.smoothing);
}

InstructionPolicy train_policy(const RobotModel& robot, std::span<const Demonstration> demos,
                               const PolicyParams& params, TrainingReport* report) {
  if (demos.empty()) throw std::invalid_argument("training needs at least one demonstration");
  if (!(params.smoothing >= 0.0)) throw std::invalid_argument("smoothing must be >= 0");
  const std::size_t dof = robot.dof();
  const std::size_t n_objects = demos[0].objects.size();
  for (const auto& d : demos) {
    if (d.objects.size() != n_objects) {
      throw std::invalid_argument("demonstration '" + d.name + "' has a different object count");
    }
    for (std::size_t o = 0; o < n_objects; ++o) {
      if (d.objects[o].name != demos[0].objects[o].name) {
        throw std::invalid_argument("demonstration '" + d.name + "' names object '" +
                                    d.objects[o].name + "' where '" + demos[0].objects[o].name +
                                    "' was expected");
      }
    }
  }

  InstructionPolicy p;
  p.robot_name = robot.name;
  p.dof = dof;
  p.params = params;
  for (const auto& o : demos[0].objects) p.object_names.push_back(o.name);
  p.segmentation = fit_segmentation(robot, demos, params.segmentation);

  std::vector<std::vector<Segment>> segments(demos.size());
  std::vector<DpmirlInput> inputs;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    segments[d] = segment_demo(p.segmentation, demos[d], d);
    for (const auto& s : segments[d]) inputs.push_back({s.start_pose, demos[d].objects});
    p.summary.samples += demos[d].size();
    p.summary.segments += segments[d].size();
    p.summary.duration += demos[d].time.back() - demos[d].time.front();
  }
  p.summary.demos = demos.size();
  DpmirlResult dp = dpmirl(inputs, n_objects, params.dpmirl);
  p.subgoals = dp.subgoals;

  // Vocabulary sorted by digit string; theta pooled over the samples of each primitive.
  std::map<std::string, PrimitiveCode> vocab;
  for (const auto& segs : segments) {
    for (const auto& s : segs) vocab.emplace(primitive_to_string(s.primitive, dof), s.primitive);
  }
  std::map<PrimitiveCode, std::size_t> index;
  for (const auto& [text, code] : vocab) {
    index[code] = p.primitives.size();
    PrimitiveInfo info;
    info.code = code;
    info.velocity_mean = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof));
    info.velocity_variance = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof));
    p.primitives.push_back(info);
  }
  for (std::size_t d = 0; d < demos.size(); ++d) {
    for (const auto& s : segments[d]) {
      PrimitiveInfo& info = p.primitives[index[s.primitive]];
      ++info.segments;
      for (std::size_t i = s.begin; i < s.end; ++i) {
        info.velocity_mean += demos[d].velocity.row(static_cast<Eigen::Index>(i)).transpose();
      }
      info.samples += s.end - s.begin;
    }
  }
  for (auto& info : p.primitives) info.velocity_mean /= static_cast<double>(info.samples);
  for (std::size_t d = 0; d < demos.size(); ++d) {
    for (const auto& s : segments[d]) {
      PrimitiveInfo& info = p.primitives[index[s.primitive]];
      for (std::size_t i = s.begin; i < s.end; ++i) {
        const Eigen::VectorXd dv =
            demos[d].velocity.row(static_cast<Eigen::Index>(i)).transpose() - info.velocity_mean;
        info.velocity_variance += dv.cwiseProduct(dv);
      }
    }
  }
  for (auto& info : p.primitives) {
    info.velocity_variance /= static_cast<double>(info.samples);
    info.velocity_variance = info.velocity_variance.cwiseMax(1e-12);
  }

  const auto k = static_cast<Eigen::Index>(p.subgoals.size());
  const auto np = static_cast<Eigen::Index>(p.primitives.size());
  p.subgoal_counts = Eigen::MatrixXd::Zero(k, k);
  p.subgoal_start_counts = Eigen::VectorXd::Zero(k);
  p.transition_counts.assign(static_cast<std::size_t>(k), Eigen::MatrixXd::Zero(np, np));
  p.global_counts = Eigen::MatrixXd::Zero(np, np);
  std::size_t at = 0;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const auto& segs = segments[d];
    const std::size_t base = at;
    at += segs.size();
    if (segs.empty()) continue;
    p.subgoal_start_counts[dp.assignment[base]] += 1.0;
    for (std::size_t i = 0; i + 1 < segs.size(); ++i) {
      const int z0 = dp.assignment[base + i];
      const int z1 = dp.assignment[base + i + 1];
      if (z0 != z1) p.subgoal_counts(z0, z1) += 1.0;
      const auto a = static_cast<Eigen::Index>(index[segs[i].primitive]);
      const auto b = static_cast<Eigen::Index>(index[segs[i + 1].primitive]);
      p.transition_counts[static_cast<std::size_t>(z1)](a, b) += 1.0;
      p.global_counts(a, b) += 1.0;
    }
  }
  if (report) {
    report->segments = std::move(segments);
    report->dpmirl = std::move(dp);
  }
  return p;
}

}  // namespace coteach
