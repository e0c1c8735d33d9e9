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
// [s] How far ahead a motion is followed when judging where it leads: longer than any single
// move of a cycle (experts' segments last up to about 2 s).
constexpr double kLookAhead = 3.0;
// A move must bring the machine at least this much closer (squared Mahalanobis distance, as a
// fraction) to count as leading to a target: smaller gains are noise, or a wait in disguise.
constexpr double kMinGain = 0.2;
// A speed off theta's mean is instructed only where it brings the motion's closest approach
// to the target nearer by at least this much (squared Mahalanobis distance).
constexpr double kAimGain = 0.01;
// [s] Slowest response to an instruction that still counts as a reaction to it (human choice
// reaction times with a hydraulic machine's lag stay well below this).
constexpr double kMaxReaction = 1.0;
// A subgoal reached this many times in one visit to its object is not led to again in that
// visit: the plan is going round a loop the experts leave (they go on to the next object).
constexpr int kMaxVisits = 2;
// [rad] A joint whose arrival the experts' segments of an edge agree on within this standard
// deviation, whatever the placement, is a goal of that move in joint space.
constexpr double kJointGoalSd = 0.15;
// [rad] Step of the numerical Jacobian of the pose.
constexpr double kJacobianStep = 1e-4;
// Fewest segments of an edge whose agreement makes a joint goal: the spread of fewer is no
// evidence (trained on 3 demos of 2 cycles, edges of 3 segments made goals that left the bucket
// curled past the experts' pitch, and the re-plans that followed opened it: 31 % spills
// against 1.6 % without; from 5 on, 1.6 %).
constexpr std::size_t kJointGoalCount = 5;
// A timed move's joint stop lies this many of the experts' standard deviations past the mean
// of their arrivals (a one-sided 98 % bound of a Gaussian): a joint carried beyond it has gone
// where the experts making this move did not.
constexpr double kJointStopSd = 2.0;
// Subgoals the plan may pass through in one decision because the machine is already inside
// them (bounds the chain where several overlap).
constexpr int kMaxHops = 4;

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a == -std::numbers::pi ? std::numbers::pi : a;
}

}  // namespace

std::optional<std::vector<TaskObject>> objects_in_policy_order(const InstructionPolicy& policy,
                                                               std::span<const TaskObject> objects,
                                                               std::string* missing) {
  std::vector<TaskObject> out;
  out.reserve(policy.object_names.size());
  for (const std::string& name : policy.object_names) {
    const auto it = std::find_if(objects.begin(), objects.end(),
                                 [&](const TaskObject& o) { return o.name == name; });
    if (it == objects.end()) {
      if (missing != nullptr) *missing = name;
      return std::nullopt;
    }
    out.push_back(*it);
  }
  return out;
}

const char* plan_event_name(PlanEvent e) {
  switch (e) {
    case PlanEvent::kStart:
      return "start";
    case PlanEvent::kArrived:
      return "arrived";
    case PlanEvent::kBlocked:
      return "blocked";
    case PlanEvent::kNoProgress:
      return "no_progress";
    case PlanEvent::kTimeUp:
      return "time_up";
    case PlanEvent::kAdopted:
      return "adopted";
    case PlanEvent::kLeft:
      return "left";
    case PlanEvent::kRerouted:
      return "rerouted";
    case PlanEvent::kPassed:
      return "passed";
    case PlanEvent::kRestarted:
      return "restarted";
  }
  return "?";
}

const std::vector<PrimitiveCode>& predicted_next(const Instruction& ins) {
  return ins.current != ins.instructed || ins.next_ranked.empty() ? ins.ranked : ins.next_ranked;
}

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
  if (policy.subgoals.empty()) throw std::invalid_argument("policy has no subgoals");
  for (std::size_t k = 0; k < policy.subgoal_count(); ++k) {
    pi_.push_back(policy.primitive_transitions(k));
    const Eigen::LLT<Eigen::Matrix4d> llt(policy.subgoals[k].covariance);
    inverse_cov_.push_back(llt.solve(Eigen::Matrix4d::Identity()));
    const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
    log_norm_.push_back(-0.5 * (log_det + kPoseDim * std::log(2.0 * std::numbers::pi)));
  }
  sample_period_ = robot.sample_rate > 0 ? 1.0 / robot.sample_rate : 0.04;
  min_samples_ = min_duration_samples(policy.params.segmentation.min_duration, sample_period_);
  still_ = stationary_primitive(policy.dof);
  const auto dof = static_cast<Eigen::Index>(robot.dof());
  motion_floor_.resize(dof);
  for (Eigen::Index j = 0; j < dof; ++j) {
    motion_floor_[j] = policy.params.segmentation.min_motion_fraction *
                       robot.joints[static_cast<std::size_t>(j)].max_velocity;
  }
  for (const PrimitiveInfo& info : policy.primitives) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(dof);
    for (Eigen::Index j = 0; j < dof; ++j) {
      const Motion m = primitive_motion(info.code, static_cast<std::size_t>(j));
      if (m == Motion::kStationary) continue;
      const double sign = m == Motion::kPositive ? 1.0 : -1.0;
      // theta's mean speed, never with the wrong sign, never slower than the motion floor.
      v[j] = sign * std::max(std::abs(info.velocity_mean[j]), motion_floor_[j]);
    }
    velocity_.push_back(std::move(v));
  }
  edge_begin_.assign(policy.subgoal_count() + 1, policy.edges.size());
  for (std::size_t e = policy.edges.size(); e-- > 0;) edge_begin_[policy.edges[e].from] = e;
  for (std::size_t k = policy.subgoal_count(); k-- > 0;) {
    edge_begin_[k] = std::min(edge_begin_[k], edge_begin_[k + 1]);
  }
  subgoal_pi_ = policy.subgoal_transitions();
  // Per subgoal, the experts' time in holds and moves that stay there, per move that leaves it.
  stay_budget_.assign(policy.subgoal_count(), 0.0);
  std::vector<double> departures(policy.subgoal_count(), 0.0);
  for (const SubgoalEdge& e : policy.edges) {
    if (e.to == e.from) {
      stay_budget_[e.from] += static_cast<double>(e.count) * e.duration_mean;
    } else {
      departures[e.from] += static_cast<double>(e.count);
    }
  }
  for (std::size_t k = 0; k < stay_budget_.size(); ++k) {
    stay_budget_[k] /= std::max(1.0, departures[k]);
  }
  out_.desired_velocity = Eigen::VectorXd::Zero(dof);
  out_.joystick.assign(pattern_->axes.size(), 0.0);
  out_.ranked.reserve(3);
  out_.next_ranked.reserve(3);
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
  candidate_samples_ = 0;
  from_ = 0;
  visits_.assign(policy_.subgoal_count(), 0);
  visits_object_ = std::numeric_limits<std::size_t>::max();
  stay_time_ = 0.0;
  opening_ = false;
  opening_from_ = 0;
  plan_prev_ = 0;
  expert_move_ = 0;
  replaced_ = 0;
  replaced_at_ = -std::numeric_limits<double>::infinity();
  adopted_checked_ = true;
  refused_ = 0;
  refused_target_ = -1;
  reaction_ = policy_.params.guidance.reaction_prior;
  awaiting_response_ = false;
  out_ = Instruction{};
  out_.desired_velocity = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(robot_.dof()));
  out_.joystick.assign(pattern_->axes.size(), 0.0);
  out_.ranked.reserve(3);
  out_.next_ranked.reserve(3);
}

