// The backhoe expert: a skilled operator's stick work on the closed-loop plant (backhoe.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "coteach/core/dpmirl.hpp"
#include "coteach/sim/backhoe.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/numeric_ik.hpp"
#include "coteach/sim/random.hpp"

namespace coteach::sim {
namespace {

enum Phase : int { kApproach = 0, kPenetrate, kDrag, kCurl, kLift, kSwingToTruck, kDump };
constexpr std::size_t kPile = 0;
constexpr std::size_t kTruck = 1;
constexpr std::size_t kSwing = 0, kBoom = 1, kArm = 2, kBucket = 3;

constexpr double kDeg = std::numbers::pi / 180.0;

// Random streams per demo (derive_seed(seed, demo, stream)); placement draws come first in the
// plan stream so that draw_backhoe_task gives the demos' distribution.
enum Stream : std::uint64_t { kPlanStream = 11, kNoiseStream = 12, kTaskStream = 13 };

// Placement ranges and waypoints in the objects' radial frames (x away from the machine):
// x, y, z [m], pitch [rad].
struct Layout {
  double pile_bearing[2] = {-35.0 * kDeg, 5.0 * kDeg};
  double pile_distance[2] = {0.33, 0.41};
  double truck_bearing[2] = {-120.0 * kDeg, -70.0 * kDeg};
  double truck_distance[2] = {0.32, 0.42};
  double bed_height = 0.09;  // [m]
  double start_swing = 0.25;  // [rad] largest swing offset of the start pose from the pile
  ObjectState start = ObjectState(-0.05, 0.0, 0.15, -2.4);  // bucket curled, above the pile
  ObjectState entry = ObjectState(0.07, 0.0, 0.05, -1.3);   // teeth down, above the heap
  ObjectState penetrate = ObjectState(0.065, 0.0, -0.006, -1.55);
  ObjectState drag_end = ObjectState(-0.04, 0.0, -0.002, -1.9);
  double truck_clearance[2] = {0.07, 0.10};  // [m] tool above the bed when the swing ends
};

// Seeds of the numeric IK: the arm folded under the boom, bucket half curled. The swing is set
// from the target's bearing.
Eigen::VectorXd ik_seed(double bearing) {
  Eigen::VectorXd q(4);
  q << bearing, 0.3, -1.4, 0.6;
  return q;
}

std::optional<Eigen::VectorXd> solve(const RobotModel& robot, const ObjectState& s,
                                     const Eigen::Vector3d& object) {
  const Pose target = from_object_frame(s, object);
  return pose_ik(robot, target, ik_seed(std::atan2(target.y(), target.x())));
}

Eigen::Vector3d place(double bearing, double distance, double z) {
  return Eigen::Vector3d(distance * std::cos(bearing), distance * std::sin(bearing), z);
}

struct Placement {
  Eigen::Vector3d pile, truck;
  Eigen::VectorXd start;
};

// One candidate placement (5 uniform draws), feasible when the un-jittered waypoints are.
std::optional<Placement> draw_placement(const RobotModel& robot, const Layout& l, Rng& rng) {
  Placement p;
  p.pile = place(rng.uniform(l.pile_bearing[0], l.pile_bearing[1]),
                 rng.uniform(l.pile_distance[0], l.pile_distance[1]), 0.0);
  p.truck = place(rng.uniform(l.truck_bearing[0], l.truck_bearing[1]),
                  rng.uniform(l.truck_distance[0], l.truck_distance[1]), l.bed_height);
  const double swing_offset = rng.uniform(-l.start_swing, l.start_swing);
  const auto start = solve(robot, l.start, p.pile);
  if (!start) return std::nullopt;
  p.start = *start;
  p.start[kSwing] += swing_offset;
  for (const ObjectState& w : {l.entry, l.penetrate, l.drag_end}) {
    if (!solve(robot, w, p.pile)) return std::nullopt;
  }
  const double mid = 0.5 * (l.truck_clearance[0] + l.truck_clearance[1]);
  if (!solve(robot, ObjectState(0.0, 0.0, mid, -2.5), p.truck)) return std::nullopt;
  return p;
}

constexpr int kMaxPlacementDraws = 1000;

Placement draw_feasible_placement(const RobotModel& robot, const Layout& l, Rng& rng) {
  for (int i = 0; i < kMaxPlacementDraws; ++i) {
    if (auto p = draw_placement(robot, l, rng)) return *p;
  }
  throw std::runtime_error("backhoe: no feasible pile/truck placement found");
}

// ---------------------------------------------------------------------------------------------
// How this operator works, drawn once per demo.
struct Style {
  double speed = 1.0;          // scales deflections and (inversely) delays and pauses
  double ramp = 0.25;          // [s] raised-cosine rise of a stroke's deflection
  double brake = 2.0;          // [rad/s^2] deceleration the braking curve aims at
  double eagerness = 0.5;      // 0: next phase once everything stopped, 1: as early as allowed
  double pause_probability = 0.1;
};

Style draw_style(Rng& rng) {
  Style s;
  s.speed = rng.uniform(0.8, 1.15);
  s.ramp = rng.uniform(0.15, 0.35);
  s.brake = rng.uniform(1.4, 2.4) * s.speed;
  s.eagerness = rng.uniform(0.2, 1.0);
  s.pause_probability = rng.uniform(0.05, 0.2);
  return s;
}

// One planned joint move of a phase.
struct Move {
  std::size_t joint = 0;
  double target = 0.0;  // [rad]
  double delay = 0.0;   // [s] after the phase starts
  double peak = 0.8;    // cruise deflection, as a fraction of the joint's max velocity
};

// When the next phase may start, beyond "every move of this phase is at least `progress` of
// the way" (or, with a pause, "every joint has stopped, then `pause` seconds").
enum class Gate { kNone, kDragged, kCurled, kCleared, kReleased };

struct PlannedPhase {
  int phase = 0;
  std::size_t cycle = 0;
  std::size_t object = 0;
  std::vector<Move> moves;  // the first is the lead
  double progress = 1.0;    // handoff: fraction of every move done
  Gate gate = Gate::kNone;
  double pause = -1.0;      // [s] >= 0: wait for a standstill, then pause
  Eigen::VectorXd q_from, q_to;  // planned joint positions before and after [rad]
};

constexpr double kMinMove = 0.05;          // [rad] smaller corrections are not made
constexpr double kDragMargin = 0.018;      // [m] drag beyond the rule before the curl starts
constexpr double kCurlMargin = 0.06;       // [rad] curl beyond retain_curl before lifting
constexpr double kClearMargin = 0.03;      // [m] above the dig zone before swinging
constexpr double kReleaseMargin = 0.12;    // [rad] pitch beyond release before leaving
constexpr double kMostCurledPitch = -2.85;  // [rad] tool pitch the expert curls to at most

double jitter(Rng& rng, double sd) { return sd * rng.normal(); }

ObjectState jittered(const ObjectState& s, Rng& rng, double xy, double z, double pitch) {
  return ObjectState(s[0] + jitter(rng, xy), s[1] + jitter(rng, xy), s[2] + jitter(rng, z),
                     s[3] + jitter(rng, pitch));
}

double handoff(const Style& style, Rng& rng, double earliest) {
  const double e = std::clamp(style.eagerness + jitter(rng, 0.15), 0.0, 1.0);
  return 1.0 - (1.0 - earliest) * e;
}

class CyclePlanner {
 public:
  CyclePlanner(const RobotModel& robot, const Layout& layout, const DragParams& rules,
               const Placement& placement, const Style& style)
      : robot_(robot), layout_(layout), rules_(rules), place_(placement), style_(style) {}

