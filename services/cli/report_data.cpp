#include "report_data.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "coteach/core/dpmirl.hpp"
#include "display_view.hpp"

namespace coteach::report {
namespace {

// Distinguishable colours (Okabe-Ito and Tableau tones), none of them grey.
constexpr const char* kPalette[] = {"#0072b2", "#e69f00", "#009e73", "#d55e00", "#cc79a7",
                                    "#56b4e9", "#f0e442", "#8c564b", "#17becf", "#bcbd22",
                                    "#9467bd", "#e377c2", "#7f7f00", "#1f9e89", "#b15928",
                                    "#6a3d9a", "#ff7f00", "#33a02c", "#fb9a99", "#a6cee3"};
constexpr std::size_t kPaletteSize = sizeof kPalette / sizeof kPalette[0];

double wrap_angle(double a) {
  const double two_pi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, two_pi);
  if (a < 0) a += two_pi;
  return a - std::numbers::pi;
}

double quantile(std::vector<double>& sorted_values, double p) {
  if (sorted_values.empty()) return 0.0;
  const double pos = p * static_cast<double>(sorted_values.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, sorted_values.size() - 1);
  return sorted_values[i] + (pos - static_cast<double>(i)) * (sorted_values[j] - sorted_values[i]);
}

/// The display's words need a control pattern; the words do not depend on it.
display::Layout word_layout(const RobotModel& robot) {
  RobotModel copy = robot;
  copy.control_patterns = {ControlPattern{"words", {}}};
  return display::make_layout(copy, "words");
}

}  // namespace

std::string primitive_colour(std::size_t index, PrimitiveCode code, std::size_t dof) {
  if (index == kNone) return "#404040";
  if (code == stationary_primitive(dof)) return "#c8c8c8";
  return kPalette[index % kPaletteSize];
}

std::string subgoal_colour(std::size_t index) { return kPalette[index % 12]; }

TrajectoryPlot trajectory_plot(const Demonstration& demo, const std::vector<Segment>& segments,
                               const InstructionPolicy& policy, double t_begin, double t_end,
                               std::size_t max_points) {
  if (demo.size() == 0) throw std::invalid_argument("trajectory_plot: empty demonstration");
  TrajectoryPlot p;
  p.demo = demo.name;
  p.t_begin = std::max(t_begin, demo.time.front());
  p.t_end = std::min(t_end, demo.time.back());
  std::vector<std::size_t> window;
  for (std::size_t i = 0; i < demo.size(); ++i) {
    if (demo.time[i] >= p.t_begin && demo.time[i] <= p.t_end) window.push_back(i);
  }
  max_points = std::max<std::size_t>(max_points, 1);
  p.stride = std::max<std::size_t>(1, (window.size() + max_points - 1) / max_points);
  for (std::size_t k = 0; k < window.size(); k += p.stride) p.rows.push_back(window[k]);
  if (!window.empty() && p.rows.back() != window.back()) p.rows.push_back(window.back());
  for (const Segment& s : segments) {
    if (s.end_time < p.t_begin || s.start_time > p.t_end) continue;
    ++p.segments;
    const auto idx = policy.primitive_index(s.primitive);
    p.bands.push_back({std::max(s.start_time, p.t_begin), std::min(s.end_time, p.t_end),
                       idx ? *idx : kNone});
  }
  return p;
}

std::vector<DecisionBoundary> decision_boundaries(const MotionClassifier& classifier,
                                                  std::size_t joint, double lo, double hi,
                                                  std::size_t grid) {
  std::vector<DecisionBoundary> out;
  if (!(hi > lo) || grid < 1) return out;
  const double step = (hi - lo) / static_cast<double>(grid);
  Motion prev = classifier.classify(joint, lo);
  for (std::size_t i = 1; i <= grid; ++i) {
    const double v = i == grid ? hi : lo + step * static_cast<double>(i);
    const Motion cur = classifier.classify(joint, v);
    if (cur == prev) continue;
    double a = v - step, b = v;  // classify(a) == prev, classify(b) == cur
    while (b - a > 1e-9 * (hi - lo)) {
      const double m = 0.5 * (a + b);
      (classifier.classify(joint, m) == prev ? a : b) = m;
    }
    out.push_back({0.5 * (a + b), prev, cur});
    prev = cur;
  }
  return out;
}