ObjectState Instructor::state_in(std::size_t k, const ObjectState& point, const Pose& pose) const {
  const Subgoal& g = policy_.subgoals[k];
  ObjectState d = to_object_frame(pose, objects_[g.object].position) - point;
  d[3] = wrap_angle(d[3]);
  return d;
}

double Instructor::mahalanobis2(std::size_t k, const ObjectState& point, const Pose& pose) const {
  const ObjectState d = state_in(k, point, pose);
  return d.dot(inverse_cov_[k] * d);
}

double Instructor::approach_rate(std::size_t k, const ObjectState& point,
                                 const Eigen::VectorXd& v, const Eigen::VectorXd& q) const {
  const Eigen::VectorXd ahead = q + sample_period_ * v;
  return (mahalanobis2(k, point, robot_.forward_kinematics(ahead)) -
          mahalanobis2(k, point, robot_.forward_kinematics(q))) /
         sample_period_;
}

Instructor::Reach Instructor::reach(std::size_t k, const ObjectState& point,
                                    const Eigen::VectorXd& v, const Eigen::VectorXd& q,
                                    double horizon) const {
  Reach r;
  r.best_m2 = mahalanobis2(k, point, robot_.forward_kinematics(q));
  r.enter_time = r.best_m2 <= policy_.params.guidance.arrive_mahalanobis2
                     ? 0.0
                     : std::numeric_limits<double>::infinity();
  Eigen::VectorXd at = q;
  const int steps = static_cast<int>(std::ceil(horizon / sample_period_ - 1e-9));
  for (int s = 1; s <= steps; ++s) {
    for (Eigen::Index j = 0; j < at.size(); ++j) {
      const JointSpec& spec = robot_.joints[static_cast<std::size_t>(j)];
      at[j] = std::clamp(at[j] + v[j] * sample_period_, spec.min_position, spec.max_position);
    }
    const double m2 = mahalanobis2(k, point, robot_.forward_kinematics(at));
    const double t = s * sample_period_;
    if (m2 < r.best_m2) {
      r.best_m2 = m2;
      r.best_time = t;
    }
    if (m2 <= policy_.params.guidance.arrive_mahalanobis2 && std::isinf(r.enter_time)) {
      r.enter_time = t;
    }
    if (m2 > r.best_m2 * 4.0 + 1.0) break;  // well past the closest approach
  }
  return r;
}

Eigen::VectorXd Instructor::advance(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                    double dt) const {
  Eigen::VectorXd out = q + dt * v;
  for (Eigen::Index j = 0; j < out.size(); ++j) {
    const JointSpec& spec = robot_.joints[static_cast<std::size_t>(j)];
    out[j] = std::clamp(out[j], spec.min_position, spec.max_position);
  }
  return out;
}

Eigen::VectorXd Instructor::aimed(std::size_t i, std::size_t k, const ObjectState& point,
                                  const Eigen::VectorXd& q) const {
  Eigen::VectorXd v = velocity_[i];
  const PrimitiveInfo& info = policy_.primitives[i];
  if (info.velocity_variance.size() != v.size()) return v;
  double best = reach(k, point, v, q, kLookAhead).best_m2;
  // Coordinate search over the experts' spread of each moving joint's speed.
  for (int pass = 0; pass < 2; ++pass) {
    for (Eigen::Index j = 0; j < v.size(); ++j) {
      if (v[j] == 0.0) continue;
      const double sign = v[j] > 0.0 ? 1.0 : -1.0;
      const double floor_speed = motion_floor_[j];
      const double top =
          std::max(floor_speed, robot_.joints[static_cast<std::size_t>(j)].max_velocity);
      const double mean = std::abs(info.velocity_mean[j]);
      const double sd = std::sqrt(std::max(0.0, info.velocity_variance[j]));
      for (const double f : {-1.0, -0.5, 0.5, 1.0}) {
        Eigen::VectorXd trial = v;
        trial[j] = sign * std::clamp(mean + f * sd, floor_speed, top);
        if (trial[j] == v[j]) continue;
        const double m2 = reach(k, point, trial, q, kLookAhead).best_m2;
        if (m2 < best - kAimGain) {
          best = m2;
          v = trial;
        }
      }
    }
  }
  return v;
}

bool Instructor::blocked(std::size_t i, const Eigen::VectorXd& q) const {
  for (std::size_t j = 0; j < robot_.dof(); ++j) {
    const double v = velocity_[i][static_cast<Eigen::Index>(j)];
    const double next = q[static_cast<Eigen::Index>(j)] + v * sample_period_;
    if ((v > 0.0 && next >= robot_.joints[j].max_position) ||
        (v < 0.0 && next <= robot_.joints[j].min_position)) {
      return true;
    }
  }
  return false;
}

bool Instructor::has_data(std::size_t k, PrimitiveCode prev) const {
  const auto i = policy_.primitive_index(prev);
  return i && policy_.transition_counts[k].row(static_cast<Eigen::Index>(*i)).sum() > 0.0;
}

Eigen::VectorXd Instructor::next_probabilities(std::size_t k, PrimitiveCode prev) const {
  const auto& counts = policy_.transition_counts[k];
  const auto np = static_cast<Eigen::Index>(policy_.primitive_count());
  if (const auto i = policy_.primitive_index(prev);
      i && counts.row(static_cast<Eigen::Index>(*i)).sum() > 0.0) {
    Eigen::VectorXd probs = pi_[k].row(static_cast<Eigen::Index>(*i)).transpose();
    probs[static_cast<Eigen::Index>(*i)] = 0.0;
    return probs;
  }
  // No evidence for this predecessor here: the primitives experts started from this subgoal.
  const Eigen::VectorXd started = counts.colwise().sum().transpose();
  const double total = started.sum() + policy_.params.smoothing * static_cast<double>(np);
  if (!(total > 0.0)) return Eigen::VectorXd::Constant(np, 1.0 / static_cast<double>(np));
  return (started.array() + policy_.params.smoothing) / total;
}

