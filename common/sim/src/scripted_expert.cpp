// Truck-loading scripted expert and the ground truth shared by all experts.
#include "coteach/sim/scripted_expert.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/random.hpp"
#include "phase_solver.hpp"
#include "trajectory.hpp"

namespace coteach::sim {
namespace {

using detail::Plan;
using detail::PlannedPhase;
using detail::Timing;

enum Phase : int {
  kLowerPile = 0,
  kReach,
  kDig,
  kLift,
  kSwingToTruck,
  kLowerTruck,
  kDump,
  kRaise,
  kSwingToPile,
};
constexpr std::size_t kPile = 0;
constexpr std::size_t kTruck = 1;
constexpr Eigen::Index kSwing = 0, kBoom = 1, kArm = 2, kBucket = 3;

constexpr double kDeg = std::numbers::pi / 180.0;

// Task layout for the reference excavator (1/14 scale); other excavators get it scaled by their
// reach (see scaled_layout). Offsets are in the object's radial frame: x away from the robot.
struct Layout {
  double pile_bearing = 25.0 * kDeg;  // +- [rad]
  double pile_distance[2] = {0.42, 0.56};
  double truck_bearing[2] = {60.0 * kDeg, 115.0 * kDeg};
  double truck_distance[2] = {0.38, 0.52};
  double truck_height = 0.12;  // bed [m]
  // Waypoints: x, y, z [m] relative to the object, pitch [rad].
  ObjectState dig_entry = ObjectState(0.10, 0.0, 0.04, -1.1);  // bucket teeth down, arm out
  // The boom is held during the dig, so arm and bucket can place the tool at the fill point but
  // not also choose its pitch: the fill pitch (about -1.9 to -2.7) follows from the geometry and
  // the value here is unused.
  ObjectState fill = ObjectState(-0.06, 0.0, 0.02, 0.0);
  ObjectState above_truck = ObjectState(0.0, 0.0, 0.12, 0.0);  // pitch: whatever the carry gives
  ObjectState dump = ObjectState(0.0, 0.0, 0.05, 0.0);
  double position_jitter = 0.01;       // [m] per axis and cycle
  double pitch_jitter = 0.04;          // [rad]
  double lift = 0.25;                  // [rad] boom up after the dig
  double raise = 0.15;                 // [rad] boom up after the dump, clearing the truck side
  double above_pile = 0.25;            // [rad] boom above the dig-entry angle while swinging back
  double boom_jitter = 0.03;           // [rad]
  double dump_share[2] = {0.35, 0.5};  // fraction of the arm's way back out done while dumping
  // [m] how far the swing and the lowering at the truck may miss their waypoints: radially (the
  // bucket still over the bed), laterally and in height.
  double truck_tolerance[3] = {0.06, 0.01, 0.015};
};

double reach(const ExcavatorGeometry& g) {
  return g.pivot_radial + g.length[0] + g.length[1] + g.length[2];
}

// How much larger than the default excavator this one is: its reach over the default's.
double scale_of(const ExcavatorGeometry& g) {
  static const double reference = reach(*excavator_geometry(default_excavator()));
  return reach(g) / reference;
}

// The same task for a larger or smaller excavator: every length scales with the reach, angles
// stay, so a uniformly scaled robot performs the same joint motions.
Layout scaled_layout(const ExcavatorGeometry& g) {
  const double s = scale_of(g);
  Layout l;
  for (double* v : {&l.pile_distance[0], &l.pile_distance[1], &l.truck_distance[0],
                    &l.truck_distance[1], &l.truck_height, &l.position_jitter,
                    &l.truck_tolerance[0], &l.truck_tolerance[1], &l.truck_tolerance[2]}) {
    *v *= s;
  }
  for (ObjectState* w : {&l.dig_entry, &l.fill, &l.above_truck, &l.dump}) w->head<3>() *= s;
  return l;
}

// The world's task rules (PlantParams defaults) with their lengths scaled as the layout is: what
// the expert's demos are judged by.
PlantParams scaled_rules(const ExcavatorGeometry& g) {
  const double s = scale_of(g);
  PlantParams p;
  for (double* v : {&p.dig_radius, &p.dig_height, &p.bed_half_length, &p.bed_half_width}) *v *= s;
  return p;
}

// Residual weights (radial, lateral, z [1], pitch [m/rad]) of the constrained phase solves.
// The boom alone moves the tool on a circle that is nearly vertical over the truck: it sets the
// height well, the radial distance hardly at all, so height dominates.
const Eigen::Vector4d kTruckWeights(0.3, 1.0, 1.0, 0.0);

// Feasibility limits of a scripted cycle: every move large enough to show its primitive clearly,
// and the tool close enough to each waypoint.
constexpr double kMinMove = 0.10;      // [rad] the main joint(s) of a phase
constexpr double kMinBoomMove = 0.05;  // [rad] the boom's share in the swing phases and dump arm
constexpr int kMaxPlacementAttempts = 1000;
constexpr int kMaxCycleRedraws = 200;  // per placement
constexpr int kMaxCleanTakes = 200;    // draws of a demo until one spills nothing

struct CycleDraw {
  ObjectState dig, fill, above_truck, dump;
  double lift = 0.0, raise = 0.0, above_pile = 0.0, dump_share = 0.0;
};

ObjectState jitter(const ObjectState& s, const Layout& l, Rng& rng) {
  ObjectState out = s;
  for (int k = 0; k < 3; ++k) out[k] += l.position_jitter * rng.normal();
  out[3] += l.pitch_jitter * rng.normal();
  return out;
}

CycleDraw draw_cycle(const Layout& l, Rng& rng) {
  CycleDraw d;
  d.dig = jitter(l.dig_entry, l, rng);
  d.fill = jitter(l.fill, l, rng);
  d.above_truck = jitter(l.above_truck, l, rng);
  d.dump = jitter(l.dump, l, rng);
  d.lift = l.lift + l.boom_jitter * rng.normal();
  d.raise = l.raise + l.boom_jitter * rng.normal();
  d.above_pile = l.above_pile + l.boom_jitter * rng.normal();
  d.dump_share = rng.uniform(l.dump_share[0], l.dump_share[1]);
  return d;
}

CycleDraw nominal_cycle(const Layout& l) {
  CycleDraw d;
  d.dig = l.dig_entry;
  d.fill = l.fill;
  d.above_truck = l.above_truck;
  d.dump = l.dump;
  d.lift = l.lift;
  d.raise = l.raise;
  d.above_pile = l.above_pile;
  d.dump_share = 0.5 * (l.dump_share[0] + l.dump_share[1]);
  return d;
}

Eigen::Vector3d place(double bearing, double distance, double z) {
  return Eigen::Vector3d(distance * std::cos(bearing), distance * std::sin(bearing), z);
}

bool within_limits(const RobotModel& robot, const Eigen::VectorXd& q) {
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    const double v = q[static_cast<Eigen::Index>(j)];
    if (v < robot.joints[j].min_position || v > robot.joints[j].max_position) return false;
  }
  return true;
}

class TruckPlanner {
 public:
  TruckPlanner(const RobotModel& robot, const ExcavatorGeometry& geometry, const Layout& layout,
               Eigen::Vector3d pile, Eigen::Vector3d truck)
      : robot_(robot),
        geometry_(geometry),
        layout_(layout),
        pile_(std::move(pile)),
        truck_(std::move(truck)) {}