  // The phases of one cycle from planned joint positions q (updated), or nullopt when a
  // jittered waypoint cannot be reached.
  std::optional<std::vector<PlannedPhase>> plan(std::size_t cycle, Eigen::VectorXd& q, Rng& rng) {
    const Eigen::Vector3d& pile = place_.pile;
    const auto entry = solve(robot_, jittered(layout_.entry, rng, 0.008, 0.008, 0.05), pile);
    ObjectState pen = jittered(layout_.penetrate, rng, 0.006, 0.0, 0.05);
    pen[2] += rng.uniform(-0.006, 0.004);
    const auto penetrate = solve(robot_, pen, pile);
    ObjectState end = jittered(layout_.drag_end, rng, 0.006, 0.0, 0.06);
    end[2] += rng.uniform(-0.006, 0.006);
    const auto drag = solve(robot_, end, pile);
    if (!entry || !penetrate || !drag) return std::nullopt;

    std::vector<PlannedPhase> out;
    const double v = 1.0 / style_.speed;  // delays scale with the operator's pace
    add_dig(out, cycle, q, *entry, *penetrate, *drag, v, rng);
    if (!add_curl(out, cycle, q, rng)) return std::nullopt;
    add_lift(out, cycle, q, rng);
    if (!add_carry_and_dump(out, cycle, q, v, rng)) return std::nullopt;
    for (const PlannedPhase& p : out) {
      if (!within_limits(p.q_to)) return std::nullopt;
    }
    return out;
  }