JointHistogram joint_histogram(const SegmentationModel& model, std::size_t joint,
                               const std::string& joint_name,
                               std::span<const Demonstration> demos, std::size_t bins) {
  if (joint >= model.dof() || bins < 1) throw std::invalid_argument("joint_histogram: joint");
  JointHistogram h;
  h.joint = joint_name;
  const JointClassModel& jm = model.joints[joint];
  h.classes = jm.classes;
  h.synthetic = jm.synthetic;
  std::vector<double> values;
  for (const Demonstration& d : demos) {
    for (Eigen::Index i = 0; i < d.velocity.rows(); ++i) values.push_back(d.velocity(i, joint));
  }
  h.samples = values.size();
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  double lo = quantile(sorted, 0.001), hi = quantile(sorted, 0.999);
  const double pad = 0.05 * std::max(hi - lo, 1e-6);
  lo -= pad;
  hi += pad;
  for (const Gaussian1d& g : jm.classes) {
    lo = std::min(lo, g.mean - 0.1 * pad);
    hi = std::max(hi, g.mean + 0.1 * pad);
  }
  h.lo = lo;
  h.hi = hi;
  h.bin_width = (hi - lo) / static_cast<double>(bins);
  std::vector<std::size_t> counts(bins, 0);
  for (double v : values) {
    if (v < lo || v > hi) {
      ++h.outside;
      continue;
    }
    const auto b = std::min(bins - 1, static_cast<std::size_t>((v - lo) / h.bin_width));
    ++counts[b];
  }
  for (std::size_t c : counts) {
    h.density.push_back(h.samples ? static_cast<double>(c) /
                                        (static_cast<double>(h.samples) * h.bin_width)
                                  : 0.0);
  }
  const std::size_t points = 600;
  for (std::size_t i = 0; i <= points; ++i) {
    const double v = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(points);
    h.grid.push_back(v);
    for (std::size_t c = 0; c < 3; ++c) {
      const Gaussian1d& g = jm.classes[c];
      const double z = (v - g.mean) / std::sqrt(g.variance);
      h.component[c].push_back(g.weight * std::exp(-0.5 * z * z) /
                               std::sqrt(2.0 * std::numbers::pi * g.variance));
    }
  }
  h.boundaries = decision_boundaries(MotionClassifier(model), joint, lo, hi);
  return h;
}

std::size_t assign_subgoal(const InstructionPolicy& policy, const Pose& pose,
                           std::span<const TaskObject> objects) {
  if (objects.empty()) return kNone;
  const std::size_t o = nearest_object(pose, objects);
  const ObjectState s = to_object_frame(pose, objects[o].position);
  const double w = policy.params.dpmirl.pitch_weight;
  std::size_t best = kNone;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < policy.subgoals.size(); ++k) {
    const Subgoal& g = policy.subgoals[k];
    if (g.object != o) continue;
    Eigen::Vector4d d = s - g.mean;
    d[3] = w * wrap_angle(d[3]);
    if (d.squaredNorm() < best_d2) {
      best_d2 = d.squaredNorm();
      best = k;
    }
  }
  return best;
}

std::vector<Eigen::Vector2d> sigma_ellipse(const Eigen::Vector2d& mean, const Eigen::Matrix2d& cov,
                                           double k, int n) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d sd = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Matrix2d axes = eig.eigenvectors();
  std::vector<Eigen::Vector2d> out;
  n = std::max(n, 3);
  for (int i = 0; i <= n; ++i) {
    const double a = 2.0 * std::numbers::pi * (i == n ? 0 : i) / n;
    out.push_back(mean + k * (axes.col(0) * sd[0] * std::cos(a) +
                              axes.col(1) * sd[1] * std::sin(a)));
  }
  return out;
}