  // nullopt when some scripted motion cannot reach its waypoint or would not show its
  // primitive; *failed is then the cycle whose draw (or the next one) is to blame.
  std::optional<Plan> plan(const std::vector<CycleDraw>& draws, std::size_t* failed) {
    const std::size_t cycles = draws.size() - 1;  // the extra draw is the next dig entry
    std::vector<Eigen::VectorXd> dig(draws.size());
    *failed = 0;
    for (std::size_t c = 0; c < draws.size(); ++c) {
      *failed = c;
      const Pose w = from_object_frame(draws[c].dig, pile_);
      auto q = excavator_ik(geometry_, robot_, w.head<3>(), w[3]);
      if (!q) return std::nullopt;
      dig[c] = *q;
    }
    // Rest: above the pile, as if the previous cycle had just dumped and swung back.
    *failed = 0;
    const auto fill0 = solve_fill(dig[0], draws[0]);
    if (!fill0) return std::nullopt;
    Plan plan;
    plan.rest = dig[0];
    plan.rest[kBoom] += draws[0].above_pile;
    plan.rest[kArm] = (*fill0)[kArm] + draws[0].dump_share * (dig[0][kArm] - (*fill0)[kArm]);
    if (!within_limits(robot_, plan.rest)) return std::nullopt;

    Eigen::VectorXd q = plan.rest;
    for (std::size_t c = 0; c < cycles; ++c) {
      *failed = c;
      if (!add_at_pile(plan, c, draws[c], dig[c], q)) return std::nullopt;
      if (!add_at_truck(plan, c, draws[c], dig[c + 1], draws[c + 1].above_pile, q)) {
        return std::nullopt;
      }
    }
    return plan;
  }