 private:
  // approach, penetrate and drag, to the solved joint targets; `v` scales the delays [s].
  void add_dig(std::vector<PlannedPhase>& out, std::size_t cycle, Eigen::VectorXd& q,
               const Eigen::VectorXd& entry, const Eigen::VectorXd& penetrate,
               const Eigen::VectorXd& drag, double v, Rng& rng) const {
    // approach: swing leads, boom, arm and bucket join in.
    add(out, kApproach, cycle, kTruck, q,
        {{kSwing, entry[kSwing], 0.0, peak(rng, 0.75, 1.0)},
         {kBoom, entry[kBoom], v * rng.uniform(0.05, 0.3), peak(rng, 0.6, 0.9)},
         {kArm, entry[kArm], v * rng.uniform(0.1, 0.4), peak(rng, 0.6, 0.95)},
         {kBucket, entry[kBucket], v * rng.uniform(0.1, 0.5), peak(rng, 0.5, 0.85)}},
        handoff(style_, rng, 0.8), Gate::kNone, rng);
    // penetrate: boom down into the heap, the bucket set to the drag attitude.
    add(out, kPenetrate, cycle, kPile, q,
        {{kBoom, penetrate[kBoom], 0.0, peak(rng, 0.45, 0.7)},
         {kArm, penetrate[kArm], v * rng.uniform(0.0, 0.2), peak(rng, 0.4, 0.7)},
         {kBucket, penetrate[kBucket], v * rng.uniform(0.0, 0.2), peak(rng, 0.4, 0.7)},
         {kSwing, penetrate[kSwing], 0.0, 0.4}},
        handoff(style_, rng, 0.88), Gate::kNone, rng);
    // drag: the arm pulls the bucket toward the machine, boom and bucket feathered.
    add(out, kDrag, cycle, kPile, q,
        {{kArm, drag[kArm], 0.0, peak(rng, 0.6, 0.9)},
         {kBoom, drag[kBoom], v * rng.uniform(0.2, 0.45), peak(rng, 0.3, 0.5)},
         {kBucket, drag[kBucket], v * rng.uniform(0.15, 0.4), peak(rng, 0.35, 0.6)}},
        handoff(style_, rng, 0.7), Gate::kDragged, rng);
  }

  // curl; false when the bucket cannot curl past the retaining angle with a margin.
  bool add_curl(std::vector<PlannedPhase>& out, std::size_t cycle, Eigen::VectorXd& q,
                Rng& rng) const {
    // curl: bucket closed past the retaining angle while the arm is still coming in.
    // The curl stops short of a tip pointing straight back (pitch -pi), where the pitch read
    // from the machine would jump to +pi.
    const double arm_in = q[kArm] - rng.uniform(0.0, 0.1);
    const double curl = std::min(rules_.retain_curl + rng.uniform(0.15, 0.3),
                                 q[kBoom] + arm_in - kMostCurledPitch);
    if (curl < rules_.retain_curl + kCurlMargin + 0.05) return false;
    add(out, kCurl, cycle, kPile, q,
        {{kBucket, rules_.curl_sign * curl, 0.0, peak(rng, 0.7, 1.0)},
         {kArm, arm_in, 0.0, peak(rng, 0.4, 0.7)}},
        handoff(style_, rng, 0.6), Gate::kCurled, rng);
    return true;
  }

  // lift: boom up until the bucket is well clear of the heap.
  void add_lift(std::vector<PlannedPhase>& out, std::size_t cycle, Eigen::VectorXd& q,
                Rng& rng) const {
    // lift: boom up out of the heap.
    const double clear = place_.pile.z() + rules_.zone_height + rng.uniform(0.05, 0.09);
    Eigen::VectorXd lifted = q;
    lifted[kBoom] += 0.3;
    while (robot_.forward_kinematics(lifted).z() < clear &&
           lifted[kBoom] < robot_.joints[kBoom].max_position) {
      lifted[kBoom] += 0.01;
    }
    add(out, kLift, cycle, kPile, q, {{kBoom, lifted[kBoom], 0.0, peak(rng, 0.75, 1.0)}},
        handoff(style_, rng, 0.3), Gate::kCleared, rng);
  }