bool Instructor::excluded(PrimitiveCode code) const {
  return code == replaced_ && now_ - replaced_at_ < policy_.params.guidance.reversal_window;
}

void Instructor::candidates_at(std::size_t from, PrimitiveCode prev, const Eigen::VectorXd& q,
                               int only_target, std::vector<Candidate>& out, bool under_way,
                               bool opening) const {
  out.clear();
  std::size_t openings = 0;  // the experts' opening moves from here (SubgoalEdge::openings)
  if (opening) {
    for (std::size_t e = edge_begin_[from]; e < edge_begin_[from + 1]; ++e) {
      openings += policy_.edges[e].openings;
    }
    if (openings == 0) return;
  }
  const GuidanceParams& g = policy_.params.guidance;
  const Eigen::VectorXd probs = next_probabilities(from, prev);
  // Without evidence for the previous primitive here, Pi says where the experts went next.
  const bool by_subgoal = !has_data(from, prev);
  const Eigen::MatrixXd& pi = subgoal_pi_;
  const Pose pose = robot_.forward_kinematics(q);
  // Holds and moves inside the subgoal describe what experts do there: only while the machine
  // is there too.
  const bool inside = mahalanobis2(from, pose) <= g.stay_mahalanobis2;
  for (std::size_t e = edge_begin_[from]; e < edge_begin_[from + 1]; ++e) {
    const SubgoalEdge& edge = policy_.edges[e];
    const std::size_t i = *policy_.primitive_index(edge.primitive);
    // P(primitive | from, prev) P(to | from, primitive), or, by subgoal,
    // Pi(from, to) P(primitive | from, to): shares of the experts' moves from here.
    std::size_t share = 0;
    for (std::size_t f = edge_begin_[from]; f < edge_begin_[from + 1]; ++f) {
      const SubgoalEdge& other = policy_.edges[f];
      const bool same = by_subgoal ? other.to == edge.to : other.primitive == edge.primitive;
      if (same) share += other.count;
    }
    Candidate c;
    c.primitive = edge.primitive;
    const double first =
        by_subgoal ? (edge.to == from ? 0.0
                                      : pi(static_cast<Eigen::Index>(from),
                                           static_cast<Eigen::Index>(edge.to)))
                   : probs[static_cast<Eigen::Index>(i)];
    c.weight = first * static_cast<double>(edge.count) / static_cast<double>(share);
    if (opening) {
      // How the experts opened their demonstrations here: the share of their openings.
      if (edge.openings == 0) continue;
      c.weight = static_cast<double>(edge.openings) / static_cast<double>(openings);
    }
    if (!executable(edge, q, pose, inside, only_target, under_way, c)) continue;
    // One candidate per primitive: its most likely destination.
    auto same = std::find_if(out.begin(), out.end(),
                             [&](const Candidate& o) { return o.primitive == c.primitive; });
    if (same == out.end()) {
      out.push_back(c);
    } else if (c.weight > same->weight) {
      *same = c;
    }
  }
  // Best first; ties keep edge order (primitive string, then destination), so it is deterministic.
  std::stable_sort(out.begin(), out.end(),
                   [](const Candidate& a, const Candidate& b) { return a.weight > b.weight; });
}

bool Instructor::executable(const SubgoalEdge& edge, const Eigen::VectorXd& q, const Pose& pose,
                            bool inside, int only_target, bool under_way, Candidate& c) const {
  const GuidanceParams& g = policy_.params.guidance;
  const std::size_t i = *policy_.primitive_index(edge.primitive);
  const std::size_t from = edge.from;
  const bool hold = edge.primitive == still_;
  if (hold || edge.to == from) {
    // A hold, or a move that stays inside its subgoal: no destination to lead to, it lasts as
    // long as the experts' did. Timed instructions fill a stay only for as long as the experts'
    // stays lasted: past that, following the most likely move inside goes round a loop (stroke,
    // tap, pause, stroke ...) that the experts leave, and only the moves that lead on are left.
    if (only_target >= 0 || !inside || stay_time_ >= stay_budget_[from] ||
        excluded(edge.primitive) || (hold ? edge.duration_mean < g.min_hold : blocked(i, q))) {
      return false;
    }
    c.timed = true;
    c.duration = edge.duration_mean;
    c.target = static_cast<int>(from);
    c.point = policy_.subgoals[from].mean;
    if (!hold) {
      // A joint the experts consistently end this move at carries the move there, however long
      // it takes (up to their longest): the backhoe's curl that retains the load is a move
      // inside the subgoal where the bucket fills.
      c.joint_goal = joint_goals(edge, i, q);
      c.joint_deadline = edge.duration_max;
      c.joint_stop = joint_stops(edge, i);
    }
    return true;
  }
  if (only_target >= 0 && edge.to != static_cast<std::size_t>(only_target)) return false;
  if (excluded(edge.primitive) || blocked(i, q)) return false;
  // An instruction given up because the operator would not do it (restarted) is not given
  // again, toward the same target, until the plan reaches a subgoal.
  if (edge.primitive == refused_ && static_cast<int>(edge.to) == refused_target_) return false;
  // A subgoal reached this often since the plan came to this object is a loop (k12 -> k14
  // -> k12 ...) that the experts leave: do not lead back into it.
  if (only_target < 0 && visits_[edge.to] >= kMaxVisits) return false;
  // Toward where the experts making this move arrived.
  const ObjectState point = policy_.subgoals[edge.to].mean + edge.arrival_offset;
  const double m2 = mahalanobis2(edge.to, point, pose);
  if (m2 <= g.arrive_mahalanobis2) return false;  // already there
  // A move shorter than the operator's reaction would be overshot, unless it is already
  // under way (the operator's own move being adopted).
  const auto leads_there = [&](const Eigen::VectorXd& v) {
    const Reach r = reach(edge.to, point, v, q, kLookAhead);
    return r.best_m2 <= (1.0 - kMinGain) * m2 && (under_way || r.best_time >= lead());
  };
  // At the experts' mean speeds, or else at speeds within their spread aimed at the target.
  if (!leads_there(velocity_[i])) {
    c.aim = aimed(i, edge.to, point, q);
    if (!leads_there(c.aim)) return false;
  }
  c.target = static_cast<int>(edge.to);
  c.point = point;
  c.joint_goal = joint_goals(edge, i, q);
  c.joint_deadline = edge.duration_max;
  return true;
}

