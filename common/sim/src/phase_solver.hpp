#pragma once
// Constrained IK for one phase: only the phase's joints may move, so a waypoint is in general
// reached only approximately. Internal to coteach_sim.
#include <Eigen/Core>
#include <vector>

#include "coteach/core/dpmirl.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::sim::detail {

/// Moves the given joints of q (others fixed) to minimise the weighted difference between the
/// tool state in the object's radial frame and `target` (weights: radial, lateral, z, pitch
/// [m/rad]); damped Gauss-Newton from q, kept within joint limits. Returns the remaining
/// unweighted difference (state - target, pitch wrapped to (-pi, pi]).
ObjectState solve_phase_joints(const RobotModel& robot, Eigen::VectorXd& q,
                               const std::vector<std::size_t>& joints, const ObjectState& target,
                               const Eigen::Vector3d& object, const Eigen::Vector4d& weights);

}  // namespace coteach::sim::detail