  // swing_to_truck and dump; false when the carry pose above the truck cannot be reached.
  bool add_carry_and_dump(std::vector<PlannedPhase>& out, std::size_t cycle, Eigen::VectorXd& q,
                          double v, Rng& rng) const {
    const Eigen::Vector3d& truck = place_.truck;
    // swing_to_truck: swing leads; boom to the carry height, arm to the truck's reach, the
    // bucket keeping the carry pitch of the lift.
    // The operator aims the bucket pivot a little short of the bed centre: opening the bucket
    // swings the tip out by up to a tool length.
    const double carry_pitch = robot_.forward_kinematics(q)[3] + jitter(rng, 0.05);
    const double pivot_x = rng.uniform(-0.03, -0.01);
    const auto above = solve(
        robot_,
        ObjectState(pivot_x + robot_.tool.norm() * std::cos(carry_pitch), jitter(rng, 0.008),
                    rng.uniform(layout_.truck_clearance[0], layout_.truck_clearance[1]),
                    carry_pitch),
        truck);
    if (!above) return false;
    add(out, kSwingToTruck, cycle, kPile, q,
        {{kSwing, (*above)[kSwing], 0.0, peak(rng, 0.8, 1.0)},
         {kBoom, (*above)[kBoom], v * rng.uniform(0.0, 0.3), peak(rng, 0.5, 0.8)},
         {kArm, (*above)[kArm], v * rng.uniform(0.2, 0.6), peak(rng, 0.5, 0.8)},
         {kBucket, (*above)[kBucket], v * rng.uniform(0.3, 0.8), peak(rng, 0.4, 0.7)}},
        handoff(style_, rng, 0.93), Gate::kNone, rng);
    // dump: the bucket opens (leading), the arm goes out a little.
    const double arm_out = q[kArm] + rng.uniform(0.06, 0.14);
    const double open_pitch = rng.uniform(-0.75, -0.55);
    // pitch = boom + arm - curl_sign x bucket on this robot family
    const double open_bucket = rules_.curl_sign * (q[kBoom] + arm_out - open_pitch);
    add(out, kDump, cycle, kTruck, q,
        {{kBucket, open_bucket, 0.0, peak(rng, 0.75, 1.0)},
         {kArm, arm_out, v * rng.uniform(0.3, 0.6), peak(rng, 0.3, 0.5)}},
        handoff(style_, rng, 0.85), Gate::kReleased, rng);
    return true;
  }

  double peak(Rng& rng, double lo, double hi) const {
    return std::min(1.0, style_.speed * rng.uniform(lo, hi));
  }

  bool within_limits(const Eigen::VectorXd& q) const {
    for (std::size_t j = 0; j < robot_.dof(); ++j) {
      const double x = q[static_cast<Eigen::Index>(j)];
      if (x < robot_.joints[j].min_position || x > robot_.joints[j].max_position) return false;
    }
    return true;
  }

  void add(std::vector<PlannedPhase>& out, Phase phase, std::size_t cycle, std::size_t object,
           Eigen::VectorXd& q, std::vector<Move> moves, double progress, Gate gate,
           Rng& rng) const {
    PlannedPhase p;
    p.phase = phase;
    p.cycle = cycle;
    p.object = object;
    p.q_from = q;
    for (const Move& m : moves) {
      if (std::abs(m.target - q[static_cast<Eigen::Index>(m.joint)]) < kMinMove) continue;
      p.moves.push_back(m);
      q[static_cast<Eigen::Index>(m.joint)] = m.target;
    }
    if (!p.moves.empty()) p.moves.front().delay = 0.0;  // the lead starts the phase
    p.q_to = q;
    p.progress = progress;
    p.gate = gate;
    if (rng.bernoulli(style_.pause_probability)) p.pause = rng.uniform(0.15, 0.6) / style_.speed;
    out.push_back(std::move(p));
  }

