#include "coteach/core/policy.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <tuple>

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

VelocityStats VelocityStats::of_rows(const Eigen::MatrixXd& velocity, std::size_t begin,
                                     std::size_t end) {
  VelocityStats s;
  s.count = end - begin;
  s.mean = Eigen::VectorXd::Zero(velocity.cols());
  s.m2 = Eigen::VectorXd::Zero(velocity.cols());
  if (s.count == 0) return s;
  for (std::size_t i = begin; i < end; ++i) {
    s.mean += velocity.row(static_cast<Eigen::Index>(i)).transpose();
  }
  s.mean /= static_cast<double>(s.count);
  for (std::size_t i = begin; i < end; ++i) {
    const Eigen::VectorXd d = velocity.row(static_cast<Eigen::Index>(i)).transpose() - s.mean;
    s.m2 += d.cwiseProduct(d);
  }
  return s;
}

void VelocityStats::add(const VelocityStats& other) {
  if (other.count == 0) return;
  if (count == 0) {
    *this = other;
    return;
  }
  const double na = static_cast<double>(count);
  const double nb = static_cast<double>(other.count);
  const double n = na + nb;
  const Eigen::VectorXd delta = other.mean - mean;
  mean += delta * (nb / n);
  m2 += other.m2 + delta.cwiseProduct(delta) * (na * nb / n);
  count += other.count;
}

SegmentedDemo segment_for_training(const SegmentationModel& model, const Demonstration& demo,
                                   std::size_t demo_index) {
  SegmentedDemo out;
  out.name = demo.name;
  out.objects = demo.objects;
  out.samples = demo.size();
  out.duration = demo.size() > 0 ? demo.time.back() - demo.time.front() : 0.0;
  out.segments = segment_demo(model, demo, demo_index);
  out.velocity.reserve(out.segments.size());
  for (const Segment& s : out.segments) {
    out.velocity.push_back(VelocityStats::of_rows(demo.velocity, s.begin, s.end));
  }
  return out;
}

namespace {

// Every demo names the same objects in the same order and has velocity statistics that match
// its segments.
void check_training_demos(std::span<const SegmentedDemo> demos, std::size_t dof) {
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
    if (d.velocity.size() != d.segments.size()) {
      throw std::invalid_argument("demonstration '" + d.name +
                                  "' lacks velocity statistics for some segments");
    }
    for (std::size_t i = 0; i < d.segments.size(); ++i) {
      const VelocityStats& v = d.velocity[i];
      if (v.count != d.segments[i].end - d.segments[i].begin ||
          static_cast<std::size_t>(v.mean.size()) != dof ||
          static_cast<std::size_t>(v.m2.size()) != dof) {
        throw std::invalid_argument("demonstration '" + d.name + "' segment " +
                                    std::to_string(i) + ": velocity statistics do not match");
      }
    }
  }
}

// The primitive vocabulary sorted by digit string, with theta pooled over the samples of each
// primitive in dataset order (demo by demo, segment by segment). Returns code -> index.
std::map<PrimitiveCode, std::size_t> fill_primitives(InstructionPolicy& p,
                                                     std::span<const SegmentedDemo> demos) {
  const std::size_t dof = p.dof;
  std::map<std::string, PrimitiveCode> vocab;
  for (const auto& d : demos) {
    for (const auto& s : d.segments) vocab.emplace(primitive_to_string(s.primitive, dof), s.primitive);
  }
  std::map<PrimitiveCode, std::size_t> index;
  std::vector<VelocityStats> pooled;
  for (const auto& [text, code] : vocab) {
    index[code] = p.primitives.size();
    PrimitiveInfo info;
    info.code = code;
    p.primitives.push_back(info);
    pooled.emplace_back();
  }
  for (const auto& d : demos) {
    for (std::size_t i = 0; i < d.segments.size(); ++i) {
      const std::size_t k = index[d.segments[i].primitive];
      ++p.primitives[k].segments;
      pooled[k].add(d.velocity[i]);
    }
  }
  for (std::size_t k = 0; k < p.primitives.size(); ++k) {
    PrimitiveInfo& info = p.primitives[k];
    const VelocityStats& v = pooled[k];
    info.samples = v.count;
    if (v.count == 0) {
      info.velocity_mean = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof));
      info.velocity_variance = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(dof), 1e-12);
      continue;
    }
    info.velocity_mean = v.mean;
    info.velocity_variance = (v.m2 / static_cast<double>(v.count)).cwiseMax(1e-12);
  }
  return index;
}