 private:
  // lower_pile, reach, dig and lift of cycle c from q (updated) to the dig entry qd; false when
  // a motion would be too short to show its primitive or leave the joint limits.
  bool add_at_pile(Plan& plan, std::size_t c, const CycleDraw& d, const Eigen::VectorXd& qd,
                   Eigen::VectorXd& q) {
    if (q[kBoom] - qd[kBoom] < kMinMove) return false;
    add(plan, kLowerPile, c, kPile, {{kBoom, qd[kBoom]}}, q);
    if (qd[kArm] - q[kArm] < kMinMove) return false;
    add(plan, kReach, c, kPile, {{kArm, qd[kArm]}}, q);
    // The dump left the bucket at this dig's entry angle and the swing aimed at it, so the
    // tool is exactly at the dig-entry waypoint now.
    const auto fill = solve_fill(q, d);
    if (!fill) return false;
    add(plan, kDig, c, kPile, {{kArm, (*fill)[kArm]}, {kBucket, (*fill)[kBucket]}}, q);
    add(plan, kLift, c, kPile, {{kBoom, q[kBoom] + d.lift}}, q);
    if (!within_limits(robot_, q)) return false;
    return true;
  }

  // swing_to_truck, lower_truck, dump, raise and swing_to_pile of cycle c, ending above the
  // next dig entry next_dig (boom next_above_pile [rad] higher); false as for add_at_pile.
  bool add_at_truck(Plan& plan, std::size_t c, const CycleDraw& d,
                    const Eigen::VectorXd& next_dig, double next_above_pile,
                    Eigen::VectorXd& q) {
    Eigen::VectorXd qt = q;
    const Pose above = from_object_frame(d.above_truck, truck_);
    qt[kSwing] = std::atan2(above.y(), above.x());
    const ObjectState miss =
        detail::solve_phase_joints(robot_, qt, {std::size_t{kSwing}, std::size_t{kBoom}},
                                   d.above_truck, truck_, kTruckWeights);
    if (!truck_reached(miss) || qt[kSwing] - q[kSwing] < kMinMove ||
        qt[kBoom] - q[kBoom] < kMinBoomMove) {
      return false;
    }
    add(plan, kSwingToTruck, c, kPile, {{kSwing, qt[kSwing]}, {kBoom, qt[kBoom]}}, q);

    Eigen::VectorXd qu = q;
    const ObjectState miss_dump = detail::solve_phase_joints(robot_, qu, {std::size_t{kBoom}},
                                                             d.dump, truck_, kTruckWeights);
    if (!truck_reached(miss_dump)) return false;
    if (q[kBoom] - qu[kBoom] < kMinMove) return false;
    add(plan, kLowerTruck, c, kTruck, {{kBoom, qu[kBoom]}}, q);

    // Dumping opens the bucket to the next dig's entry angle and carries the arm part of the
    // way back out (`reach` does the rest at the pile); the bucket leads: 2221, then 2211.
    const double arm_out = q[kArm] + d.dump_share * (next_dig[kArm] - q[kArm]);
    if (arm_out - q[kArm] < kMinBoomMove || next_dig[kBucket] - q[kBucket] < kMinMove) {
      return false;
    }
    add(plan, kDump, c, kTruck, {{kBucket, next_dig[kBucket]}, {kArm, arm_out, Timing::kAfter}},
        q);
    add(plan, kRaise, c, kTruck, {{kBoom, q[kBoom] + d.raise}}, q);
    if (!within_limits(robot_, q)) return false;

    const double boom_above = next_dig[kBoom] + next_above_pile;
    if (q[kSwing] - next_dig[kSwing] < kMinMove || q[kBoom] - boom_above < kMinBoomMove) {
      return false;
    }
    // Boom down while the swing is ending: 3222 then 3322.
    add(plan, kSwingToPile, c, kTruck,
        {{kSwing, next_dig[kSwing]}, {kBoom, boom_above, Timing::kEnd}}, q);
    if (!within_limits(robot_, q)) return false;
    return true;
  }