Eigen::VectorXd Instructor::joint_goals(const SubgoalEdge& e, std::size_t i,
                                        const Eigen::VectorXd& q) const {
  if (e.arrival_joints.size() != q.size() || e.count < kJointGoalCount) return {};
  Eigen::VectorXd goal = Eigen::VectorXd::Constant(q.size(), std::nan(""));
  bool any = false;
  const ObjectState point = policy_.subgoals[e.to].mean + e.arrival_offset;
  const ObjectState here = state_in(e.to, point, robot_.forward_kinematics(q));
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    const double v = velocity_[i][j];
    const double sd = e.arrival_joints_sd[j];
    if (v == 0.0 || !(sd <= kJointGoalSd)) continue;
    // The joint's angle is the goal only where it is the tighter description of where the
    // experts stopped: the subgoal's spread, seen along this joint's motion (1 / |J_j| in
    // Mahalanobis units), is wider than the experts' spread of the angle itself.
    Eigen::VectorXd moved = q;
    moved[j] += kJacobianStep;
    const ObjectState d =
        (state_in(e.to, point, robot_.forward_kinematics(moved)) - here) / kJacobianStep;
    const double along = std::sqrt(d.dot(inverse_cov_[e.to] * d));
    if (!(sd * along < 1.0)) continue;
    const double s = v > 0.0 ? 1.0 : -1.0;
    const double near = e.arrival_joints[j] - s * sd;
    if (s * (near - q[j]) <= 0.0) continue;  // already there or past: no goal
    goal[j] = near;
    any = true;
  }
  return any ? goal : Eigen::VectorXd();
}

Eigen::VectorXd Instructor::joint_stops(const SubgoalEdge& e, std::size_t i) const {
  const auto n = static_cast<Eigen::Index>(robot_.dof());
  if (e.arrival_joints.size() != n || e.count < kJointGoalCount) return {};
  Eigen::VectorXd stop = Eigen::VectorXd::Constant(n, std::nan(""));
  bool any = false;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double v = velocity_[i][j];
    const double sd = e.arrival_joints_sd[j];
    if (v == 0.0 || !(sd <= kJointGoalSd)) continue;
    stop[j] = e.arrival_joints[j] + (v > 0.0 ? 1.0 : -1.0) * kJointStopSd * sd;
    any = true;
  }
  return any ? stop : Eigen::VectorXd();
}

bool Instructor::joint_stop_passed(const Eigen::VectorXd& q, const Eigen::VectorXd& v) const {
  if (joint_stop_.size() != q.size()) return false;
  const auto i = *policy_.primitive_index(out_.instructed);
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    if (std::isnan(joint_stop_[j])) continue;
    const double s = velocity_[i][j] > 0.0 ? 1.0 : -1.0;
    if (s * (q[j] + v[j] * lead() - joint_stop_[j]) > 0.0) return true;
  }
  return false;
}

bool Instructor::joint_goal_pending(const Eigen::VectorXd& q, const Eigen::VectorXd& v) const {
  if (joint_goal_.size() != q.size() || now_ >= joint_until_) return false;
  const auto i = *policy_.primitive_index(out_.instructed);
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    if (std::isnan(joint_goal_[j])) continue;
    const double s = velocity_[i][j] > 0.0 ? 1.0 : -1.0;
    if (s * (joint_goal_[j] - (q[j] + v[j] * lead())) > 0.0) return true;
  }
  return false;
}

bool Instructor::closed_loop(int target, const ObjectState& point, const Eigen::VectorXd& q,
                             Candidate& out) const {
  // a_CL: of every primitive the experts used, the one whose motion gets closest to the target.
  const auto k = static_cast<std::size_t>(target);
  double best = (1.0 - kMinGain) * mahalanobis2(k, point, robot_.forward_kinematics(q));
  bool found = false;
  for (std::size_t i = 0; i < policy_.primitive_count(); ++i) {
    const PrimitiveCode code = policy_.primitives[i].code;
    if (code == still_ || excluded(code) || blocked(i, q)) continue;
    const Reach r = reach(k, point, velocity_[i], q, kLookAhead);
    // A move shorter than the operator's reaction would be overshot: not worth instructing.
    if (r.best_m2 < best && r.best_time >= lead()) {
      best = r.best_m2;
      out.primitive = code;
      out.target = target;
      out.weight = 1.0;
      out.timed = false;
      out.point = point;
      out.corrective = true;
      found = true;
    }
  }
  return found;
}

void Instructor::instruct(const Candidate& c, std::span<const Candidate> ranked, PlanEvent why,
                          const Eigen::VectorXd& q) {
  if (c.primitive != out_.instructed) {
    replaced_ = out_.instructed;
    replaced_at_ = now_;
    // An instruction the operator is already executing (an adopted move, a late operator's
    // move the plan has caught up with) shows no reaction to the screen: none is measured.
    awaiting_response_ = out_.raw != c.primitive;
  }
  out_.instructed = c.primitive;
  if (!c.corrective) expert_move_ = c.primitive;
  out_.event = why;
  out_.ranked.clear();
  double total = 0.0;
  for (const Candidate& r : ranked) total += r.weight;
  out_.confidence = total > 0.0 ? c.weight / total : 1.0;
  out_.ranked.push_back(c.primitive);
  for (const Candidate& r : ranked) {
    if (out_.ranked.size() >= 3) break;
    if (r.primitive != c.primitive) out_.ranked.push_back(r.primitive);
  }
  InstructionTarget& t = out_.target;
  t.subgoal = c.target;
  t.object = policy_.subgoals[static_cast<std::size_t>(c.target)].object;
  t.pose = c.point;
  point_ = c.point;
  t.timed = c.timed;
  until_ = now_ + c.duration;
  since_ = now_;
  closest_m2_ = std::numeric_limits<double>::infinity();
  closer_at_ = now_;
  if (c.timed) stay_time_ += c.duration;
  joint_goal_ = c.joint_goal;
  joint_stop_ = c.joint_stop;
  // The speeds to instruct: theta's mean for a timed instruction, aimed at the target for a
  // move toward one (a hold of a policy without a stationary primitive has none).
  const auto i = policy_.primitive_index(c.primitive);
  if (!i) {
    aim_ = Eigen::VectorXd::Zero(q.size());
  } else if (c.timed) {
    aim_ = velocity_[*i];
  } else {
    aim_ = c.aim.size() == q.size() ? c.aim
                                    : aimed(*i, static_cast<std::size_t>(c.target), c.point, q);
  }
  joint_start_ = q;
  joint_until_ = now_ + c.joint_deadline + lead();
  start_distance_ = std::sqrt(
      mahalanobis2(static_cast<std::size_t>(c.target), point_, robot_.forward_kinematics(q)));
  adopted_checked_ = false;
  fill_next();
}