// Per segment of one demonstration (z: their subgoals), whether it opened the demonstration
// (SubgoalEdge::openings): from the first motion, while still in the subgoal where the
// demonstration began, through the move that leaves it.
std::vector<bool> opening_segments(std::span<const Segment> segs, std::span<const int> z,
                                   std::size_t dof) {
  std::vector<bool> opens(segs.size(), false);
  const PrimitiveCode still = stationary_primitive(dof);
  std::size_t i = 0;
  while (i < segs.size() && segs[i].primitive == still) ++i;
  for (; i + 1 < segs.size() && z[i] == z.front(); ++i) {
    opens[i] = true;
    if (z[i + 1] != z[i]) break;  // the move that left
  }
  return opens;
}

// An edge's sums divided into means, and its joint arrivals' sample standard deviation (n - 1;
// 0 for a single segment) from the sum of squares; squares null: the edge has no joint arrivals.
void finish_edge(SubgoalEdge& e, const Eigen::VectorXd* squares) {
  const auto n = static_cast<double>(e.count);
  e.duration_mean /= n;
  e.arrival_offset /= n;
  if (squares == nullptr) {
    e.arrival_joints.resize(0);
    return;
  }
  const Eigen::VectorXd sum = e.arrival_joints;
  e.arrival_joints /= n;
  e.arrival_joints_sd = Eigen::VectorXd::Zero(sum.size());
  if (e.count >= 2) {
    e.arrival_joints_sd =
        ((*squares - sum.cwiseProduct(e.arrival_joints)) / (n - 1.0)).cwiseMax(0.0).cwiseSqrt();
  }
}

// Pi, pi(X) and the edges (duration, where the experts arrived) from consecutive segments,
// `assignment` being each segment's subgoal in dataset order.
void fill_transitions(InstructionPolicy& p, std::span<const SegmentedDemo> demos,
                      const std::vector<int>& assignment,
                      std::map<PrimitiveCode, std::size_t>& index) {
  const std::size_t dof = p.dof;
  const auto k = static_cast<Eigen::Index>(p.subgoals.size());
  const auto np = static_cast<Eigen::Index>(p.primitives.size());
  p.subgoal_counts = Eigen::MatrixXd::Zero(k, k);
  p.subgoal_start_counts = Eigen::VectorXd::Zero(k);
  p.transition_counts.assign(static_cast<std::size_t>(k), Eigen::MatrixXd::Zero(np, np));
  p.global_counts = Eigen::MatrixXd::Zero(np, np);
  // Edges keyed by (from, primitive string, to) so that their order is the file's order.
  std::map<std::tuple<std::size_t, std::string, std::size_t>, SubgoalEdge> edges;
  // Per edge, the sum of squared joint arrivals (the variance below); an edge with a segment
  // whose successor carries no joint positions has none.
  std::map<std::tuple<std::size_t, std::string, std::size_t>, Eigen::VectorXd> squares;
  std::set<std::tuple<std::size_t, std::string, std::size_t>> no_joints;
  std::size_t at = 0;
  for (const auto& d : demos) {
    const auto& segs = d.segments;
    const std::size_t base = at;
    at += segs.size();
    if (segs.empty()) continue;
    p.subgoal_start_counts[assignment[base]] += 1.0;
    const std::vector<bool> opens =
        opening_segments(segs, {assignment.data() + base, segs.size()}, dof);
    for (std::size_t i = 0; i + 1 < segs.size(); ++i) {
      const int z0 = assignment[base + i];
      const int z1 = assignment[base + i + 1];
      if (z0 != z1) p.subgoal_counts(z0, z1) += 1.0;
      const auto from = static_cast<std::size_t>(z0), to = static_cast<std::size_t>(z1);
      const std::tuple key{from, primitive_to_string(segs[i].primitive, dof), to};
      SubgoalEdge& e = edges[key];
      const double duration = segs[i].end_time - segs[i].start_time;
      e.from = from;
      e.to = to;
      e.primitive = segs[i].primitive;
      e.duration_mean += duration;  // a sum until divided below
      e.duration_max = std::max(e.duration_max, duration);
      const Subgoal& goal = p.subgoals[to];
      ObjectState arrived =
          to_object_frame(segs[i + 1].start_pose, d.objects[goal.object].position) - goal.mean;
      arrived[3] = std::remainder(arrived[3], 2.0 * std::numbers::pi);
      e.arrival_offset += arrived;  // a sum until divided below
      const Eigen::VectorXd& q = segs[i + 1].start_position;
      if (q.size() != static_cast<Eigen::Index>(dof) || no_joints.contains(key)) {
        no_joints.insert(key);
      } else if (e.count == 0) {
        e.arrival_joints = q;
        squares[key] = q.cwiseAbs2();
      } else {
        e.arrival_joints += q;  // a sum until divided below
        squares[key] += q.cwiseAbs2();
      }
      ++e.count;
      if (opens[i]) ++e.openings;
      const auto a = static_cast<Eigen::Index>(index[segs[i].primitive]);
      const auto b = static_cast<Eigen::Index>(index[segs[i + 1].primitive]);
      p.transition_counts[static_cast<std::size_t>(z1)](a, b) += 1.0;
      p.global_counts(a, b) += 1.0;
    }
  }
  for (auto& [key, e] : edges) {
    finish_edge(e, no_joints.contains(key) ? nullptr : &squares[key]);
    p.edges.push_back(e);
  }
}

