#pragma once
// Shared by both experts: turns a phase plan (joint targets per phase) into a timed, sampled,
// noisy demonstration with ground truth. Internal to coteach_sim.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/sim/random.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::sim::detail {

/// How a joint move is placed in time within its phase.
enum class Timing {
  kStart,  ///< starts after a random delay U(0, 0.25) s from the phase start
  kEnd,    ///< ends around the end of the phase's first kStart move (overlap at the phase end)
  kAfter,  ///< starts shortly after the phase's first kStart move, so that one always leads
};

struct JointTarget {
  std::size_t joint = 0;
  double target = 0.0;  ///< [rad]
  Timing timing = Timing::kStart;
};

struct PlannedPhase {
  int phase = 0;
  std::size_t cycle = 0;
  std::size_t object = 0;
  std::vector<JointTarget> moves;  ///< the first move is the lead and must be kStart
};

struct Plan {
  Eigen::VectorXd rest;  ///< configuration at the start [rad]
  std::vector<PlannedPhase> phases;
};

/// One joint's smooth point-to-point motion; velocity is continuous and so is acceleration.
struct JointMove {
  double start = 0.0;     ///< [s]
  double duration = 0.0;  ///< [s]
  double ramp = 0.0;      ///< [s] length of each raised-cosine ramp
  double speed = 0.0;     ///< [rad/s] signed cruise velocity
  double from = 0.0;      ///< [rad]
  double to = 0.0;        ///< [rad]

  double end() const { return start + duration; }
  /// Position [rad] and velocity [rad/s] at time t (holds from/to outside the move).
  void evaluate(double t, double& position, double& velocity) const;
};

/// Move from `from` to `to` starting at `start` with cruise speed magnitude `cruise` [rad/s]
/// (> 0); short moves lower the peak speed so both ramps fit.
JointMove make_move(double start, double from, double to, double cruise);

struct RenderOptions {
  double position_noise = 0.0;  ///< [rad]
  double velocity_noise = 0.0;  ///< [rad/s]
};

/// Schedules the plan with the human timing model (drawing from timing_rng), samples it at the
/// robot's rate, adds noise (from noise_rng) and fills all ground truth. objects: the demo's task
/// configuration, indexed by PlannedPhase::object.
SimulatedDemo render_demo(const RobotModel& robot, const Plan& plan,
                          std::vector<TaskObject> objects, std::string name, double speed_factor,
                          Rng& timing_rng, Rng& noise_rng, const RenderOptions& options);

/// Throws std::invalid_argument naming the problem if the options cannot be simulated.
void validate_options(const SimOptions& options);

}  // namespace coteach::sim::detail