  const RobotModel& robot_;
  const Layout& layout_;
  const DragParams& rules_;
  const Placement& place_;
  const Style& style_;
};

// ---------------------------------------------------------------------------------------------
// Execution: strokes on the plant.

struct Stroke {
  bool active = false;
  bool braking = false;  // past the braking point: the deflection only comes down
  double from = 0.0, target = 0.0;  // [rad]
  double peak = 0.0;
  double t0 = 0.0;  // [s] start
  double direction = 1.0;
};

struct Pending {
  Move move;
  double due = 0.0;  // [s] earliest start
};

constexpr double kFinishTolerance = 0.004;  // [rad] remaining distance that counts as arrived
constexpr double kStoppedFraction = 0.02;   // x max velocity: the joint counts as stopped
constexpr double kPhaseTimeout = 8.0;       // [s] a phase taking longer has failed

struct Recording {
  std::vector<Eigen::VectorXd> q, v;  // true positions / velocities per sample
  std::vector<PhaseStart> starts;
  std::size_t dumps = 0, spills = 0, pickups = 0;
};

class Operator {
 public:
  Operator(const RobotModel& robot, ExcavatorPlant& plant, const DragParams& rules,
           const Style& style, const Placement& placement)
      : robot_(robot), plant_(plant), rules_(rules), style_(style), place_(placement) {
    const ControlPattern& pattern = plant.pattern();
    axis_of_.assign(robot.dof(), pattern.axes.size());
    for (std::size_t a = 0; a < pattern.axes.size(); ++a) axis_of_[pattern.axes[a].joint] = a;
    for (std::size_t j = 0; j < robot.dof(); ++j) {
      if (axis_of_[j] == pattern.axes.size()) {
        throw std::invalid_argument("backhoe expert: the pattern does not drive every joint");
      }
    }
    strokes_.resize(robot.dof());
    command_.assign(robot.dof(), 0.0);
    deflection_.assign(pattern.axes.size(), 0.0);
    lag_ = backhoe_plant_params().hydraulic_lag;
  }

  // Runs the phases; false when a phase times out.
  bool run(const std::vector<PlannedPhase>& phases, double rest_before, double rest_after,
           Recording& rec) {
    record(rec);
    idle(rest_before, rec);
    for (std::size_t k = 0; k < phases.size(); ++k) {
      const PlannedPhase& p = phases[k];
      PhaseStart ps;
      ps.phase = p.phase;
      ps.cycle = p.cycle;
      ps.object = p.object;
      ps.sample = k == 0 ? 0 : rec.q.size() - 1;  // the rest at the start belongs to phase 0
      const Eigen::Vector3d& object = p.object == kPile ? place_.pile : place_.truck;
      ps.start_waypoint = to_object_frame(robot_.forward_kinematics(p.q_from), object);
      ps.end_waypoint = to_object_frame(robot_.forward_kinematics(p.q_to), object);
      rec.starts.push_back(ps);
      const double t_phase = plant_.time();
      for (const Move& m : p.moves) pending_.push_back({m, t_phase + m.delay});
      // Phase under way until its handoff; the next phase's moves then overlap its tail.
      const bool last = k + 1 == phases.size();
      while (!handed_off(p, last)) {
        if (plant_.time() - t_phase > kPhaseTimeout) return false;
        step(rec);
      }
      if (p.pause >= 0.0 && !last) idle(p.pause, rec);
    }
    idle(rest_after, rec);
    return true;
  }

 private:
  bool handed_off(const PlannedPhase& p, bool last) {
    const bool standstill = pending_.empty() && all_stopped();
    if (last || p.pause >= 0.0) {
      if (!standstill) return false;
    } else {
      for (const Move& m : p.moves) {
        if (progress(m) < p.progress) return false;
      }
    }
    const Pose& pose = plant_.pose();
    switch (p.gate) {
      case Gate::kNone:
        return true;
      case Gate::kDragged:
        return dragged_ >= rules_.drag_length + kDragMargin || standstill;
      case Gate::kCurled:
        return rules_.curl_sign * plant_.position()[kBucket] >= rules_.retain_curl + kCurlMargin;
      case Gate::kCleared:
        return pose.z() - place_.pile.z() >= rules_.zone_height + kClearMargin;
      case Gate::kReleased:
        return pose[3] >= rules_.release_pitch + kReleaseMargin;
    }
    return true;
  }