  struct Target {
    Eigen::Index joint;
    double value;
    Timing timing = Timing::kStart;
  };

  static void add(Plan& plan, Phase phase, std::size_t cycle, std::size_t object,
                  std::initializer_list<Target> targets, Eigen::VectorXd& q) {
    PlannedPhase p;
    p.phase = phase;
    p.cycle = cycle;
    p.object = object;
    for (const Target& t : targets) {
      p.moves.push_back({static_cast<std::size_t>(t.joint), t.value, t.timing});
      q[t.joint] = t.value;
    }
    plan.phases.push_back(std::move(p));
  }

  // Arm in and bucket curl from the dig entry with the boom held: the elbow stays put, so the
  // arm and bucket form a two-link chain from it to the fill point, solved exactly in the
  // vertical plane of the swing; of its two branches the one that curls is taken. The fill
  // pitch follows from the geometry.
  std::optional<Eigen::VectorXd> solve_fill(const Eigen::VectorXd& entry, const CycleDraw& d) {
    const ExcavatorGeometry& g = geometry_;
    const Pose target = from_object_frame(d.fill, pile_);
    const double heading = entry[kSwing];
    const double radial = (target.x() - g.swing_origin.x()) * std::cos(heading) +
                          (target.y() - g.swing_origin.y()) * std::sin(heading);
    const double boom_angle = entry[kBoom] + g.offset[0];
    const double u = radial - g.pivot_radial - g.length[0] * std::cos(boom_angle);
    const double w = target.z() - g.pivot_height - g.length[0] * std::sin(boom_angle);
    const double l2 = g.length[1];
    const double l3 = g.length[2];
    if (!(l3 > 0.0)) return std::nullopt;  // without a bucket link the curl moves nothing
    const double c = (u * u + w * w - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
    if (c > 1.0 || c < -1.0) return std::nullopt;
    std::optional<Eigen::VectorXd> best;
    double best_margin = kMinMove;
    for (double sign : {-1.0, 1.0}) {
      const double gamma = sign * std::acos(c);  // tool link relative to the arm link
      const double arm_angle =
          std::atan2(w, u) - std::atan2(l3 * std::sin(gamma), l2 + l3 * std::cos(gamma));
      Eigen::VectorXd q = entry;
      q[kArm] = std::remainder(arm_angle - g.offset[1] - entry[kBoom] - entry[kArm],
                               2.0 * std::numbers::pi) +
                entry[kArm];
      q[kBucket] = std::remainder(gamma + g.offset[1] - g.offset[2] - entry[kBucket],
                                  2.0 * std::numbers::pi) +
                   entry[kBucket];
      if (!within_limits(robot_, q)) continue;
      const double margin = std::min(entry[kArm] - q[kArm], entry[kBucket] - q[kBucket]);
      if (margin >= best_margin) {
        best_margin = margin;
        best = q;
      }
    }
    return best;
  }

  bool truck_reached(const ObjectState& miss) const {
    return std::abs(miss.x()) <= layout_.truck_tolerance[0] &&
           std::abs(miss.y()) <= layout_.truck_tolerance[1] &&
           std::abs(miss.z()) <= layout_.truck_tolerance[2];
  }

  const RobotModel& robot_;
  const ExcavatorGeometry& geometry_;
  const Layout& layout_;
  Eigen::Vector3d pile_;
  Eigen::Vector3d truck_;
};

std::string demo_name(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "demo_%03zu", i);
  return buf;
}

}  // namespace