void Instructor::plan_from(std::size_t from, PrimitiveCode prev, PlanEvent why,
                           const Eigen::VectorXd& q) {
  const Pose pose = robot_.forward_kinematics(q);
  for (int hop = 0;; ++hop) {
    from_ = from;
    plan_prev_ = prev;
    out_.from_object = policy_.subgoals[from].object;
    const bool reached = why == PlanEvent::kArrived || why == PlanEvent::kRerouted;
    if (reached || why == PlanEvent::kStart || why == PlanEvent::kRestarted) {
      if (out_.from_object != visits_object_) {  // a new visit to an object: its loops start over
        std::fill(visits_.begin(), visits_.end(), 0);
        visits_object_ = out_.from_object;
      }
      ++visits_[from];
      stay_time_ = 0.0;
    }
    if (reached && from != opening_from_) opening_ = false;
    if (reached) refused_target_ = -1;
    std::vector<Candidate> cands;
    // Until the plan has left the subgoal where the episode began, the experts' openings there
    // lead (every demonstration began empty-handed; the pose alone cannot tell an empty bucket
    // from a loaded one); where none applies, their moves there in general.
    if (opening_ && from == opening_from_) {
      candidates_at(from, prev, q, -1, cands, false, true);
    }
    if (cands.empty()) candidates_at(from, prev, q, -1, cands);
    if (!cands.empty()) {
      instruct(cands.front(), cands, why, q);
      return;
    }
    // Nothing the experts did here helps from this state: close the distance to the subgoals
    // that Pi says follow this one, most likely first.
    const Eigen::MatrixXd& pi = subgoal_pi_;
    std::vector<std::size_t> order;
    for (std::size_t k = 0; k < policy_.subgoal_count(); ++k) {
      if (k != from) order.push_back(k);
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return pi(static_cast<Eigen::Index>(from), static_cast<Eigen::Index>(a)) >
             pi(static_cast<Eigen::Index>(from), static_cast<Eigen::Index>(b));
    });
    int there = -1;  // a subgoal the experts went on to from here, and the machine is already at
    for (const std::size_t k : order) {
      if (mahalanobis2(k, pose) <= policy_.params.guidance.arrive_mahalanobis2) {
        if (hop < kMaxHops && visits_[k] < kMaxVisits &&
            policy_.subgoal_counts(static_cast<Eigen::Index>(from),
                                   static_cast<Eigen::Index>(k)) > 0.0) {
          there = static_cast<int>(k);
          break;
        }
        continue;
      }
      Candidate c;
      if (closed_loop(static_cast<int>(k), policy_.subgoals[k].mean, q, c)) {
        instruct(c, std::span<const Candidate>(&c, 1), why, q);
        return;
      }
    }
    if (there < 0) break;
    // Already where the experts went next (neighbouring subgoals overlap): that subgoal is
    // reached, and the plan goes on from it instead of steering back to one it has left.
    from = static_cast<std::size_t>(there);
    why = PlanEvent::kArrived;
  }
  // No motion brings the machine closer to any subgoal: hold, and look again after a while.
  Candidate hold;
  hold.primitive = still_;
  hold.target = static_cast<int>(from_);
  hold.timed = true;
  hold.duration = policy_.params.guidance.min_hold;
  hold.weight = 1.0;
  hold.point = policy_.subgoals[from_].mean;
  instruct(hold, std::span<const Candidate>(&hold, 1), why, q);
}

void Instructor::replan_toward_target(PlanEvent why, const Eigen::VectorXd& q) {
  const int target = out_.target.subgoal;
  std::vector<Candidate> cands;
  candidates_at(from_, plan_prev_, q, target, cands);
  if (!cands.empty()) {
    instruct(cands.front(), cands, why, q);
    return;
  }
  Candidate c;
  if (closed_loop(target, point_, q, c)) {
    instruct(c, std::span<const Candidate>(&c, 1), why, q);
    return;
  }
  // Nothing brings the machine closer: this is as near as it gets, so the target counts as
  // reached and the plan moves on.
  plan_from(static_cast<std::size_t>(target), arrived_with(), PlanEvent::kArrived, q);
}

PrimitiveCode Instructor::arrived_with() const {
  // Until the opening is done, a correction that brought the machine to the opening move's
  // target, where no expert ever arrived with it, stands for that move: what the experts did
  // after their openings carries on (on the backhoe the first dig, where the Pi fallback sent
  // the bucket from the heap straight to the curl and it filled nothing).
  const auto target = static_cast<std::size_t>(out_.target.subgoal);
  const bool corrected = expert_move_ != 0 && expert_move_ != out_.instructed;
  if (opening_ && corrected && !has_data(target, out_.instructed)) return expert_move_;
  return out_.instructed;
}

void Instructor::fill_next() {
  out_.next_ranked.clear();
  const auto k = static_cast<std::size_t>(out_.target.subgoal);
  Eigen::VectorXd probs = next_probabilities(k, out_.instructed);
  // Only what the plan would instruct there: moves, and holds long enough.
  Eigen::VectorXd usable = Eigen::VectorXd::Constant(probs.size(), -1.0);
  for (std::size_t e = edge_begin_[k]; e < edge_begin_[k + 1]; ++e) {
    const SubgoalEdge& edge = policy_.edges[e];
    const bool ok =
        edge.primitive != still_ || edge.duration_mean >= policy_.params.guidance.min_hold;
    const auto i = static_cast<Eigen::Index>(*policy_.primitive_index(edge.primitive));
    if (ok && edge.primitive != out_.instructed) usable[i] = probs[i];
  }
  for (int r = 0; r < 3; ++r) {
    Eigen::Index best = -1;
    for (Eigen::Index i = 0; i < usable.size(); ++i) {
      if (usable[i] >= 0.0 && (best < 0 || usable[i] > usable[best])) best = i;
    }
    if (best < 0) break;
    out_.next_ranked.push_back(policy_.primitives[static_cast<std::size_t>(best)].code);
    usable[best] = -1.0;
  }
}

void Instructor::fill_forecast() {
  out_.forecast.clear();
  const auto k = static_cast<std::size_t>(out_.subgoal);
  // The operator's previous primitive: what they do now; when they hold still, what they did
  // before stopping.
  PrimitiveCode prev = current_;
  if (!has_data(k, prev) && current_ == still_ && has_data(k, previous_)) prev = previous_;
  Eigen::VectorXd probs = next_probabilities(k, prev);
  if (const auto i = policy_.primitive_index(prev)) probs[static_cast<Eigen::Index>(*i)] = -1.0;
  for (int r = 0; r < 3; ++r) {
    Eigen::Index best = -1;
    for (Eigen::Index i = 0; i < probs.size(); ++i) {
      if (probs[i] >= 0.0 && (best < 0 || probs[i] > probs[best])) best = i;
    }
    if (best < 0) break;
    out_.forecast.push_back(policy_.primitives[static_cast<std::size_t>(best)].code);
    probs[best] = -1.0;
  }
}