  // Fraction of a move done: 0 before it starts, 1 once its stroke has finished.
  double progress(const Move& m) const {
    for (const Pending& p : pending_) {
      if (&p.move != &m && p.move.joint == m.joint && p.move.target == m.target) return 0.0;
    }
    const Stroke& s = strokes_[m.joint];
    if (!s.active || s.target != m.target) return 1.0;
    const double span = s.target - s.from;
    if (std::abs(span) < 1e-12) return 1.0;
    return std::clamp((plant_.position()[static_cast<Eigen::Index>(m.joint)] - s.from) / span,
                      0.0, 1.0);
  }

  bool stopped(std::size_t j) const {
    return !strokes_[j].active && command_[j] == 0.0 &&
           std::abs(plant_.velocity()[static_cast<Eigen::Index>(j)]) <=
               kStoppedFraction * robot_.joints[j].max_velocity;
  }

  bool all_stopped() const {
    for (std::size_t j = 0; j < robot_.dof(); ++j) {
      if (!stopped(j)) return false;
    }
    return true;
  }

  void idle(double seconds, Recording& rec) {
    const double until = plant_.time() + seconds;
    while (plant_.time() < until - 1e-9) step(rec);
  }

  void start_due_strokes() {
    const double t = plant_.time();
    for (auto it = pending_.begin(); it != pending_.end();) {
      const std::size_t j = it->move.joint;
      const double q = plant_.position()[static_cast<Eigen::Index>(j)];
      const double direction = it->move.target >= q ? 1.0 : -1.0;
      Stroke& s = strokes_[j];
      bool started = false;
      if (it->due <= t + 1e-9) {
        if (s.active && !s.braking && s.direction == direction) {
          s.target = it->move.target;  // same way: carry on to the new target
          s.peak = std::max(s.peak, it->move.peak);
          started = true;
        } else if (!s.active && stopped(j)) {
          s = Stroke{true, false, q, it->move.target, it->move.peak, t, direction};
          started = true;
          if (std::abs(it->move.target - q) <= kFinishTolerance) s.active = false;
        }
      }
      it = started ? pending_.erase(it) : it + 1;
    }
  }

  // Deflection for joint j this sample, in joint terms (+1 = full positive velocity).
  double desired(std::size_t j) {
    Stroke& s = strokes_[j];
    if (!s.active || s.braking) return 0.0;
    const auto i = static_cast<Eigen::Index>(j);
    const double vmax = robot_.joints[j].max_velocity;
    const double remaining = s.direction * (s.target - plant_.position()[i]);
    // What the joint will still travel once the deflection is taken back: the lag's share.
    const double coast = std::abs(plant_.velocity()[i]) * lag_;
    const double room = remaining - coast;
    if (remaining <= kFinishTolerance || room <= 0.0) {
      s.braking = true;
      return 0.0;
    }
    const double x = std::min(1.0, (plant_.time() - s.t0) / style_.ramp);
    const double rise = s.peak * 0.5 * (1.0 - std::cos(std::numbers::pi * x));
    const double brake = std::sqrt(2.0 * style_.brake * room) / vmax;
    return s.direction * std::min(rise, brake);
  }

  void step(Recording& rec) {
    start_due_strokes();
    const double dt = plant_.sample_period();
    const double rate = 2.5 / style_.ramp * dt;  // largest deflection change per sample
    const ControlPattern& pattern = plant_.pattern();
    for (std::size_t j = 0; j < robot_.dof(); ++j) {
      const double want = desired(j);
      command_[j] += std::clamp(want - command_[j], -rate, rate);
      if (std::abs(command_[j]) < 1e-9 && want == 0.0) command_[j] = 0.0;
      Stroke& s = strokes_[j];
      if (s.active && s.braking && command_[j] == 0.0) s.active = false;
      const StickAxis& ax = pattern.axes[axis_of_[j]];
      deflection_[axis_of_[j]] = command_[j] / ax.sign;
    }
    const double r0 = radial();
    const PlantEvent e = plant_.step(deflection_.data());
    const double r1 = radial();
    // The expert's own sense of how far it has dragged: radial travel toward the machine with
    // the tool low in the pile since the last pickup or release.
    const Pose& pose = plant_.pose();
    if (r1 < r0 && pose.z() - place_.pile.z() <= rules_.drag_height &&
        std::hypot(pose.x() - place_.pile.x(), pose.y() - place_.pile.y()) <=
            rules_.zone_radius) {
      dragged_ += r0 - r1;
    }
    if (e != PlantEvent::kNone) dragged_ = 0.0;
    rec.pickups += e == PlantEvent::kPickup;
    rec.dumps += e == PlantEvent::kDump;
    rec.spills += e == PlantEvent::kSpill;
    record(rec);
  }

