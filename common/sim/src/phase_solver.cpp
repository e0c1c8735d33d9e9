#include "phase_solver.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace coteach::sim::detail {
namespace {

ObjectState miss(const RobotModel& robot, const Eigen::VectorXd& q, const ObjectState& target,
                 const Eigen::Vector3d& object) {
  ObjectState d = to_object_frame(robot.forward_kinematics(q), object) - target;
  d[3] = std::remainder(d[3], 2.0 * std::numbers::pi);
  return d;
}

}  // namespace

ObjectState solve_phase_joints(const RobotModel& robot, Eigen::VectorXd& q,
                               const std::vector<std::size_t>& joints, const ObjectState& target,
                               const Eigen::Vector3d& object, const Eigen::Vector4d& weights) {
  const auto m = static_cast<Eigen::Index>(joints.size());
  auto clamp = [&](Eigen::VectorXd& x) {
    for (std::size_t j : joints) {
      const auto k = static_cast<Eigen::Index>(j);
      x[k] = std::clamp(x[k], robot.joints[j].min_position, robot.joints[j].max_position);
    }
  };
  clamp(q);
  Eigen::Vector4d r = miss(robot, q, target, object).cwiseProduct(weights);
  double cost = r.squaredNorm();
  double damping = 1e-6;
  constexpr double kStep = 1e-7;    // [rad] central-difference step
  constexpr double kMaxStep = 0.3;  // [rad] trust region per iteration
  Eigen::MatrixXd jac(4, m);
  for (int it = 0; it < 100 && damping < 1e6; ++it) {
    for (Eigen::Index c = 0; c < m; ++c) {
      const auto k = static_cast<Eigen::Index>(joints[static_cast<std::size_t>(c)]);
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      jac.col(c) = (miss(robot, qp, target, object) - miss(robot, qm, target, object))
                       .cwiseProduct(weights) /
                   (2.0 * kStep);
    }
    const Eigen::MatrixXd a = jac.transpose() * jac + damping * Eigen::MatrixXd::Identity(m, m);
    Eigen::VectorXd step = -a.ldlt().solve(jac.transpose() * r);
    if (step.norm() > kMaxStep) step *= kMaxStep / step.norm();
    Eigen::VectorXd trial = q;
    for (Eigen::Index c = 0; c < m; ++c) {
      trial[static_cast<Eigen::Index>(joints[static_cast<std::size_t>(c)])] += step[c];
    }
    clamp(trial);
    const Eigen::Vector4d rt = miss(robot, trial, target, object).cwiseProduct(weights);
    const double trial_cost = rt.squaredNorm();
    if (trial_cost < cost) {
      const double gain = cost - trial_cost;
      q = trial;
      r = rt;
      cost = trial_cost;
      damping = std::max(damping * 0.3, 1e-12);
      if (gain < 1e-24 || step.norm() < 1e-13) break;
    } else {
      damping *= 10.0;
    }
  }
  return miss(robot, q, target, object);
}

}  // namespace coteach::sim::detail