void Instructor::fill_outputs(const Eigen::VectorXd& q, const Pose& pose) {
  InstructionTarget& t = out_.target;
  const auto k = static_cast<std::size_t>(t.subgoal);
  const ObjectState d = state_in(k, point_, pose);
  t.offset = -d;
  t.distance = d.head<3>().norm();
  t.pitch_error = -d[3];
  const double distance = std::sqrt(d.dot(inverse_cov_[k] * d));
  const double arrive = std::sqrt(policy_.params.guidance.arrive_mahalanobis2);
  t.progress = start_distance_ > arrive
                   ? std::clamp((start_distance_ - distance) / (start_distance_ - arrive), 0.0, 1.0)
                   : 1.0;
  // While a joint goal holds the move, the move ends there: progress is the share of the way
  // the furthest-behind goal joint has come (the pose may already be at, or past, its target).
  t.joint_to_go.resize(0);
  if (joint_goal_.size() == q.size() && now_ < joint_until_) {
    const auto i = *policy_.primitive_index(out_.instructed);
    t.joint_to_go = Eigen::VectorXd::Zero(q.size());
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      if (std::isnan(joint_goal_[j])) continue;
      const double s = velocity_[i][j] > 0.0 ? 1.0 : -1.0;
      t.joint_to_go[j] = std::max(0.0, s * (joint_goal_[j] - q[j]));
    }
    if (t.joint_to_go.isZero()) t.joint_to_go.resize(0);
    double least = 1.0;
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      const double span = joint_goal_[j] - joint_start_[j];
      if (std::isnan(joint_goal_[j]) || span == 0.0) continue;
      least = std::min(least, std::clamp((q[j] - joint_start_[j]) / span, 0.0, 1.0));
    }
    if (least < 1.0) t.progress = least;
  }
  t.time_remaining = t.timed ? std::max(0.0, until_ - now_) : 0.0;

  const auto idx = policy_.primitive_index(out_.instructed);
  double scale = 1.0;
  if (idx && !t.timed && distance > arrive) {
    // Ramp down near the target: the predicted time of arrival at the instructed speeds, over the
    // ramp's window, so that an operator who follows the bars late still stops near it.
    const double rate = approach_rate(k, point_, aim_, q);  // d(m2)/dt
    if (rate < 0.0) {
      const double time_to_go = (distance - arrive) / (-rate / (2.0 * distance));
      const GuidanceParams& g = policy_.params.guidance;
      // The ramp lasts the operator's measured reaction time (screen to machine motion), at
      // most approach_time: the delay it makes up for is the operator's own.
      const double window = std::min(g.approach_time, lead());
      if (window > 0.0) {
        scale = std::clamp(time_to_go / window, g.min_speed_fraction, 1.0);
      }
    }
  }
  if (idx) {
    out_.desired_velocity = aim_ * scale;
    // Joints that the experts' next move there keeps moving the same way do not slow down:
    // the experts' segments end where the set of moving joints changes, not where every joint
    // stops.
    if (scale < 1.0 && !out_.next_ranked.empty()) {
      const auto next = policy_.primitive_index(out_.next_ranked.front());
      if (next) {
        for (Eigen::Index j = 0; j < out_.desired_velocity.size(); ++j) {
          if (aim_[j] * velocity_[*next][j] > 0.0) {
            out_.desired_velocity[j] = aim_[j];
          }
        }
      }
    }
  } else {
    out_.desired_velocity.setZero();
  }
  out_.joystick = pattern_->deflections(robot_.joints, out_.desired_velocity);
}

const Instruction& Instructor::step(double time, const double* position, const double* velocity) {
  if (objects_.empty() && !policy_.object_names.empty()) {
    throw std::logic_error("Instructor::step before reset(objects)");
  }
  const PrimitiveCode before = out_.instructed;
  const bool had_instruction = started_;
  now_ = time;
  out_.time = time;
  out_.raw = classifier_.classify(velocity);
  const Eigen::Map<const Eigen::VectorXd> qmap(position, static_cast<Eigen::Index>(robot_.dof()));
  const Eigen::VectorXd q = qmap;
  const Pose pose = robot_.forward_kinematics(q);
  const bool current_changed = debounce(time);
  out_.current = current_;
  const Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(velocity, q.size());
  note_response();
  const auto [previous_subgoal, most_likely] = update_subgoal(pose);
  if (current_changed || out_.subgoal != previous_subgoal) fill_forecast();
  if (current_changed) judge_erroneous(had_instruction);

  // The plan: do `instructed` until the target is reached (docs/algorithms.md, section 4).
  if (!started_) {
    opening_from_ = opening_subgoal(pose, q, most_likely);
    opening_ = true;
    plan_from(opening_from_, current_, PlanEvent::kStart, q);
    started_ = true;
  } else if (out_.target.timed) {
    advance_timed(time, q, v, pose);
  } else {
    advance_toward_target(time, q, v, pose);
  }

  if (current_ == out_.instructed) out_.erroneous = false;
  out_.operator_matches = current_ == out_.instructed;
  out_.changed = had_instruction && out_.instructed != before;
  fill_outputs(q, pose);
  return out_;
}

// Debounce: a primitive is accepted once it has lasted min_duration (k samples last k periods).
// True when the accepted primitive changed on this sample.
bool Instructor::debounce(double time) {
  bool current_changed = false;
  if (!have_current_) {
    candidate_ = current_ = out_.raw;
    candidate_samples_ = 1;
    current_since_ = time;
    have_current_ = true;
    current_changed = true;
  } else {
    if (out_.raw != candidate_) {
      candidate_ = out_.raw;
      candidate_samples_ = 0;
    }
    ++candidate_samples_;
    if (candidate_ != current_ && candidate_samples_ >= min_samples_) {
      previous_ = current_;
      current_ = candidate_;
      current_since_ = time;
      current_changed = true;
      adopted_checked_ = false;
    }
  }
  return current_changed;
}

void Instructor::note_response() {
  if (awaiting_response_ && out_.raw == out_.instructed) {
    // Reaction time: from the instruction change to the first sample that shows it executed.
    // Later than kMaxReaction it is not a response to the screen (an operator who does not
    // follow it, or does so by chance), so it does not count.
    if (now_ - since_ <= kMaxReaction) reaction_ += 0.3 * (now_ - since_ - reaction_);
    awaiting_response_ = false;
  }
}

