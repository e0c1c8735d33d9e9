#include "coteach/core/inference.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace coteach {
namespace {
// A subgoal region must beat the active one by this log-likelihood margin (a factor of 4) before
// the active subgoal switches: noise on the boundary of two overlapping regions cannot flicker.
constexpr double kHysteresis = 1.3862943611198906;  // log(4)
}  // namespace

Instructor::Instructor(const InstructionPolicy& policy, const RobotModel& robot,
                       const std::string& pattern)
    : policy_(policy),
      robot_(robot),
      pattern_(robot.find_pattern(pattern)),
      classifier_(policy.segmentation) {
  if (!pattern_) throw std::invalid_argument("robot '" + robot.name + "' has no control pattern '" +
                                             pattern + "'");
  if (policy.dof != robot.dof() || policy.segmentation.dof() != robot.dof()) {
    throw std::invalid_argument("policy has " + std::to_string(policy.dof) + " joints, robot '" +
                                robot.name + "' has " + std::to_string(robot.dof()));
  }
  if (policy.primitives.empty()) throw std::invalid_argument("policy has no primitives");
  for (std::size_t k = 0; k < policy.subgoal_count(); ++k) {
    pi_.push_back(policy.primitive_transitions(k));
    const Eigen::LLT<Eigen::Matrix4d> llt(policy.subgoals[k].covariance);
    inverse_cov_.push_back(llt.solve(Eigen::Matrix4d::Identity()));
    const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
    log_norm_.push_back(-0.5 * (log_det + kPoseDim * std::log(2.0 * std::numbers::pi)));
  }
  sample_period_ = robot.sample_rate > 0 ? 1.0 / robot.sample_rate : 0.04;
  out_.desired_velocity = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot.dof()));
  out_.joystick.assign(pattern_->axes.size(), 0.0);
  out_.ranked.reserve(3);
}

void Instructor::reset(std::span<const TaskObject> objects) {
  if (objects.size() != policy_.object_names.size()) {
    throw std::invalid_argument("task configuration has " + std::to_string(objects.size()) +
                                " objects, the policy expects " +
                                std::to_string(policy_.object_names.size()));
  }
  objects_.assign(objects.begin(), objects.end());
  have_current_ = false;
  started_ = false;
  active_ = -1;
  candidate_ = current_ = previous_ = 0;
  out_ = Instruction{};
  out_.desired_velocity = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot_.dof()));
  out_.joystick.assign(pattern_->axes.size(), 0.0);
  out_.ranked.reserve(3);
}

void Instructor::decide(std::size_t k) {
  const auto& counts = policy_.transition_counts[k];
  auto row_has_data = [&](PrimitiveCode code) -> std::optional<std::size_t> {
    const auto i = policy_.primitive_index(code);
    if (i && counts.row(static_cast<Eigen::Index>(*i)).sum() > 0.0) return i;
    return std::nullopt;
  };
  // The operator's previous primitive: what they do now; when they hold still, what they did
  // before stopping.
  std::optional<std::size_t> prev = row_has_data(current_);
  if (!prev && current_ == stationary_primitive(policy_.dof)) prev = row_has_data(previous_);

  const auto np = static_cast<Eigen::Index>(policy_.primitive_count());
  Eigen::VectorXd probs(np);
  if (prev) {
    probs = pi_[k].row(static_cast<Eigen::Index>(*prev)).transpose();
    probs[static_cast<Eigen::Index>(*prev)] = -1.0;  // never instruct what is being done already
  } else {
    // No evidence for this predecessor here: the primitives experts started from this subgoal.
    const Eigen::VectorXd started = counts.colwise().sum().transpose();
    const double total = started.sum() + policy_.params.smoothing * static_cast<double>(np);
    if (!(total > 0.0)) return;  // nothing known: keep the current instruction
    probs = (started.array() + policy_.params.smoothing) / total;
  }
  out_.ranked.clear();
  for (int r = 0; r < 3 && r < np; ++r) {
    Eigen::Index best = -1;
    for (Eigen::Index i = 0; i < np; ++i) {
      if (probs[i] < 0.0) continue;
      if (best < 0 || probs[i] > probs[best]) best = i;
    }
    if (best < 0) break;
    out_.ranked.push_back(policy_.primitives[static_cast<std::size_t>(best)].code);
    if (r == 0) out_.confidence = probs[best];
    probs[best] = -1.0;
  }
  if (!out_.ranked.empty()) out_.instructed = out_.ranked.front();
}

