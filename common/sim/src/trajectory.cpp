#include "trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace coteach::sim {

void label_phases(SimulatedDemo& demo) {
  const std::size_t samples = demo.phase.size();
  for (std::size_t k = 0; k < demo.phase_starts.size(); ++k) {
    const std::size_t end =
        k + 1 < demo.phase_starts.size() ? demo.phase_starts[k + 1].sample : samples;
    std::fill(demo.phase.begin() + static_cast<std::ptrdiff_t>(demo.phase_starts[k].sample),
              demo.phase.begin() + static_cast<std::ptrdiff_t>(end), demo.phase_starts[k].phase);
  }
}

PrimitiveCode true_primitive(const RobotModel& robot, const double* velocity) {
  if (robot.dof() > kMaxJoints) throw std::invalid_argument("robot has more than 32 joints");
  Motion motions[kMaxJoints];
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    const double threshold = kMotionThresholdFraction * robot.joints[j].max_velocity;
    motions[j] = velocity[j] > threshold    ? Motion::kPositive
                 : velocity[j] < -threshold ? Motion::kNegative
                                            : Motion::kStationary;
  }
  return make_primitive(motions, robot.dof());
}

namespace detail {
namespace {

constexpr double kRestDuration = 0.5;    // [s] stationary at the start and the end
constexpr double kAcceleration = 4.0;    // [rad/s^2] mean acceleration over a ramp
constexpr double kMinRamp = 0.10;        // [s]
constexpr double kMaxRamp = 0.15;        // [s]
constexpr double kCruiseMin = 0.45;      // x max_velocity
constexpr double kCruiseMax = 0.80;      // x max_velocity
constexpr double kMaxStartDelay = 0.25;  // [s] per joint within a phase
constexpr double kMaxOverlap = 0.15;     // [s] next phase starting before this one ends
constexpr double kPauseProbability = 0.3;
constexpr double kMaxPause = 0.3;    // [s]
constexpr double kEndEarly = 0.10;   // [s] a kEnd move ends up to this before its lead...
constexpr double kEndLate = 0.15;    // [s] ...or up to this after it
constexpr double kAfterLead = 0.08;  // [s] a kAfter move starts at least this after its lead

}  // namespace

void JointMove::evaluate(double t, double& position, double& velocity) const {
  const double tau = t - start;
  if (tau <= 0.0 || duration <= 0.0) {
    position = from;
    velocity = 0.0;
    return;
  }
  if (tau >= duration) {
    position = to;
    velocity = 0.0;
    return;
  }
  const double v = std::abs(speed);
  const double dir = speed < 0.0 ? -1.0 : 1.0;
  const double distance = std::abs(to - from);
  constexpr double kPi = std::numbers::pi;
  double s = 0.0;
  double vel = 0.0;
  if (tau < ramp) {
    s = 0.5 * v * (tau - ramp / kPi * std::sin(kPi * tau / ramp));
    vel = 0.5 * v * (1.0 - std::cos(kPi * tau / ramp));
  } else if (tau > duration - ramp) {
    const double u = duration - tau;  // the deceleration ramp mirrors the acceleration ramp
    s = distance - 0.5 * v * (u - ramp / kPi * std::sin(kPi * u / ramp));
    vel = 0.5 * v * (1.0 - std::cos(kPi * u / ramp));
  } else {
    s = 0.5 * v * ramp + v * (tau - ramp);
    vel = v;
  }
  position = from + dir * s;
  velocity = dir * vel;
}

JointMove make_move(double start, double from, double to, double cruise) {
  JointMove m;
  m.start = start;
  m.from = from;
  m.to = to;
  const double distance = std::abs(to - from);
  if (distance == 0.0 || !(cruise > 0.0)) return m;
  // Ramps last cruise / kAcceleration, kept within [kMinRamp, kMaxRamp] so that even slow
  // joints take a few samples to speed up, as hydraulics do.
  double v = cruise;
  double ramp = std::clamp(v / kAcceleration, kMinRamp, kMaxRamp);
  // Each ramp covers v * ramp / 2, so both fit only when v * ramp <= distance; otherwise the
  // move never reaches cruise speed and peaks lower (never higher than the cruise speed).
  if (v * ramp > distance) {
    ramp = std::clamp(std::sqrt(distance / kAcceleration), kMinRamp, kMaxRamp);
    v = distance / ramp;
  }
  m.ramp = ramp;
  m.duration = distance / v + ramp;
  m.speed = to >= from ? v : -v;
  return m;
}

void validate_options(const SimOptions& options) {
  if (options.cycles == 0) throw std::invalid_argument("cycles must be at least 1");
  if (!(options.position_noise >= 0.0) || !std::isfinite(options.position_noise)) {
    throw std::invalid_argument("position_noise must be a finite value >= 0");
  }
  if (!(options.velocity_noise >= 0.0) || !std::isfinite(options.velocity_noise)) {
    throw std::invalid_argument("velocity_noise must be a finite value >= 0");
  }
}

namespace {

// One list of non-overlapping moves per joint, and where each phase starts and ends.
struct Schedule {
  std::vector<std::vector<JointMove>> moves;  // per joint, in time order
  std::vector<double> boundary;               // [s] the sample time each phase owns from
  std::vector<Eigen::VectorXd> q_start;       // [rad] configuration at each phase's start
  std::vector<Eigen::VectorXd> q_end;         // [rad] ... and at its end
  double motion_end = 0.0;                    // [s] end of the last move
};

Schedule schedule_moves(const RobotModel& robot, const Plan& plan, double speed_factor,
                        Rng& timing_rng) {
  const std::size_t n = robot.dof();
  Schedule sc;
  auto& moves = sc.moves;
  auto& boundary = sc.boundary;
  auto& q_start = sc.q_start;
  auto& q_end = sc.q_end;
  moves.resize(n);
  boundary.assign(plan.phases.size(), 0.0);
  q_start.resize(plan.phases.size());
  q_end.resize(plan.phases.size());
  std::vector<double> free_at(n, 0.0);
  Eigen::VectorXd q = plan.rest;
  double prev_end = kRestDuration;
  double& motion_end = sc.motion_end;
  motion_end = kRestDuration;
  for (std::size_t k = 0; k < plan.phases.size(); ++k) {
    const PlannedPhase& phase = plan.phases[k];
    double tau = kRestDuration;
    if (k > 0) {
      tau = timing_rng.bernoulli(kPauseProbability)
                ? prev_end + timing_rng.uniform(0.0, kMaxPause) / speed_factor
                : prev_end - timing_rng.uniform(0.0, kMaxOverlap) / speed_factor;
    }
    q_start[k] = q;
    double first_start = std::numeric_limits<double>::infinity();
    double phase_end = tau;
    bool have_lead = false;
    double lead_start = tau;
    double lead_end = tau;
    for (const JointTarget& target : phase.moves) {
      const std::size_t j = target.joint;
      const JointSpec& js = robot.joints.at(j);
      // Draw every random number even for skipped moves so the stream stays aligned.
      const double cruise =
          timing_rng.uniform(kCruiseMin, kCruiseMax) * js.max_velocity * speed_factor;
      const double delay = timing_rng.uniform(0.0, kMaxStartDelay) / speed_factor;
      const double end_shift = timing_rng.uniform(-kEndEarly, kEndLate) / speed_factor;
      if (std::abs(target.target - q[static_cast<Eigen::Index>(j)]) < 1e-12) continue;
      JointMove m = make_move(0.0, q[static_cast<Eigen::Index>(j)], target.target, cruise);
      if (target.timing == Timing::kEnd && have_lead) {
        m.start = std::max({lead_end + end_shift - m.duration, lead_start, free_at[j]});
      } else if (target.timing == Timing::kAfter && have_lead) {
        m.start = std::max(lead_start + kAfterLead / speed_factor + delay, free_at[j]);
      } else {
        m.start = std::max(tau + delay, free_at[j]);
        if (!have_lead) {
          have_lead = true;
          lead_start = m.start;
          lead_end = m.end();
        }
      }
      free_at[j] = m.end();
      first_start = std::min(first_start, m.start);
      phase_end = std::max(phase_end, m.end());
      q[static_cast<Eigen::Index>(j)] = target.target;
      moves[j].push_back(m);
    }
    if (!std::isfinite(first_start)) first_start = tau;
    q_end[k] = q;
    // Pauses belong to the following phase; during an overlap the new phase owns the samples.
    boundary[k] = k == 0 ? 0.0 : std::min(prev_end, first_start);
    prev_end = phase_end;
    motion_end = std::max(motion_end, phase_end);
  }
  return sc;
}

// The noise-free joint trajectory at every sample time.
void sample_truth(SimulatedDemo& out, const Plan& plan, const Schedule& sc) {
  const Demonstration& demo = out.demo;
  const std::size_t samples = demo.time.size();
  const std::size_t n = sc.moves.size();
  const auto& moves = sc.moves;
  for (std::size_t j = 0; j < n; ++j) {
    const auto& mj = moves[j];
    double hold = plan.rest[static_cast<Eigen::Index>(j)];
    std::size_t m = 0;
    for (std::size_t i = 0; i < samples; ++i) {
      const double t = demo.time[i];
      while (m < mj.size() && t >= mj[m].end()) hold = mj[m++].to;
      double p = hold;
      double v = 0.0;
      if (m < mj.size() && t > mj[m].start) mj[m].evaluate(t, p, v);
      out.true_position(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = p;
      out.true_velocity(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = v;
    }
  }
}

// What the sensors read: the truth plus noise (row-major draw order: sample, joint, position
// then velocity), and the poses from forward kinematics.
void record_with_noise(SimulatedDemo& out, const RobotModel& robot, Rng& noise_rng,
                       const RenderOptions& options) {
  Demonstration& demo = out.demo;
  const auto t_rows = out.true_position.rows();
  const auto n_cols = out.true_position.cols();
  demo.position.resize(t_rows, n_cols);
  demo.velocity.resize(t_rows, n_cols);
  for (Eigen::Index i = 0; i < t_rows; ++i) {
    for (Eigen::Index j = 0; j < n_cols; ++j) {
      demo.position(i, j) = out.true_position(i, j) + options.position_noise * noise_rng.normal();
      demo.velocity(i, j) = out.true_velocity(i, j) + options.velocity_noise * noise_rng.normal();
    }
  }
  demo.pose = poses_from_positions(robot, demo.position);
  out.true_pose = poses_from_positions(robot, out.true_position);
}

// Ground truth: the true primitive of every sample, and where every phase starts.
void ground_truth(SimulatedDemo& out, const RobotModel& robot, const Plan& plan,
                  const Schedule& sc, double rate) {
  const std::size_t samples = out.demo.time.size();
  const auto t_rows = static_cast<Eigen::Index>(samples);
  const auto n_cols = static_cast<Eigen::Index>(robot.dof());
  const auto& boundary = sc.boundary;
  const auto& q_start = sc.q_start;
  const auto& q_end = sc.q_end;
  out.true_primitive.resize(samples);
  Eigen::VectorXd v(n_cols);
  for (Eigen::Index i = 0; i < t_rows; ++i) {
    v = out.true_velocity.row(i).transpose();
    out.true_primitive[static_cast<std::size_t>(i)] = true_primitive(robot, v.data());
  }
  out.phase.assign(samples, plan.phases.empty() ? 0 : plan.phases.front().phase);
  out.phase_starts.reserve(plan.phases.size());
  std::size_t previous_sample = 0;
  for (std::size_t k = 0; k < plan.phases.size(); ++k) {
    const PlannedPhase& phase = plan.phases[k];
    std::size_t sample = 0;
    if (k > 0) {
      sample = static_cast<std::size_t>(std::ceil(boundary[k] * rate - 1e-9));
      // Every phase owns at least one sample, even in a degenerate plan with tiny moves.
      sample = std::min(std::max(sample, previous_sample + 1), samples - 1);
    }
    previous_sample = sample;
    PhaseStart ps;
    ps.phase = phase.phase;
    ps.cycle = phase.cycle;
    ps.sample = sample;
    ps.object = phase.object;
    const Eigen::Vector3d& object = out.demo.objects.at(phase.object).position;
    ps.start_waypoint = to_object_frame(robot.forward_kinematics(q_start[k]), object);
    ps.end_waypoint = to_object_frame(robot.forward_kinematics(q_end[k]), object);
    out.phase_starts.push_back(ps);
  }
}

}  // namespace

SimulatedDemo render_demo(const RobotModel& robot, const Plan& plan,
                          std::vector<TaskObject> objects, std::string name, double speed_factor,
                          Rng& timing_rng, Rng& noise_rng, const RenderOptions& options) {
  const std::size_t n = robot.dof();
  const double rate = robot.sample_rate;
  if (!(rate > 0.0)) throw std::invalid_argument("robot sample_rate must be > 0");
  if (static_cast<std::size_t>(plan.rest.size()) != n) {
    throw std::logic_error("render_demo: rest configuration does not match the robot");
  }

  const Schedule sc = schedule_moves(robot, plan, speed_factor, timing_rng);
  const double motion_end = sc.motion_end;
  const auto samples =
      static_cast<std::size_t>(std::ceil((motion_end + kRestDuration) * rate - 1e-9)) + 1;
  const auto t_rows = static_cast<Eigen::Index>(samples);
  const auto n_cols = static_cast<Eigen::Index>(n);
  SimulatedDemo out;
  out.speed_factor = speed_factor;
  Demonstration& demo = out.demo;
  demo.name = std::move(name);
  demo.objects = std::move(objects);
  demo.time.resize(samples);
  for (std::size_t i = 0; i < samples; ++i) demo.time[i] = static_cast<double>(i) / rate;
  out.true_position.resize(t_rows, n_cols);
  out.true_velocity.resize(t_rows, n_cols);
  sample_truth(out, plan, sc);
  record_with_noise(out, robot, noise_rng, options);
  ground_truth(out, robot, plan, sc, rate);
  label_phases(out);
  return out;
}

}  // namespace detail
}  // namespace coteach::sim