  double radial() const {
    const Eigen::Vector3d& c = robot_.joints.front().origin;
    return std::hypot(plant_.pose().x() - c.x(), plant_.pose().y() - c.y());
  }

  void record(Recording& rec) const {
    rec.q.push_back(plant_.position());
    rec.v.push_back(plant_.velocity());
  }

  const RobotModel& robot_;
  ExcavatorPlant& plant_;
  const DragParams& rules_;
  const Style& style_;
  const Placement& place_;
  std::vector<std::size_t> axis_of_;
  std::vector<Stroke> strokes_;
  std::vector<Pending> pending_;
  std::vector<double> command_;
  std::vector<double> deflection_;
  double lag_ = 0.1;
  double dragged_ = 0.0;
};

// ---------------------------------------------------------------------------------------------
// Sensor model.

class DriftingSensor {
 public:
  DriftingSensor(double drift_sd, double white_sd, double quantum, double dt, Rng& rng)
      : drift_sd_(drift_sd), white_sd_(white_sd), quantum_(quantum) {
    constexpr double kTimeConstant = 4.0;  // [s] of the drift
    decay_ = std::exp(-dt / kTimeConstant);
    innovation_ = drift_sd * std::sqrt(1.0 - decay_ * decay_);
    drift_ = drift_sd_ * rng.normal();
  }
  double read(double truth, Rng& rng) {
    const double value = truth + drift_ + white_sd_ * rng.normal();
    drift_ = decay_ * drift_ + innovation_ * rng.normal();
    return quantum_ > 0.0 ? quantum_ * std::round(value / quantum_) : value;
  }

 private:
  double drift_sd_, white_sd_, quantum_;
  double decay_ = 1.0, innovation_ = 0.0, drift_ = 0.0;
};

std::string demo_name(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "demo_%03zu", i);
  return buf;
}

void validate(const SimOptions& o) {
  if (o.cycles < 1) throw std::invalid_argument("simulate_backhoe: cycles must be >= 1");
  if (!(o.position_noise >= 0.0) || !(o.velocity_noise >= 0.0) ||
      !std::isfinite(o.position_noise) || !std::isfinite(o.velocity_noise)) {
    throw std::invalid_argument("simulate_backhoe: noise levels must be finite and >= 0");
  }
}

constexpr int kMaxDemoAttempts = 40;
constexpr int kMaxCycleDraws = 100;

// Every cycle's phases, each cycle redrawn up to kMaxCycleDraws times; nullopt when a cycle
// cannot be planned.
std::optional<std::vector<PlannedPhase>> plan_cycles(CyclePlanner& planner,
                                                     const Placement& placement,
                                                     std::size_t cycles, Rng& rng) {
  std::vector<PlannedPhase> phases;
  Eigen::VectorXd q = placement.start;
  for (std::size_t c = 0; c < cycles; ++c) {
    std::optional<std::vector<PlannedPhase>> cycle;
    for (int draw = 0; draw < kMaxCycleDraws && !cycle; ++draw) {
      Eigen::VectorXd qc = q;
      cycle = planner.plan(c, qc, rng);
      if (cycle) q = qc;
    }
    if (!cycle) return std::nullopt;
    phases.insert(phases.end(), cycle->begin(), cycle->end());
  }
  return phases;
}

// The demonstration (sensor readings with drifting noise) and its ground truth from a
// recording of the closed-loop expert.
SimulatedDemo demo_from_recording(const RobotModel& robot, const SimOptions& options,
                                  std::size_t index, const TruckTask& task, double sample_period,
                                  double speed, Recording& rec) {
  const double dt = sample_period;
  SimulatedDemo out;
  out.speed_factor = speed;
  const std::size_t samples = rec.q.size();
  const auto rows = static_cast<Eigen::Index>(samples);
  const auto cols = static_cast<Eigen::Index>(robot.dof());
  Demonstration& demo = out.demo;
  demo.name = demo_name(index);
  demo.objects = task.objects();
  demo.time.resize(samples);
  for (std::size_t i = 0; i < samples; ++i) demo.time[i] = static_cast<double>(i) * dt;
  out.true_position.resize(rows, cols);
  out.true_velocity.resize(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    out.true_position.row(i) = rec.q[static_cast<std::size_t>(i)].transpose();
    out.true_velocity.row(i) = rec.v[static_cast<std::size_t>(i)].transpose();
  }
  Rng noise(derive_seed(options.seed, index, kNoiseStream));
  const double p = options.position_noise, v = options.velocity_noise;
  std::vector<DriftingSensor> pos_sensor, vel_sensor;
  for (Eigen::Index j = 0; j < cols; ++j) {
    pos_sensor.emplace_back(p, 0.5 * p, 0.75 * p, dt, noise);
    vel_sensor.emplace_back(0.5 * v, 0.75 * v, 0.0, dt, noise);
  }
  demo.position.resize(rows, cols);
  demo.velocity.resize(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      const auto js = static_cast<std::size_t>(j);
      demo.position(i, j) = pos_sensor[js].read(out.true_position(i, j), noise);
      demo.velocity(i, j) = vel_sensor[js].read(out.true_velocity(i, j), noise);
    }
  }
  demo.pose = poses_from_positions(robot, demo.position);
  out.true_pose = poses_from_positions(robot, out.true_position);
  out.true_primitive.resize(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    out.true_primitive[i] = true_primitive(robot, rec.v[i].data());
  }
  out.phase_starts = std::move(rec.starts);
  // Every phase owns at least one sample, also when one hands off on its first sample.
  for (std::size_t k = 1; k < out.phase_starts.size(); ++k) {
    out.phase_starts[k].sample =
        std::min(std::max(out.phase_starts[k].sample, out.phase_starts[k - 1].sample + 1),
                 samples - 1);
  }
  out.phase.assign(samples, out.phase_starts.front().phase);
  label_phases(out);
  return out;
}