// Subgoal likelihoods and regions: the active subgoal, with hysteresis. Returns the subgoal of
// the previous sample and the most likely subgoal of this one, inside a region or not.
// Where an episode's plan begins: the posterior over subgoals with the experts' first subgoals
// as the prior (Pi's initial distribution, add-one smoothed), as in an HMM's first state. The
// pose alone cannot tell a loaded bucket lifting off the pile from an empty one at rest there;
// the experts' episodes all begin empty, so where they began weighs in.
double Instructor::log_likelihood(std::size_t k, const Pose& pose) const {
  return log_norm_[k] - 0.5 * mahalanobis2(k, pose);
}

std::size_t Instructor::start_subgoal(const Pose& pose, int most_likely) const {
  const Eigen::VectorXd& starts = policy_.subgoal_start_counts;
  if (starts.size() != static_cast<Eigen::Index>(policy_.subgoal_count()) || starts.sum() <= 0.0) {
    return static_cast<std::size_t>(most_likely);
  }
  const double total = starts.sum() + static_cast<double>(starts.size());
  std::size_t best = static_cast<std::size_t>(most_likely);
  double best_lp = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < policy_.subgoal_count(); ++k) {
    const double prior = (starts[static_cast<Eigen::Index>(k)] + 1.0) / total;
    const double lp = std::log(prior) + log_likelihood(k, pose);
    if (lp > best_lp) {
      best_lp = lp;
      best = k;
    }
  }
  return best;
}

// The subgoal an episode's plan opens from: of the subgoals where the experts' demonstrations
// began, the most likely (the start prior and the pose, as in start_subgoal) from which one of
// their openings leads on from this state; else start_subgoal's choice.
std::size_t Instructor::opening_subgoal(const Pose& pose, const Eigen::VectorXd& q,
                                        int most_likely) const {
  const Eigen::VectorXd& starts = policy_.subgoal_start_counts;
  if (starts.size() != static_cast<Eigen::Index>(policy_.subgoal_count())) {
    return start_subgoal(pose, most_likely);
  }
  std::vector<std::pair<double, std::size_t>> order;  // (-log posterior, subgoal)
  for (std::size_t k = 0; k < policy_.subgoal_count(); ++k) {
    const double n = starts[static_cast<Eigen::Index>(k)];
    if (n > 0.0) order.emplace_back(-(std::log(n) + log_likelihood(k, pose)), k);
  }
  std::sort(order.begin(), order.end());
  std::vector<Candidate> cands;
  for (const auto& [score, k] : order) {
    candidates_at(k, current_, q, -1, cands, false, true);
    if (!cands.empty()) return k;
  }
  return start_subgoal(pose, most_likely);
}

