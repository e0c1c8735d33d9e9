#pragma once
// BNIRL (Michini & How 2012, "Bayesian nonparametric inverse reinforcement learning"; the
// action-comparison likelihood of Michini, Cutler & How 2013, "Scalable reward learning from
// demonstration"): the paper's baseline subgoal learner beside DPMIRL (docs/algorithms.md, §2b).
// The same state-action pairs as DPMIRL (segment start states, per nearest object, in that
// object's radial frame); a Chinese-restaurant-process prior over their partition; each
// partition explained by one subgoal point drawn from the observed states; Gibbs sampling with a
// fixed seed. The output is DPMIRL's: Gaussian subgoals and an assignment per input.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/dpmirl.hpp"
#include "coteach/core/robot.hpp"

namespace coteach {

/// Which subgoal learner training runs (docs/algorithms.md, §2 and §2b).
enum class SubgoalMethod { kDpmirl, kBnirl };

struct BnirlParams {
  /// [1/m] confidence alpha of the action likelihood exp(-alpha ||a - a_CL||), distances in the
  /// scaled state space (x, y, z [m], pitch_weight * pitch). 1/alpha is the length over which an
  /// action's likelihood falls by e.
  double alpha = 60.0;
  /// eta_crp: concentration of the Chinese restaurant process (per object). A pair opens a new
  /// partition with prior weight eta_crp against n_j for an existing one of n_j pairs.
  double crp_concentration = 0.1;
  int iterations = 200;  ///< Gibbs sweeps in all (each: every assignment, then every subgoal)
  int burn_in = 100;     ///< sweeps discarded before the maximum a-posteriori sample is taken
  std::uint64_t seed = 1;  ///< std::mt19937_64 seed; same inputs and seed, same result
};

struct BnirlInput {
  Pose start_pose;  ///< segment start pose in the base frame: the state s_i
  /// Pose where the segment ended (the next segment's start; the segment's own start when it is
  /// the last of its demo): the action a_i is the motion from start_pose to end_pose.
  Pose end_pose;
  std::span<const TaskObject> objects;  ///< the configuration of that segment's demo
};

struct BnirlResult {
  /// As DpmirlResult: grouped by object (object order), then by each partition's first member
  /// (input order); Gaussians fitted from the members' start states.
  std::vector<Subgoal> subgoals;
  std::vector<int> assignment;  ///< per input, subgoal index
  /// Per subgoal, BNIRL's own subgoal point g (an observed start state, object frame, pitch
  /// unscaled) and the input whose start state it is.
  std::vector<ObjectState> points;
  std::vector<std::size_t> point_input;
  /// Per sweep (index 0 = sweep 1): log joint posterior log P(z, g, a) of the sample after the
  /// sweep, summed over objects, with every normaliser (CRP, uniform base, likelihood).
  std::vector<double> log_posterior;
  std::vector<std::size_t> partitions;  ///< per sweep, partitions over all objects
  int map_iteration = 0;  ///< sweep (1-based, after burn-in) whose sample is returned
  /// First sweep (1-based) whose log-posterior is at least the post-burn-in mean minus one
  /// post-burn-in standard deviation: where the chain reached its stationary band.
  int converged_iteration = 0;
};

/// Validates params (std::invalid_argument naming the parameter). `space` gives the state metric
/// (pitch_weight) and the covariance floor of DPMIRL, so that both learners see the same state
/// space and fit their Gaussians alike; its lambda and max_iterations are not used. Object
/// names must match across inputs (callers validate that). Depends only on its arguments.
BnirlResult bnirl(std::span<const BnirlInput> inputs, std::size_t object_count,
                  const BnirlParams& params, const DpmirlParams& space);

}  // namespace coteach