const std::vector<std::string>& truck_loading_phases() {
  static const std::vector<std::string> names = {"lower_pile", "reach",          "dig",
                                                 "lift",       "swing_to_truck", "lower_truck",
                                                 "dump",       "raise",          "swing_to_pile"};
  return names;
}

namespace {

// The rendered cycles judged by the world's task rules (TruckMonitor) on the noise-free motion:
// every cycle ends in a dump and no load is spilled.
bool dumps_every_load(const RobotModel& robot, const PlantParams& rules, const SimulatedDemo& d,
                      const Eigen::Vector3d& pile, const Eigen::Vector3d& truck,
                      std::size_t cycles) {
  TruckMonitor monitor(robot, rules);
  TruckTask task;
  task.pile = pile;
  task.truck = truck;
  task.start = d.true_position.row(0).transpose();
  monitor.reset(task);
  const double dt = 1.0 / robot.sample_rate;
  std::size_t dumps = 0;
  for (Eigen::Index i = 1; i < d.true_position.rows(); ++i) {
    const Eigen::VectorXd q = d.true_position.row(i).transpose();
    const Eigen::VectorXd v = d.true_velocity.row(i).transpose();
    const PlantEvent e = monitor.update(q.data(), v.data(), dt);
    if (e == PlantEvent::kSpill) return false;
    if (e == PlantEvent::kDump) ++dumps;
  }
  return dumps == cycles;
}

SimulatedDataset simulate(const RobotModel& robot, const SimOptions& options, bool judged) {
  const auto geometry = excavator_geometry(robot);
  if (!geometry) {
    throw std::invalid_argument("simulate_truck_loading: robot '" + robot.name +
                                "' is not a 4-joint swing/boom/arm/bucket excavator (swing about "
                                "+z, boom, arm and bucket about -y)");
  }
  detail::validate_options(options);
  const Layout layout = scaled_layout(*geometry);
  const PlantParams rules = scaled_rules(*geometry);
  SimulatedDataset out;
  out.robot = robot;
  out.phase_names = truck_loading_phases();
  out.phase_objects = {kPile, kPile, kPile, kPile, kPile, kTruck, kTruck, kTruck, kTruck};
  out.object_names = {"pile", "truck"};
  out.demos.reserve(options.demos);
  for (std::size_t i = 0; i < options.demos; ++i) {
    Rng plan_rng(derive_seed(options.seed, i, 1));
    Rng timing_rng(derive_seed(options.seed, i, 2));
    Rng noise_rng(derive_seed(options.seed, i, 3));
    const double speed_factor = plan_rng.uniform(0.85, 1.15);
    // An expert does not drop its load: a demo that spills one (the open-loop timing can carry
    // the release past the bed's end) is drawn again, placement included.
    for (int take = 0;; ++take) {
      std::optional<Plan> plan;
      Eigen::Vector3d pile, truck;
      // A placement is kept when the un-jittered cycle is feasible; a cycle whose jitter makes a
      // motion infeasible is then redrawn.
      for (int attempt = 0; attempt < kMaxPlacementAttempts && !plan; ++attempt) {
        pile = place(plan_rng.uniform(-layout.pile_bearing, layout.pile_bearing),
                     plan_rng.uniform(layout.pile_distance[0], layout.pile_distance[1]), 0.0);
        truck = place(plan_rng.uniform(layout.truck_bearing[0], layout.truck_bearing[1]),
                      plan_rng.uniform(layout.truck_distance[0], layout.truck_distance[1]),
                      layout.truck_height);
        TruckPlanner planner(robot, *geometry, layout, pile, truck);
        std::size_t failed = 0;
        if (!planner.plan(std::vector<CycleDraw>(2, nominal_cycle(layout)), &failed)) continue;
        std::vector<CycleDraw> draws;
        for (std::size_t c = 0; c <= options.cycles; ++c) {
          draws.push_back(draw_cycle(layout, plan_rng));
        }
        for (int redraw = 0; redraw < kMaxCycleRedraws; ++redraw) {
          plan = planner.plan(draws, &failed);
          if (plan) break;
          draws[failed] = draw_cycle(layout, plan_rng);
          if (failed + 1 < draws.size()) draws[failed + 1] = draw_cycle(layout, plan_rng);
        }
      }
      if (!plan) {
        throw std::runtime_error(
            "simulate_truck_loading: no feasible pile/truck placement for robot '" + robot.name +
            "'");
      }
      SimulatedDemo demo = detail::render_demo(robot, *plan, {{"pile", pile}, {"truck", truck}},
                                               demo_name(i), speed_factor, timing_rng, noise_rng,
                                               {options.position_noise, options.velocity_noise});
      if (!judged || dumps_every_load(robot, rules, demo, pile, truck, options.cycles)) {
        out.demos.push_back(std::move(demo));
        break;
      }
      if (take + 1 >= kMaxCleanTakes) {
        throw std::runtime_error("simulate_truck_loading: no demo without a spill in " +
                                 std::to_string(kMaxCleanTakes) + " draws for robot '" +
                                 robot.name + "'");
      }
    }
  }
  return out;
}

}  // namespace