SimulatedDemo make_demo(const RobotModel& robot, const SimOptions& options, std::size_t index) {
  const Layout layout;
  const DragParams rules = backhoe_drag_params();
  Rng rng(derive_seed(options.seed, index, kPlanStream));
  for (int attempt = 0; attempt < kMaxDemoAttempts; ++attempt) {
    const Placement placement = draw_feasible_placement(robot, layout, rng);
    const Style style = draw_style(rng);
    CyclePlanner planner(robot, layout, rules, placement, style);
    const auto phases = plan_cycles(planner, placement, options.cycles, rng);
    if (!phases) continue;
    const std::string pattern = rng.bernoulli(0.5) ? "iso" : "sae";
    auto plant = make_backhoe_plant(robot, pattern);
    TruckTask task;
    task.pile = placement.pile;
    task.truck = placement.truck;
    task.start = placement.start;
    plant->reset(task);
    Operator op(robot, *plant, rules, style, placement);
    Recording rec;
    const double rest_before = rng.uniform(0.4, 0.8);
    const double rest_after = rng.uniform(0.4, 0.8);
    if (!op.run(*phases, rest_before, rest_after, rec)) continue;
    if (rec.dumps != options.cycles || rec.spills != 0) continue;

    return demo_from_recording(robot, options, index, task, plant->sample_period(), style.speed,
                               rec);
  }
  throw std::runtime_error("simulate_backhoe: demo " + std::to_string(index) +
                           " did not load the truck in every cycle after " +
                           std::to_string(kMaxDemoAttempts) + " attempts");
}

}  // namespace

const std::vector<std::string>& backhoe_phases() {
  static const std::vector<std::string> names = {
      "approach", "penetrate", "drag", "curl", "lift", "swing_to_truck", "dump"};
  return names;
}

TruckTask draw_backhoe_task(std::uint64_t seed) {
  static const RobotModel robot = backhoe();
  const Layout layout;
  Rng rng(derive_seed(seed, 0, kTaskStream));
  const Placement p = draw_feasible_placement(robot, layout, rng);
  TruckTask task;
  task.pile = p.pile;
  task.truck = p.truck;
  task.start = p.start;
  return task;
}

SimulatedDataset simulate_backhoe(const SimOptions& options) {
  validate(options);
  SimulatedDataset out;
  out.robot = backhoe();
  out.phase_names = backhoe_phases();
  out.phase_objects = {kTruck, kPile, kPile, kPile, kPile, kPile, kTruck};
  out.object_names = {"pile", "truck"};
  out.demos.reserve(options.demos);
  for (std::size_t i = 0; i < options.demos; ++i) {
    out.demos.push_back(make_demo(out.robot, options, i));
  }
  return out;
}

}  // namespace coteach::sim
