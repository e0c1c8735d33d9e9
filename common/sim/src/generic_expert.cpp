// Joint-space scripted expert for any robot: lets robots other than the excavator (2-joint arms,
// 6-joint manipulators) run through the whole pipeline end to end.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "coteach/sim/random.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "trajectory.hpp"

namespace coteach::sim {
namespace {

constexpr std::uint64_t kLayoutIndex = 0x6c61796f7574ull;  // layout stream, shared by all demos
constexpr double kScaleCap = 3.0;       // [rad] motion sizes scale with min(range, this)
constexpr double kCentre = 0.4;         // W0 within the central 1 - 2 * kCentre of the range
constexpr double kMoveMin = 0.20;       // x scale: size of a waypoint-to-waypoint move...
constexpr double kMoveMax = 0.35;       // ...between these
constexpr double kDemoJitter = 0.02;    // x scale, per demo (task configuration)
constexpr double kCycleJitter = 0.005;  // x scale, per cycle and target
constexpr double kObjectDrop = 0.02;    // [m] objects sit this far below the tool point

const std::vector<std::string> kPhaseNames = {"leave_a", "to_b", "leave_b", "to_a"};

void validate_robot(const RobotModel& robot) {
  if (robot.dof() < 2) {
    throw std::invalid_argument("simulate_generic: robot '" + robot.name +
                                "' needs at least 2 joints");
  }
  if (robot.dof() > kMaxJoints) {
    throw std::invalid_argument("simulate_generic: robot has more than 32 joints");
  }
  for (const JointSpec& j : robot.joints) {
    if (!std::isfinite(j.min_position) || !std::isfinite(j.max_position) ||
        !(j.max_position > j.min_position)) {
      throw std::invalid_argument("simulate_generic: joint '" + j.name +
                                  "' needs finite limits with min < max");
    }
    if (!(j.max_velocity > 0.0) || !std::isfinite(j.max_velocity)) {
      throw std::invalid_argument("simulate_generic: joint '" + j.name +
                                  "' needs max_velocity > 0");
    }
  }
}

struct GenericLayout {
  std::vector<std::size_t> set_a, set_b;  // disjoint joint sets
  Eigen::VectorXd w0;                     // [rad]
  Eigen::VectorXd delta;                  // [rad] move of each joint in A or B (0 elsewhere)
  Eigen::VectorXd scale;                  // [rad] per joint
};

GenericLayout make_layout(const RobotModel& robot, std::uint64_t seed) {
  Rng rng(derive_seed(seed, kLayoutIndex, 0));
  const std::size_t n = robot.dof();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i = n - 1; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
  const std::size_t size_a = n >= 3 ? 1 + rng.below(2) : 1;
  const std::size_t size_b = n - size_a >= 2 ? 1 + rng.below(2) : 1;
  GenericLayout l;
  l.set_a.assign(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(size_a));
  l.set_b.assign(order.begin() + static_cast<std::ptrdiff_t>(size_a),
                 order.begin() + static_cast<std::ptrdiff_t>(size_a + size_b));
  const auto dof = static_cast<Eigen::Index>(n);
  l.w0.resize(dof);
  l.delta = Eigen::VectorXd::Zero(dof);
  l.scale.resize(dof);
  for (std::size_t j = 0; j < n; ++j) {
    const JointSpec& js = robot.joints[j];
    const double range = js.max_position - js.min_position;
    const auto k = static_cast<Eigen::Index>(j);
    l.scale[k] = std::min(range, kScaleCap);
    l.w0[k] = rng.uniform(js.min_position + kCentre * range, js.max_position - kCentre * range);
  }
  auto pick_delta = [&](std::size_t j) {
    const auto k = static_cast<Eigen::Index>(j);
    const double magnitude = rng.uniform(kMoveMin, kMoveMax) * l.scale[k];
    l.delta[k] = rng.bernoulli(0.5) ? magnitude : -magnitude;
  };
  for (std::size_t j : l.set_a) pick_delta(j);
  for (std::size_t j : l.set_b) pick_delta(j);
  return l;
}

// Waypoints W0..W3 from W0 and the moves: A out, B out, A back, B back.
std::vector<Eigen::VectorXd> waypoints(const GenericLayout& l, const Eigen::VectorXd& w0,
                                       const Eigen::VectorXd& delta) {
  auto at = [](std::size_t j) { return static_cast<Eigen::Index>(j); };
  std::vector<Eigen::VectorXd> w(4, w0);
  for (std::size_t j : l.set_a) w[1][at(j)] += delta[at(j)];
  w[2] = w[1];
  for (std::size_t j : l.set_b) w[2][at(j)] += delta[at(j)];
  w[3] = w[2];
  for (std::size_t j : l.set_a) w[3][at(j)] = w0[at(j)];
  return w;
}

std::vector<TaskObject> objects_at(const RobotModel& robot, const std::vector<Eigen::VectorXd>& w) {
  const Eigen::Vector3d drop(0.0, 0.0, -kObjectDrop);
  return {{"a", robot.forward_kinematics(w[0]).head<3>() + drop},
          {"b", robot.forward_kinematics(w[2]).head<3>() + drop}};
}

double clamp_joint(const RobotModel& robot, std::size_t j, double v) {
  return std::clamp(v, robot.joints[j].min_position, robot.joints[j].max_position);
}

}  // namespace

SimulatedDataset simulate_generic(const RobotModel& robot, const GenericOptions& options) {
  validate_robot(robot);
  detail::validate_options(options);
  const GenericLayout layout = make_layout(robot, options.seed);
  const std::size_t n = robot.dof();

  SimulatedDataset out;
  out.robot = robot;
  out.phase_names = kPhaseNames;
  out.object_names = {"a", "b"};
  {
    // Each phase belongs to the object nearer to where it nominally starts.
    const auto w = waypoints(layout, layout.w0, layout.delta);
    const auto objects = objects_at(robot, w);
    for (std::size_t k = 0; k < 4; ++k) {
      const Pose p = robot.forward_kinematics(w[k]);
      out.phase_objects.push_back(nearest_object(p, objects));
    }
  }

  for (std::size_t i = 0; i < options.demos; ++i) {
    Rng plan_rng(derive_seed(options.seed, i, 1));
    Rng timing_rng(derive_seed(options.seed, i, 2));
    Rng noise_rng(derive_seed(options.seed, i, 3));
    const double speed_factor = plan_rng.uniform(0.85, 1.15);
    Eigen::VectorXd w0 = layout.w0;
    Eigen::VectorXd delta = layout.delta;
    for (std::size_t j = 0; j < n; ++j) {
      const auto k = static_cast<Eigen::Index>(j);
      w0[k] = clamp_joint(robot, j, w0[k] + kDemoJitter * layout.scale[k] * plan_rng.normal());
      if (delta[k] != 0.0) delta[k] += kDemoJitter * layout.scale[k] * plan_rng.normal();
    }
    auto w = waypoints(layout, w0, delta);
    for (auto& wk : w) {
      for (std::size_t j = 0; j < n; ++j) {
        const auto k = static_cast<Eigen::Index>(j);
        wk[k] = clamp_joint(robot, j, wk[k]);
      }
    }

    detail::Plan plan;
    plan.rest = w0;
    for (std::size_t c = 0; c < options.cycles; ++c) {
      for (std::size_t k = 0; k < 4; ++k) {
        detail::PlannedPhase p;
        p.phase = static_cast<int>(k);
        p.cycle = c;
        p.object = out.phase_objects[k];
        const Eigen::VectorXd& to = w[(k + 1) % 4];
        for (std::size_t j : (k % 2 == 0 ? layout.set_a : layout.set_b)) {
          const auto jk = static_cast<Eigen::Index>(j);
          const double target = to[jk] + kCycleJitter * layout.scale[jk] * plan_rng.normal();
          p.moves.push_back({j, clamp_joint(robot, j, target), detail::Timing::kStart});
        }
        plan.phases.push_back(std::move(p));
      }
    }
    char name[32];
    std::snprintf(name, sizeof name, "demo_%03zu", i);
    out.demos.push_back(detail::render_demo(robot, plan, objects_at(robot, w), name, speed_factor,
                                            timing_rng, noise_rng,
                                            {options.position_noise, options.velocity_noise}));
  }
  return out;
}

}  // namespace coteach::sim
