#pragma once
// Numeric inverse kinematics for any robot whose pose is (x, y, z, pitch): damped least squares
// on a finite-difference Jacobian of RobotModel::forward_kinematics. Used where the analytic
// excavator_ik does not apply (other sign conventions, other joint layouts).
#include <Eigen/Core>
#include <optional>

#include "coteach/core/robot.hpp"

namespace coteach::sim {

struct PoseIkOptions {
  double pitch_weight = 0.1;       ///< [m/rad] weight of the pitch error against position errors
  double position_tolerance = 1e-6;  ///< [m] largest position error of a solution
  double pitch_tolerance = 1e-5;     ///< [rad] largest pitch error of a solution
  double damping = 1e-3;           ///< [m] damping of the least-squares step
  double max_step = 0.3;           ///< [rad] largest change of one joint per iteration
  int max_iterations = 200;
};

/// Joint positions [rad] near seed (dof() entries) that put the tool at target (x, y, z [m],
/// pitch [rad]), within the joint limits. The solution is the one the iteration converges to
/// from seed, so the seed picks the branch (e.g. arm folded under the boom). Returns nullopt when
/// it does not converge (target out of reach or only reachable beyond a joint limit).
std::optional<Eigen::VectorXd> pose_ik(const RobotModel& robot, const Pose& target,
                                       const Eigen::VectorXd& seed,
                                       const PoseIkOptions& options = {});

}  // namespace coteach::sim
