#include "coteach/sim/numeric_ik.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace coteach::sim {
namespace {

// Pose error target - pose with the pitch difference wrapped, so that a target near +-pi is
// approached the short way round.
Eigen::Vector4d pose_error(const Pose& target, const Pose& pose) {
  Eigen::Vector4d e = target - pose;
  e[3] = std::remainder(e[3], 2.0 * std::numbers::pi);
  return e;
}

void clamp_to_limits(const RobotModel& robot, Eigen::VectorXd& q) {
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    q[i] = std::clamp(q[i], robot.joints[j].min_position, robot.joints[j].max_position);
  }
}

}  // namespace

std::optional<Eigen::VectorXd> pose_ik(const RobotModel& robot, const Pose& target,
                                       const Eigen::VectorXd& seed, const PoseIkOptions& options) {
  const auto n = static_cast<Eigen::Index>(robot.dof());
  if (seed.size() != n) throw std::invalid_argument("pose_ik: seed has the wrong joint count");
  if (!target.allFinite()) return std::nullopt;
  const Eigen::Vector4d weight(1.0, 1.0, 1.0, options.pitch_weight);
  Eigen::VectorXd q = seed;
  clamp_to_limits(robot, q);
  Eigen::Matrix<double, 4, Eigen::Dynamic> jacobian(4, n);
  constexpr double kStep = 1e-6;  // [rad] central differences: error ~ kStep^2, rounding ~ 1e-10
  for (int it = 0; it < options.max_iterations; ++it) {
    const Pose pose = robot.forward_kinematics(q);
    const Eigen::Vector4d e = pose_error(target, pose);
    if (e.head<3>().cwiseAbs().maxCoeff() <= options.position_tolerance &&
        std::abs(e[3]) <= options.pitch_tolerance) {
      return q;
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += kStep;
      qm[j] -= kStep;
      Eigen::Vector4d d = robot.forward_kinematics(qp) - robot.forward_kinematics(qm);
      d[3] = std::remainder(d[3], 2.0 * std::numbers::pi);
      jacobian.col(j) = weight.cwiseProduct(d) / (2.0 * kStep);
    }
    const Eigen::Vector4d r = weight.cwiseProduct(e);
    // dq = J^T (J J^T + lambda^2 I)^-1 r: well defined near singular (stretched-out) poses.
    const Eigen::Matrix4d jjt = jacobian * jacobian.transpose() +
                                options.damping * options.damping * Eigen::Matrix4d::Identity();
    Eigen::VectorXd dq = jacobian.transpose() * jjt.ldlt().solve(r);
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options.max_step) dq *= options.max_step / largest;
    if (!dq.allFinite()) return std::nullopt;
    q += dq;
    clamp_to_limits(robot, q);
  }
  return std::nullopt;
}

}  // namespace coteach::sim
