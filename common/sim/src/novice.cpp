// Simulated novice operator (see novice.hpp and docs/study.md).
#include "coteach/sim/novice.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace coteach::sim {
namespace {

constexpr std::size_t kSwing = 0, kBoom = 1, kArm = 2, kBucket = 3;
// Below this |deflection| a stick counts as released.
constexpr double kDeadZone = 0.05;
// [rad], [m], [m], [rad]: "close enough" thresholds before the profile's tolerance scale, and the
// goal error that the novice answers with a full deflection at gain 1.
constexpr double kTolerance[4] = {0.05, 0.015, 0.02, 0.10};
constexpr double kScale[4] = {0.6, 0.12, 0.12, 0.6};

double draw(const Range& r, Rng& rng) { return r.hi > r.lo ? rng.uniform(r.lo, r.hi) : r.lo; }

double wrap(double a) {
  while (a > std::numbers::pi) a -= 2.0 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

double sign_of(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

}  // namespace

NoviceProfile draw_profile(const NoviceParams& p, Rng& rng) {
  NoviceProfile n;
  n.reaction_time = draw(p.reaction_time, rng);
  n.stick_confusion = draw(p.stick_confusion, rng);
  n.direction_error = draw(p.direction_error, rng);
  n.slip_probability = draw(p.slip_probability, rng);
  n.gain = draw(p.gain, rng);
  n.max_deflection = draw(p.max_deflection, rng);
  n.gain_noise = draw(p.gain_noise, rng);
  n.hesitation_probability = draw(p.hesitation_probability, rng);
  n.hesitation_time = draw(p.hesitation_time, rng);
  n.notice_probability = draw(p.notice_probability, rng);
  n.learning_rate = draw(p.learning_rate, rng);
  n.dump_clearance = draw(p.dump_clearance, rng);
  n.perception_sd = draw(p.perception_sd, rng);
  n.tolerance = draw(p.tolerance, rng);
  n.concurrency = draw(p.concurrency, rng);
  n.attention = draw(p.attention, rng);
  n.compliance = draw(p.compliance, rng);
  n.retention = draw(p.retention, rng);
  n.imitation = draw(p.imitation, rng);
  n.commitment = draw(p.commitment, rng);
  return n;
}

std::vector<std::string> stick_names(const ControlPattern& pattern) {
  std::vector<std::string> out;
  for (const StickAxis& a : pattern.axes) {
    if (std::find(out.begin(), out.end(), a.stick) == out.end()) out.push_back(a.stick);
  }
  return out;
}

std::vector<bool> circle_states(const ControlPattern& pattern,
                                const std::vector<double>& instructed, const double* deflection,
                                double dead_zone) {
  const std::vector<std::string> sticks = stick_names(pattern);
  std::vector<bool> green(sticks.size(), true);
  for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
    const auto s = static_cast<std::size_t>(
        std::find(sticks.begin(), sticks.end(), pattern.axes[a].stick) - sticks.begin());
    const double want = a < instructed.size() ? instructed[a] : 0.0;
    const double have = deflection[a];
    const bool right = std::abs(want) <= dead_zone
                           ? std::abs(have) <= dead_zone
                           : have * want > 0.0 && std::abs(have) > dead_zone;
    if (!right) green[s] = false;
  }
  return green;
}

Novice::Novice(const RobotModel& robot, const std::string& pattern, const NoviceProfile& profile,
               std::uint64_t seed)
    : robot_(robot), pattern_(robot.find_pattern(pattern)), profile_(profile), rng_(seed) {
  if (!pattern_)
    throw std::invalid_argument("robot '" + robot.name + "' has no control pattern '" + pattern +
                                "'");
  if (robot.dof() != 4 || pattern_->axes.size() != 4) {
    throw std::invalid_argument("the novice model drives a 4-joint excavator with 4 stick axes");
  }
  sticks_ = stick_names(*pattern_);
  for (const StickAxis& a : pattern_->axes) {
    axis_stick_.push_back(static_cast<std::size_t>(
        std::find(sticks_.begin(), sticks_.end(), a.stick) - sticks_.begin()));
  }
  const std::size_t n = robot.dof();
  belief_axis_.assign(n, 0);
  belief_sign_.assign(n, 1.0);
  known_.assign(n, false);
  for (std::size_t j = 0; j < n; ++j) draw_belief(j);
  deflection_.assign(n, 0.0);
  intent_.assign(n, Intent{});
  cue_.assign(n, 0.0);
  cue_ttl_.assign(n, 0);
  guided_.assign(n, 0.0);
  commit_until_.assign(n, -1.0);
  green_seen_.assign(sticks_.size(), false);
  moved_before_.assign(sticks_.size(), false);
  clearance_ = profile.dump_clearance;
  draw_targets();
}

void Novice::draw_belief(std::size_t j) {
  std::size_t axis = 0;
  for (std::size_t a = 0; a < pattern_->axes.size(); ++a) {
    if (pattern_->axes[a].joint == j) axis = a;
  }
  const double true_sign = pattern_->axes[axis].sign;
  if (rng_.bernoulli(profile_.stick_confusion)) {
    const auto other = rng_.below(pattern_->axes.size() - 1);
    axis = other >= axis ? other + 1 : other;  // any axis but the right one
  }
  belief_axis_[j] = axis;
  belief_sign_[j] = rng_.bernoulli(profile_.direction_error) ? -true_sign : true_sign;
  known_[j] = false;
}

void Novice::draw_targets() {
  for (double& e : target_noise_) e = rng_.normal(0.0, profile_.perception_sd);
  bucket_ready_ = rng_.uniform(-0.5, -0.1);
}

std::size_t Novice::correct_beliefs() const {
  std::size_t n = 0;
  for (std::size_t j = 0; j < belief_axis_.size(); ++j) {
    const StickAxis& a = pattern_->axes[belief_axis_[j]];
    n += a.joint == j && a.sign == belief_sign_[j];
  }
  return n;
}

void Novice::begin_session(bool retention) {
  if (retention) {
    for (std::size_t j = 0; j < known_.size(); ++j) {
      if (!known_[j] || !rng_.bernoulli(profile_.retention)) draw_belief(j);
    }
    practice_ *= profile_.retention;
  }
  std::fill(deflection_.begin(), deflection_.end(), 0.0);
  std::fill(intent_.begin(), intent_.end(), Intent{});
  std::fill(cue_ttl_.begin(), cue_ttl_.end(), 0);
  std::fill(guided_.begin(), guided_.end(), 0.0);
  std::fill(commit_until_.begin(), commit_until_.end(), -1.0);
  std::fill(green_seen_.begin(), green_seen_.end(), false);
  std::fill(moved_before_.begin(), moved_before_.end(), false);
  next_decision_ = 0.0;
  stage_ = Stage::kToPile;
  reopen_ = false;
  draw_targets();
}

void Novice::cycle_done(double dump_height) {
  // It remembers where the load went in and aims there next time (learning by doing).
  clearance_ = std::max(0.02, clearance_ + profile_.imitation * (dump_height - clearance_));
  practice_ += 1.0;
  // Corrections it did not commit to memory are lost between cycles: it guesses again.
  for (std::size_t j = 0; j < known_.size(); ++j) {
    if (!known_[j]) draw_belief(j);
  }
  draw_targets();
}

const std::vector<double>& Novice::act(const ExcavatorPlant& plant, const Screen& screen) {
  // A green flash on a stick it is moving is noticed even between decisions.
  for (std::size_t s = 0; s < screen.circles.size() && s < sticks_.size(); ++s) {
    if (!screen.circles[s]) continue;
    for (std::size_t a = 0; a < deflection_.size(); ++a) {
      if (axis_stick_[a] == s && std::abs(deflection_[a]) > kDeadZone) green_seen_[s] = true;
    }
  }
  if (plant.time() + 1e-9 >= next_decision_) decide(plant, screen);
  return deflection_;
}

void Novice::observe(const ExcavatorPlant& plant) {
  const Eigen::VectorXd& v = plant.velocity();
  for (std::size_t a = 0; a < deflection_.size(); ++a) {
    if (std::abs(deflection_[a]) < 0.15) continue;
    const std::size_t k = pattern_->axes[a].joint;
    const double vk = v[static_cast<Eigen::Index>(k)];
    if (std::abs(vk) < 0.05 * robot_.joints[k].max_velocity) continue;  // nothing visible yet
    // What it sees: pushing axis a this way made joint k move that way.
    const double seen_sign = sign_of(vk) * sign_of(deflection_[a]);
    const Intent intent = intent_[a];
    const bool as_meant = intent.joint == static_cast<int>(k) && sign_of(vk) == intent.direction;
    if (intent.joint >= 0 && as_meant) {
      if (rng_.bernoulli(profile_.learning_rate)) known_[k] = true;  // confirmed
      continue;
    }
    if (!rng_.bernoulli(profile_.notice_probability)) continue;
    belief_axis_[k] = a;
    belief_sign_[k] = seen_sign;
    known_[k] = known_[k] || rng_.bernoulli(profile_.learning_rate);
    // Whoever it thought was on this axis must be somewhere else: try another axis.
    for (std::size_t j = 0; j < belief_axis_.size(); ++j) {
      if (j == k || belief_axis_[j] != a) continue;
      std::vector<std::size_t> free;
      for (std::size_t b = 0; b < pattern_->axes.size(); ++b) {
        bool taken = b == a;
        for (std::size_t o = 0; o < known_.size(); ++o)
          taken = taken || (known_[o] && o != j && belief_axis_[o] == b);
        if (!taken) free.push_back(b);
      }
      if (free.empty()) continue;
      belief_axis_[j] = free[rng_.below(free.size())];
      belief_sign_[j] = rng_.bernoulli(0.5) ? 1.0 : -1.0;
      known_[j] = false;
    }
  }
}

void Novice::update_stage(const ExcavatorPlant& plant) {
  const TaskJudge& m = plant.judge();
  const Pose& p = m.pose();
  const TruckTask& task = plant.task();
  const double q_bucket = plant.position()[kBucket];
  const JointSpec& bucket = robot_.joints[kBucket];
  switch (stage_) {
    case Stage::kToPile:
      if (m.loaded()) {
        stage_ = Stage::kCarry;
      } else if (reopen_) {
        if (q_bucket >= bucket_ready_ - kTolerance[kBucket] * profile_.tolerance) reopen_ = false;
      } else if (m.in_dig_zone()) {
        stage_ = Stage::kFill;
      }
      break;
    case Stage::kFill:
      if (m.loaded()) {
        stage_ = Stage::kCarry;
      } else if (!m.in_dig_zone()) {
        stage_ = Stage::kToPile;
      } else if (q_bucket <= bucket.min_position + 0.05) {
        reopen_ = true;  // curled all the way without a load: open up and try again
        stage_ = Stage::kToPile;
      }
      break;
    case Stage::kCarry: {
      if (!m.loaded()) {
        stage_ = Stage::kToPile;
        break;
      }
      const double bed = task.truck.z();
      const double radial_t = std::hypot(task.truck.x(), task.truck.y());
      const double bearing_error =
          wrap(std::atan2(task.truck.y(), task.truck.x()) - std::atan2(p.y(), p.x()));
      const double radial_error = radial_t - std::hypot(p.x(), p.y());
      const bool over = std::abs(bearing_error * radial_t + target_noise_[0]) <
                            2.0 * kTolerance[kSwing] * profile_.tolerance * radial_t &&
                        std::abs(radial_error + target_noise_[1]) < 0.05;
      if (over && p.z() >= bed + 0.5 * clearance_) stage_ = Stage::kDump;
      break;
    }
    case Stage::kDump:
      if (!m.loaded() || q_bucket >= bucket.max_position - 0.05) stage_ = Stage::kToPile;
      break;
  }
}

void Novice::plan(const ExcavatorPlant& plant, double* direction, double* magnitude) {
  const Pose& p = plant.pose();
  const TruckTask& task = plant.task();
  const double q_bucket = plant.position()[kBucket];
  const double bearing = std::atan2(p.y(), p.x());
  const double radial = std::hypot(p.x(), p.y());
  double e[4] = {0.0, 0.0, 0.0,
                 0.0};  // goal errors: bearing [rad], height [m], reach [m], bucket [rad]
  auto aim = [&](const Eigen::Vector3d& object, double reach_offset, double height) {
    const double r = std::hypot(object.x(), object.y());
    e[kSwing] =
        wrap(std::atan2(object.y(), object.x()) + target_noise_[0] / std::max(r, 0.05) - bearing);
    e[kArm] = r + reach_offset + target_noise_[1] - radial;
    e[kBoom] = height + target_noise_[2] - p.z();
  };
  switch (stage_) {
    case Stage::kToPile:
      if (reopen_) {
        e[kBucket] = bucket_ready_ - q_bucket;
        break;
      }
      aim(task.pile, 0.03, task.pile.z() + 0.03);
      e[kBucket] = bucket_ready_ - q_bucket;
      break;
    case Stage::kFill:
      e[kBucket] = -0.4;  // curl to scoop
      e[kArm] = -0.05;    // and drag the bucket in a little
      if (p.z() - task.pile.z() > 0.05) e[kBoom] = task.pile.z() + 0.02 - p.z();
      break;
    case Stage::kCarry: {
      const double bed = task.truck.z();
      aim(task.truck, 0.0, bed + clearance_);
      if (p.z() < bed + 0.5 * clearance_) e[kSwing] = e[kArm] = 0.0;  // lift before swinging
      break;
    }
    case Stage::kDump:
      e[kBucket] = 0.6;  // open
      break;
  }
  for (std::size_t j = 0; j < 4; ++j) {
    const double tol = kTolerance[j] * profile_.tolerance;
    direction[j] = std::abs(e[j]) > tol ? sign_of(e[j]) : 0.0;
    magnitude[j] = std::clamp(profile_.gain * std::abs(e[j]) / kScale[j], 0.2,
                              std::max(0.2, profile_.max_deflection));
  }
}

bool Novice::forbidden(std::size_t joint, double joint_direction) const {
  // What its task knowledge rules out whatever the screen says: opening a loaded bucket before
  // it is over the truck, lifting out of the pile before the bucket is full.
  if (stage_ == Stage::kCarry) return joint == kBucket && joint_direction > 0.0;
  if (stage_ == Stage::kFill) return joint == kBoom && joint_direction > 0.0;
  return false;
}

bool Novice::contradicts(std::size_t axis, double deflection, const double* direction) const {
  for (std::size_t j = 0; j < belief_axis_.size(); ++j) {
    if (belief_axis_[j] != axis) continue;
    const double meant = belief_sign_[j] * sign_of(deflection);
    if (direction[j] != 0.0 && direction[j] != meant) return true;
    if (forbidden(j, meant)) return true;
  }
  return false;
}

void Novice::decide(const ExcavatorPlant& plant, const Screen& screen) {
  observe(plant);
  update_stage(plant);
  const std::vector<double> previous = deflection_;
  const double practice = std::exp(-profile_.learning_rate * practice_);
  next_decision_ = plant.time() + profile_.reaction_time * rng_.uniform(0.8, 1.2);
  std::fill(deflection_.begin(), deflection_.end(), 0.0);
  std::fill(intent_.begin(), intent_.end(), Intent{});
  if (rng_.bernoulli(profile_.hesitation_probability * practice)) {
    next_decision_ += rng_.uniform(0.2, 1.0) * profile_.hesitation_time;
    return;  // hands off the sticks while it thinks
  }
  double direction[4], magnitude[4];
  const std::size_t moves = act_on_own_plan(plant, practice, direction, magnitude);
  keep_confirmed_cues(direction);
  bool own_action = false;
  for (const Intent& i : intent_) own_action = own_action || i.joint >= 0;
  const double now = plant.time();
  keep_guided_actions(now, direction);
  std::vector<bool> moved(sticks_.size(), false);
  for (std::size_t a = 0; a < previous.size(); ++a) {
    if (std::abs(previous[a]) > kDeadZone) moved[axis_stick_[a]] = true;
  }
  if (screen.display != Display::kNone && rng_.bernoulli(profile_.attention) &&
      rng_.bernoulli(profile_.compliance)) {
    if (screen.display == Display::kBars) {
      read_bars(screen, direction, moves, now);
    } else {
      read_circles(screen, previous, moved, own_action, direction);
    }
  }
  remember_sticks();
}

std::size_t Novice::act_on_own_plan(const ExcavatorPlant& plant, double practice,
                                    double* direction, double* magnitude) {
  // Its own plan: the one or two joints with the largest goal errors, through its belief.
  plan(plant, direction, magnitude);
  std::size_t order[4] = {0, 1, 2, 3};
  std::stable_sort(order, order + 4, [&](std::size_t a, std::size_t b) {
    return std::abs(direction[a]) * magnitude[a] > std::abs(direction[b]) * magnitude[b];
  });
  const std::size_t moves = rng_.bernoulli(profile_.concurrency) ? 2 : 1;
  for (std::size_t i = 0; i < moves; ++i) {
    const std::size_t j = order[i];
    if (direction[j] == 0.0) break;
    std::size_t axis = belief_axis_[j];
    double sign = belief_sign_[j] * direction[j];
    if (rng_.bernoulli(profile_.slip_probability * practice)) {
      if (rng_.bernoulli(0.5)) {
        sign = -sign;  // wrong direction
      } else {
        const auto other = rng_.below(pattern_->axes.size() - 1);
        axis = other >= axis ? other + 1 : other;  // wrong stick axis
      }
    }
    if (std::abs(deflection_[axis]) > 0.0) continue;  // that axis is already in use
    deflection_[axis] = sign * magnitude[j];
    intent_[axis] = Intent{static_cast<int>(j), direction[j]};
  }
  return moves;
}

void Novice::keep_confirmed_cues(const double* direction) {
  // Probes that circles confirmed stay until they turn red or contradict its own sense.
  for (std::size_t a = 0; a < cue_.size(); ++a) {
    if (cue_ttl_[a] <= 0) continue;
    --cue_ttl_[a];
    if (contradicts(a, cue_[a], direction)) {
      cue_ttl_[a] = 0;
      continue;
    }
    deflection_[a] = cue_[a];
    intent_[a] = Intent{};
  }
}

void Novice::keep_guided_actions(double now, const double* direction) {
  // Actions taken from the bars are kept for a while (a human finishes a move it started).
  for (std::size_t a = 0; a < guided_.size(); ++a) {
    if (now < commit_until_[a] && std::abs(guided_[a]) > kDeadZone &&
        !contradicts(a, guided_[a], direction)) {
      deflection_[a] = guided_[a];
      intent_[a] = Intent{};
    } else {
      commit_until_[a] = -1.0;
    }
  }
}

void Novice::read_bars(const Screen& screen, const double* direction, std::size_t moves,
                       double now) {
  // Each bar belongs to an actuator and sits at its stick axis: reading a lit bar tells which
  // joint should move which way, and with which axis and direction. All bars at zero (hold
  // still) would stall it: it then goes by its own plan.
  std::vector<std::size_t> shown;
  for (std::size_t a = 0; a < deflection_.size() && a < screen.bars.size(); ++a) {
    const double b = screen.bars[a];
    if (std::abs(b) <= kDeadZone) continue;
    const std::size_t j = pattern_->axes[a].joint;
    if (rng_.bernoulli(profile_.learning_rate)) {
      for (std::size_t o = 0; o < belief_axis_.size(); ++o) {
        if (o != j && belief_axis_[o] == a && !known_[o]) draw_belief(o);
      }
      belief_axis_[j] = a;
      belief_sign_[j] = pattern_->axes[a].sign;
      known_[j] = true;
    }
    const double joint_direction = sign_of(b) * pattern_->axes[a].sign;
    if ((direction[j] != 0.0 && direction[j] != joint_direction) ||
        forbidden(j, joint_direction)) {
      continue;  // against its goal
    }
    shown.push_back(a);
  }
  if (!shown.empty()) {
    std::vector<double> own = deflection_;
    std::vector<Intent> own_intent = intent_;
    std::fill(deflection_.begin(), deflection_.end(), 0.0);
    std::fill(intent_.begin(), intent_.end(), Intent{});
    for (const std::size_t a : shown) {
      if (commit_until_[a] > now && sign_of(guided_[a]) == sign_of(screen.bars[a])) {
        deflection_[a] = guided_[a];
        continue;
      }
      const double d =
          std::clamp(screen.bars[a] * (1.0 + profile_.gain_noise * rng_.normal()), -1.0, 1.0);
      commit_until_[a] = now + profile_.commitment;
      guided_[a] = d;
      deflection_[a] = d;
    }
    // Spare hands go on with its own plan.
    std::size_t used = shown.size();
    for (std::size_t a = 0; a < own.size() && used < moves; ++a) {
      if (own_intent[a].joint < 0 || std::abs(deflection_[a]) > 0.0) continue;
      bool joint_shown = false;
      for (const std::size_t b : shown) {
        joint_shown = joint_shown ||
                      pattern_->axes[b].joint == static_cast<std::size_t>(own_intent[a].joint);
      }
      if (joint_shown) continue;
      deflection_[a] = own[a];
      intent_[a] = own_intent[a];
      ++used;
    }
  }
}

void Novice::read_circles(const Screen& screen, const std::vector<double>& previous,
                          const std::vector<bool>& moved, bool own_action,
                          const double* direction) {
  for (std::size_t s = 0; s < sticks_.size() && s < screen.circles.size(); ++s) {
    std::vector<std::size_t> axes;
    for (std::size_t a = 0; a < previous.size(); ++a) {
      if (axis_stick_[a] == s) axes.push_back(a);
    }
    if (moved[s] && green_seen_[s]) {
      // Confirmed by a green circle: keep doing it while it makes sense to the novice.
      for (const std::size_t a : axes) {
        if (std::abs(previous[a]) > kDeadZone && !contradicts(a, previous[a], direction)) {
          cue_[a] = previous[a];
          cue_ttl_[a] = 2;
          deflection_[a] = previous[a];
          intent_[a] = Intent{};
        }
      }
      continue;
    }
    const bool rejected = moved[s] && moved_before_[s] && !screen.circles[s];
    const bool idle_hint = !moved[s] && !own_action && !screen.circles[s];
    if (!rejected && !idle_hint) continue;
    // Red without a green flash: what it does on this stick is wrong; or, with nothing else
    // to do, a red stick is where something should happen. Try something else there.
    for (const std::size_t a : axes) {
      cue_ttl_[a] = 0;
      deflection_[a] = 0.0;
      intent_[a] = Intent{};
    }
    const double choice = rng_.uniform();
    if (rejected && choice < 1.0 / 3.0) continue;  // let go of that stick
    std::size_t a = axes[rng_.below(axes.size())];
    double value = (rng_.bernoulli(0.5) ? 1.0 : -1.0) * 0.5 * profile_.max_deflection;
    if (rejected) {
      for (const std::size_t b : axes) {
        if (std::abs(previous[b]) > kDeadZone) a = b;
      }
      value = previous[a];
      if (choice < 2.0 / 3.0 || axes.size() < 2) {
        value = -value;
      } else {
        a = axes[(std::find(axes.begin(), axes.end(), a) - axes.begin() + 1) % axes.size()];
      }
    }
    cue_[a] = value;
    cue_ttl_[a] = 1;
    deflection_[a] = value;
    intent_[a] = Intent{};
  }
}

void Novice::remember_sticks() {
  for (std::size_t s = 0; s < sticks_.size(); ++s) {
    moved_before_[s] = false;
    green_seen_[s] = false;
  }
  for (std::size_t a = 0; a < deflection_.size(); ++a) {
    if (std::abs(deflection_[a]) > kDeadZone) moved_before_[axis_stick_[a]] = true;
  }
}

}  // namespace coteach::sim