std::vector<ObjectView> object_views(const InstructionPolicy& policy,
                                     std::span<const Demonstration> demos,
                                     const std::vector<std::vector<Segment>>& segments) {
  std::vector<ObjectView> views(policy.object_names.size());
  for (std::size_t o = 0; o < views.size(); ++o) views[o].object = policy.object_names[o];
  for (std::size_t k = 0; k < policy.subgoals.size(); ++k) {
    views.at(policy.subgoals[k].object).subgoals.push_back(k);
  }
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const auto& objects = demos[d].objects;
    for (std::size_t o = 0; o < views.size() && o < objects.size(); ++o) {
      const Eigen::Vector3d& m = objects[o].position;
      views[o].robot_bases.push_back(to_object_frame(Pose::Zero(), m));
      for (std::size_t other = 0; other < objects.size(); ++other) {
        if (other == o) continue;
        Pose p = Pose::Zero();
        p.head<3>() = objects[other].position;
        views[o].others.emplace_back(objects[other].name, to_object_frame(p, m));
      }
    }
    for (const Segment& s : segments.at(d)) {
      const std::size_t k = assign_subgoal(policy, s.start_pose, objects);
      if (k == kNone) continue;
      const std::size_t o = policy.subgoals[k].object;
      views[o].points.push_back({d, o, k, to_object_frame(s.start_pose, objects[o].position)});
    }
  }
  return views;
}

std::vector<GraphEdge> subgoal_graph_edges(const InstructionPolicy& policy) {
  std::vector<GraphEdge> out;
  const Eigen::MatrixXd pi = policy.subgoal_transitions();
  for (Eigen::Index r = 0; r < policy.subgoal_counts.rows(); ++r) {
    for (Eigen::Index c = 0; c < policy.subgoal_counts.cols(); ++c) {
      if (policy.subgoal_counts(r, c) <= 0.0) continue;
      out.push_back({static_cast<std::size_t>(r), static_cast<std::size_t>(c),
                     policy.subgoal_counts(r, c), pi(r, c)});
    }
  }
  return out;
}

std::vector<PrimitiveTransition> top_primitive_transitions(const InstructionPolicy& policy,
                                                           std::size_t k, std::size_t n) {
  std::vector<PrimitiveTransition> all;
  const Eigen::MatrixXd& counts = policy.transition_counts.at(k);
  const Eigen::MatrixXd prob = policy.primitive_transitions(k);
  for (Eigen::Index r = 0; r < counts.rows(); ++r) {
    for (Eigen::Index c = 0; c < counts.cols(); ++c) {
      if (counts(r, c) <= 0.0) continue;
      all.push_back({static_cast<std::size_t>(r), static_cast<std::size_t>(c), counts(r, c),
                     prob(r, c)});
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    if (a.count != b.count) return a.count > b.count;
    return a.probability > b.probability;
  });
  if (all.size() > n) all.resize(n);
  return all;
}

std::vector<std::array<std::string, 2>> joint_words(const RobotModel& robot) {
  std::vector<std::array<std::string, 2>> out;
  for (const display::JointLayout& j : word_layout(robot).joints) {
    out.push_back({j.positive_action, j.negative_action});
  }
  return out;
}

std::string theta_words(const PrimitiveInfo& info, std::size_t dof,
                        const std::vector<std::array<std::string, 2>>& words) {
  std::string out;
  for (std::size_t j = 0; j < dof && j < words.size(); ++j) {
    const Motion m = primitive_motion(info.code, j);
    if (m == Motion::kStationary) continue;
    const double speed = j < static_cast<std::size_t>(info.velocity_mean.size())
                             ? std::abs(info.velocity_mean[static_cast<Eigen::Index>(j)])
                             : 0.0;
    if (!out.empty()) out += ", ";
    out += words[j][m == Motion::kPositive ? 0 : 1] + " " + display::fixed(speed, 2) + " rad/s";
  }
  return out.empty() ? "hold still" : out;
}

std::string primitive_words(const RobotModel& robot, PrimitiveCode code) {
  return display::primitive_words(word_layout(robot), primitive_to_string(code, robot.dof()));
}

}  // namespace coteach::report