std::pair<int, int> Instructor::update_subgoal(const Pose& pose) {
  int best = -1;
  double best_ll = -std::numeric_limits<double>::infinity();
  int best_in = -1;
  double best_in_ll = -std::numeric_limits<double>::infinity();
  double active_ll = -std::numeric_limits<double>::infinity();
  bool active_inside = false;
  const double gate = policy_.params.gate_mahalanobis2;
  for (std::size_t k = 0; k < policy_.subgoal_count(); ++k) {
    const double m2 = mahalanobis2(k, pose);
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
  if (active_ >= 0 && active_inside) {
    if (best_in >= 0 && best_in != active_ && best_in_ll > active_ll + kHysteresis) {
      active_ = best_in;
    }
  } else {
    active_ = best_in;
  }
  const int previous_subgoal = out_.subgoal;
  out_.subgoal = active_ >= 0 ? active_ : best;
  out_.in_region = active_ >= 0;
  return {previous_subgoal, best};
}

// Erroneous action: judged when the operator's primitive changes, against the instruction the
// operator was looking at (the one in force before this sample), held while it lasts.
void Instructor::judge_erroneous(bool had_instruction) {
  out_.erroneous = false;
  if (had_instruction && current_ != out_.instructed && current_ != still_) {
    const auto c = policy_.primitive_index(current_);
    if (!c) {
      out_.erroneous = true;  // no expert ever executed it: probability zero
    } else if (const auto p = policy_.primitive_index(previous_)) {
      const auto k = static_cast<std::size_t>(out_.subgoal);
      const auto& counts = policy_.transition_counts[k];
      if (counts.row(static_cast<Eigen::Index>(*p)).sum() > 0.0) {
        out_.erroneous = pi_[k](static_cast<Eigen::Index>(*p), static_cast<Eigen::Index>(*c)) <
                         policy_.params.error_probability;
      }
    }
  }
}

// A timed move ends when its time is up, when a joint it moves passes where the experts ended
// this move, when it is blocked by a joint limit, or when the machine leaves the subgoal it
// started from; while a joint goal of the move is short (and not blocked), none of these but
// the limit ends it.
void Instructor::advance_timed(double time, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                               const Pose& pose) {
  const GuidanceParams& g = policy_.params.guidance;
  const bool is_blocked =
      out_.instructed != still_ && blocked(*policy_.primitive_index(out_.instructed), q);
  if (!is_blocked && joint_goal_pending(q, v)) return;
  if (time >= until_ - 1e-9) {
    plan_from(from_, out_.instructed, PlanEvent::kTimeUp, q);
  } else if (joint_stop_passed(q, v)) {
    // A late operator carries the joint on for a reaction time after the change: the experts'
    // drag that ends at an arm angle, run on past it, left the backhoe's curl too late to hold
    // the load.
    plan_from(from_, out_.instructed, PlanEvent::kPassed, q);
  } else if (is_blocked) {
    plan_from(from_, out_.instructed, PlanEvent::kBlocked, q);
  } else if (out_.instructed != still_ && mahalanobis2(from_, pose) > g.stay_mahalanobis2) {
    plan_from(from_, out_.instructed, PlanEvent::kLeft, q);
  }
}

void Instructor::advance_toward_target(double time, const Eigen::VectorXd& q,
                                       const Eigen::VectorXd& v, const Pose& pose) {
  const GuidanceParams& g = policy_.params.guidance;
  const auto target = static_cast<std::size_t>(out_.target.subgoal);
  const auto idx = *policy_.primitive_index(out_.instructed);
  const double m2 = mahalanobis2(target, point_, pose);
  const bool is_blocked = blocked(idx, q);
  // Arrival is the closest approach to the target's mean (where the experts were, on
  // average), inside the arrival region; anticipated by the operator's reaction time: due once
  // the machine, moving on as it does now, gets there within it (the next instruction shows
  // when it does). Stopping at the region's edge instead would leave every arrival short on
  // the side it came from.
  const double arrive = g.arrive_mahalanobis2;
  // Only whether the closest approach comes within the lead matters here, so the look-ahead
  // stops just past it (a few forward-kinematics calls per sample instead of the full 3 s).
  const double horizon = lead() + 2.0 * sample_period_;
  const Reach ahead = reach(target, point_, v, q, horizon);
  const bool instruction_done =
      is_blocked || reach(target, point_, aim_, q, horizon).best_time <= lead();
  // A joint the experts consistently carry further on this move holds the arrival: the pose
  // alone does not say how a joint that the subgoal's coordinates do not fix is set (a
  // retaining curl). Once met, the move ends where it no longer approaches, inside the stay
  // radius.
  const bool had_goals = joint_goal_.size() > 0;
  const bool adopt_due = !adopted_checked_ && own_move_lasted(time);
  if (rerouted(time)) {
    plan_from(static_cast<std::size_t>(active_), current_, PlanEvent::kRerouted, q);
    return;
  }
  if (lost_track(time, m2)) {
    // Start over as an episode starts: from where the experts' demonstrations began, with
    // their openings (every one began empty-handed), without the instruction given up.
    refused_ = out_.instructed;
    refused_target_ = out_.target.subgoal;
    opening_from_ = opening_subgoal(pose, q, out_.subgoal);
    opening_ = true;
    plan_from(opening_from_, current_, PlanEvent::kRestarted, q);
    return;
  }
  if (!is_blocked && joint_goal_pending(q, v)) {
    if (adopt_due) adopt_operator_move(q);
    return;
  }
  if (!had_goals && ahead.best_time <= lead() && ahead.best_m2 <= arrive) {
    // Plan from where the operator will be when they act on the next instruction.
    plan_from(target, arrived_with(), PlanEvent::kArrived, advance(q, v, ahead.best_time));
  } else if (had_goals && (ahead.best_time <= lead() || instruction_done) &&
             mahalanobis2(target, point_, robot_.forward_kinematics(advance(q, v, lead()))) <=
                 g.stay_mahalanobis2) {
    plan_from(target, arrived_with(), PlanEvent::kArrived, advance(q, v, lead()));
  } else if (instruction_done && m2 <= arrive) {
    plan_from(target, arrived_with(), PlanEvent::kArrived, q);
  } else if (is_blocked) {
    replan_toward_target(PlanEvent::kBlocked, q);
  } else if (instruction_done && passes_through(m2)) {
    plan_from(target, arrived_with(), PlanEvent::kArrived, q);
  } else if (instruction_done) {
    replan_toward_target(PlanEvent::kNoProgress, q);
  } else if (adopt_due) {
    adopt_operator_move(q);
  }
}

// The experts' most likely next move at the target (next_ranked's front) moves every joint that
// this move moves, the same way: they passed through the target without stopping there (a
// segment ends where the set of moving joints changes). Near it, inside its stay radius, a move
// that no longer approaches it has passed it: turning back to it (a correction that reversed a
// late follower's swing, traced on the backhoe) gains nothing the experts did.
bool Instructor::passes_through(double m2) const {
  if (m2 > policy_.params.guidance.stay_mahalanobis2 || out_.next_ranked.empty()) return false;
  const auto i = policy_.primitive_index(out_.instructed);
  const auto next = policy_.primitive_index(out_.next_ranked.front());
  if (!i || !next || *i == *next || out_.instructed == still_) return false;
  for (Eigen::Index j = 0; j < velocity_[*i].size(); ++j) {
    if (velocity_[*i][j] != 0.0 && !(velocity_[*i][j] * velocity_[*next][j] > 0.0)) return false;
  }
  return true;
}

// The operator has not been doing the instruction, and the machine has come no closer (by a
// tenth in squared Mahalanobis distance) to its target, for restart_time: the plan has lost
// the task. The pose cannot tell whether the bucket is loaded: after a spill, an attentive
// simulated novice, who sees its bucket empty, would not swing it on to the truck, and the
// instruction to do so stood on the screen until its cycle timed out (traced, docs/study.md).
bool Instructor::lost_track(double time, double m2) {
  if (m2 <= 0.9 * closest_m2_) {
    closest_m2_ = m2;
    closer_at_ = time;
  }
  const double limit = policy_.params.guidance.restart_time;
  return limit > 0.0 && current_ != out_.instructed && time - closer_at_ >= limit - 1e-9;
}

// The operator's own move (not the instruction, not the one it replaced, which a late operator
// may still be finishing, and not a pause), begun under this instruction and lasting adopt_time,
// has brought the machine inside the region of another subgoal than the one the plan comes from
// or leads to: the operator took another route through the task. Insisting on the old target
// pulls them back along the experts' path (an instruction nobody follows is never re-planned:
// the instructed motion would still lead there); the plan goes on from where the machine is,
// with the operator's move as the previous primitive (pi(X) conditioned on it).
bool Instructor::rerouted(double time) const {
  if (!own_move_lasted(time) || current_ == replaced_) return false;
  if (active_ < 0) return false;
  const auto here = static_cast<std::size_t>(active_);
  return here != from_ && active_ != out_.target.subgoal && visits_[here] < kMaxVisits;
}

// The operator's primitive is not the instruction nor a pause, began under the instruction on
// the screen and has lasted adopt_time: a move of their own, on purpose.
bool Instructor::own_move_lasted(double time) const {
  return current_ != out_.instructed && current_ != still_ && current_since_ >= since_ &&
         time - current_since_ >= policy_.params.guidance.adopt_time - 1e-9;
}

// The operator does something else, on purpose (it has lasted): if experts make that move here
// too and it leads somewhere from this state, the plan follows the operator.
void Instructor::adopt_operator_move(const Eigen::VectorXd& q) {
  adopted_checked_ = true;
  const std::size_t here = active_ >= 0 ? static_cast<std::size_t>(active_) : from_;
  const auto c = policy_.primitive_index(current_);
  if (c && !excluded(current_) &&
      next_probabilities(here, previous_)[static_cast<Eigen::Index>(*c)] >=
          policy_.params.error_probability) {
    // At another subgoal than the plan's, the operator's move begins a stay there: the time
    // the plan's stay has used does not count against it.
    const double stay_before = stay_time_;
    if (here != from_) stay_time_ = 0.0;
    std::vector<Candidate> cands;
    candidates_at(here, previous_, q, -1, cands, true);
    const auto own = std::find_if(cands.begin(), cands.end(), [&](const Candidate& x) {
      return x.primitive == current_;
    });
    if (own == cands.end()) {
      stay_time_ = stay_before;
    } else {
      opening_ = false;
      from_ = here;
      out_.from_object = policy_.subgoals[here].object;
      plan_prev_ = previous_;
      instruct(*own, cands, PlanEvent::kAdopted, q);
    }
  }
}

}  // namespace coteach