void Instructor::fill_outputs() {
  const auto idx = policy_.primitive_index(out_.instructed);
  for (std::size_t j = 0; j < robot_.dof(); ++j) {
    const Motion m = primitive_motion(out_.instructed, j);
    double v = 0.0;
    if (m != Motion::kStationary) {
      const double sign = m == Motion::kPositive ? 1.0 : -1.0;
      // theta's mean speed, never with the wrong sign, never slower than the motion floor.
      const double floor_speed =
          policy_.params.segmentation.min_motion_fraction * robot_.joints[j].max_velocity;
      const double mean = idx ? policy_.primitives[*idx].velocity_mean[static_cast<Eigen::Index>(j)]
                              : sign * floor_speed;
      v = sign * std::max(std::abs(mean), floor_speed);
    }
    out_.desired_velocity[static_cast<Eigen::Index>(j)] = v;
  }
  for (std::size_t a = 0; a < pattern_->axes.size(); ++a) {
    const StickAxis& ax = pattern_->axes[a];
    const double vmax = robot_.joints[ax.joint].max_velocity;
    out_.joystick[a] =
        std::clamp(ax.sign * out_.desired_velocity[static_cast<Eigen::Index>(ax.joint)] / vmax,
                   -1.0, 1.0);
  }
}

const Instruction& Instructor::step(double time, const double* velocity, const Pose& pose) {
  if (objects_.empty() && !policy_.object_names.empty()) {
    throw std::logic_error("Instructor::step before reset(objects)");
  }
  const PrimitiveCode before = out_.instructed;
  const bool had_instruction = started_;
  out_.time = time;
  out_.raw = classifier_.classify(velocity);

  // Debounce: a primitive is accepted once it has lasted min_duration (k samples last k periods).
  bool current_changed = false;
  if (!have_current_) {
    candidate_ = current_ = out_.raw;
    candidate_since_ = time;
    have_current_ = true;
    current_changed = true;
  } else {
    if (out_.raw != candidate_) {
      candidate_ = out_.raw;
      candidate_since_ = time;
    }
    if (candidate_ != current_ &&
        time - candidate_since_ + sample_period_ >= policy_.params.segmentation.min_duration - 1e-9) {
      previous_ = current_;
      current_ = candidate_;
      current_changed = true;
    }
  }
  out_.current = current_;

  // Subgoal likelihoods and regions.
  int best = -1;
  double best_ll = -std::numeric_limits<double>::infinity();
  int best_in = -1;
  double best_in_ll = -std::numeric_limits<double>::infinity();
  double active_ll = -std::numeric_limits<double>::infinity();
  bool active_inside = false;
  const double gate = policy_.params.gate_mahalanobis2;
  for (std::size_t k = 0; k < policy_.subgoal_count(); ++k) {
    const Subgoal& g = policy_.subgoals[k];
    const ObjectState d = to_object_frame(pose, objects_[g.object].position) - g.mean;
    const double m2 = d.dot(inverse_cov_[k] * d);
    const double ll = log_norm_[k] - 0.5 * m2;
    if (ll > best_ll) {
      best_ll = ll;
      best = static_cast<int>(k);
    }
    if (m2 <= gate && ll > best_in_ll) {
      best_in_ll = ll;
      best_in = static_cast<int>(k);
    }
    if (static_cast<int>(k) == active_) {
      active_ll = ll;
      active_inside = m2 <= gate;
    }
  }
  const int previous_active = active_;
  if (active_ >= 0 && active_inside) {
    if (best_in >= 0 && best_in != active_ && best_in_ll > active_ll + kHysteresis) active_ = best_in;
  } else {
    active_ = best_in;
  }
  out_.subgoal = active_ >= 0 ? active_ : best;
  out_.in_region = active_ >= 0;

  // Decisions happen on entering a subgoal region, or when the operator's primitive changes
  // inside one; in between the instruction holds (see docs/algorithms.md).
  if (!started_) {
    if (out_.subgoal >= 0) decide(static_cast<std::size_t>(out_.subgoal));
    if (out_.ranked.empty()) out_.instructed = policy_.primitives.front().code;
    started_ = true;
  } else if (active_ >= 0 && (active_ != previous_active || current_changed)) {
    decide(static_cast<std::size_t>(active_));
  } else if (active_ < 0 && current_changed && current_ != out_.instructed) {
    decide(static_cast<std::size_t>(best));
  }

  // Erroneous action: judged when the operator's primitive changes, held while it lasts.
  const PrimitiveCode still = stationary_primitive(policy_.dof);
  if (current_changed) {
    out_.erroneous = false;
    if (current_ != out_.instructed && current_ != still && out_.subgoal >= 0) {
      const auto c = policy_.primitive_index(current_);
      if (!c) {
        out_.erroneous = true;  // no expert ever executed it: probability zero
      } else if (const auto p = policy_.primitive_index(previous_)) {
        const auto& counts = policy_.transition_counts[static_cast<std::size_t>(out_.subgoal)];
        if (counts.row(static_cast<Eigen::Index>(*p)).sum() > 0.0) {
          out_.erroneous = pi_[static_cast<std::size_t>(out_.subgoal)](
                               static_cast<Eigen::Index>(*p), static_cast<Eigen::Index>(*c)) <
                           policy_.params.error_probability;
        }
      }
    }
  }
  if (current_ == out_.instructed) out_.erroneous = false;
  out_.operator_matches = current_ == out_.instructed;
  out_.changed = had_instruction && out_.instructed != before;
  fill_outputs();
  return out_;
}

}  // namespace coteach