// The subgoals and each segment's subgoal (dataset order) by the learner params asks for.
DpmirlResult learn_subgoals(std::span<const SegmentedDemo> demos, std::size_t n_objects,
                            const PolicyParams& params, TrainingReport* report) {
  if (params.subgoal_method == SubgoalMethod::kDpmirl) {
    std::vector<DpmirlInput> inputs;
    for (const SegmentedDemo& d : demos) {
      for (const auto& s : d.segments) inputs.push_back({s.start_pose, d.objects});
    }
    return dpmirl(inputs, n_objects, params.dpmirl);
  }
  // BNIRL's action: the motion from a segment's start to the next segment's start; the last
  // segment of a demo has no successor and is taken as ending where it started.
  std::vector<BnirlInput> inputs;
  for (const SegmentedDemo& d : demos) {
    for (std::size_t i = 0; i < d.segments.size(); ++i) {
      const Pose& end = d.segments[i + 1 < d.segments.size() ? i + 1 : i].start_pose;
      inputs.push_back({d.segments[i].start_pose, end, d.objects});
    }
  }
  BnirlResult b = bnirl(inputs, n_objects, params.bnirl, params.dpmirl);
  DpmirlResult out{b.subgoals, b.assignment};
  if (report) report->bnirl = std::move(b);
  return out;
}

}  // namespace

InstructionPolicy train_policy_from_segments(const RobotModel& robot,
                                             const SegmentationModel& model,
                                             std::span<const SegmentedDemo> demos,
                                             PolicyParams params, TrainingReport* report) {
  if (demos.empty()) throw std::invalid_argument("training needs at least one demonstration");
  if (!(params.smoothing >= 0.0)) throw std::invalid_argument("smoothing must be >= 0");
  const std::size_t dof = robot.dof();
  if (model.dof() != dof) {
    throw std::invalid_argument("segmentation model has " + std::to_string(model.dof()) +
                                " joints, the robot " + std::to_string(dof));
  }

  const std::size_t n_objects = demos[0].objects.size();
  check_training_demos(demos, dof);

  params.segmentation = model.params;
  InstructionPolicy p;
  p.robot_name = robot.name;
  p.dof = dof;
  p.params = params;
  for (const auto& o : demos[0].objects) p.object_names.push_back(o.name);
  p.segmentation = model;

  for (const SegmentedDemo& d : demos) {
    p.summary.samples += d.samples;
    p.summary.segments += d.segments.size();
    p.summary.duration += d.duration;
  }
  p.summary.demos = demos.size();
  if (report) report->bnirl = BnirlResult{};
  DpmirlResult dp = learn_subgoals(demos, n_objects, params, report);
  p.subgoals = dp.subgoals;

  std::map<PrimitiveCode, std::size_t> index = fill_primitives(p, demos);
  fill_transitions(p, demos, dp.assignment, index);
  if (report) {
    report->segments.clear();
    for (const auto& d : demos) report->segments.push_back(d.segments);
    report->dpmirl = std::move(dp);
  }
  return p;
}

InstructionPolicy train_policy(const RobotModel& robot, std::span<const Demonstration> demos,
                               const PolicyParams& params, TrainingReport* report) {
  if (demos.empty()) throw std::invalid_argument("training needs at least one demonstration");
  const SegmentationModel model = fit_segmentation(robot, demos, params.segmentation);
  std::vector<SegmentedDemo> segmented;
  segmented.reserve(demos.size());
  for (std::size_t d = 0; d < demos.size(); ++d) {
    segmented.push_back(segment_for_training(model, demos[d], d));
  }
  return train_policy_from_segments(robot, model, segmented, params, report);
}

}  // namespace coteach