SimulatedDataset simulate_truck_loading(const RobotModel& robot, const SimOptions& options) {
  return simulate(robot, options, true);
}

TruckTask draw_truck_task(const RobotModel& robot, std::uint64_t seed) {
  SimOptions options;
  options.demos = 1;
  options.cycles = 1;
  options.seed = seed;
  // The placement and start pose only: the one-cycle demo is not judged, so a placement does not
  // depend on how that cycle's dump went.
  const SimulatedDataset ds = simulate(robot, options, false);
  const SimulatedDemo& demo = ds.demos.front();
  TruckTask task;
  task.pile = demo.demo.objects.at(0).position;
  task.truck = demo.demo.objects.at(1).position;
  task.start = demo.true_position.row(0).transpose();
  return task;
}

std::vector<GroundTruthSubgoal> ground_truth_subgoals(const SimulatedDataset& dataset) {
  const std::size_t phases = dataset.phase_names.size();
  std::vector<GroundTruthSubgoal> out(phases);
  std::vector<ObjectState> sum(phases, ObjectState::Zero());
  std::vector<ObjectState> sum2(phases, ObjectState::Zero());
  for (std::size_t p = 0; p < phases; ++p) {
    out[p].phase = dataset.phase_names[p];
    out[p].phase_index = static_cast<int>(p);
    out[p].object_index = p < dataset.phase_objects.size() ? dataset.phase_objects[p] : 0;
    if (out[p].object_index < dataset.object_names.size()) {
      out[p].object = dataset.object_names[out[p].object_index];
    }
  }
  for (const SimulatedDemo& sd : dataset.demos) {
    for (const PhaseStart& ps : sd.phase_starts) {
      const auto p = static_cast<std::size_t>(ps.phase);
      if (p >= phases) continue;
      const Pose pose = sd.true_pose.row(static_cast<Eigen::Index>(ps.sample)).transpose();
      const ObjectState s = to_object_frame(pose, sd.demo.objects.at(out[p].object_index).position);
      sum[p] += s;
      sum2[p] += s.cwiseProduct(s);
      ++out[p].count;
    }
  }
  for (std::size_t p = 0; p < phases; ++p) {
    if (out[p].count == 0) continue;
    const double n = static_cast<double>(out[p].count);
    out[p].mean = sum[p] / n;
    const ObjectState var = (sum2[p] / n - out[p].mean.cwiseProduct(out[p].mean)).cwiseMax(0.0);
    out[p].stddev = var.cwiseSqrt();
  }
  return out;
}

}  // namespace coteach::sim
