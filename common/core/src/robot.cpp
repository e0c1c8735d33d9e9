#include <algorithm>
#include <cmath>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach {

std::optional<std::size_t> RobotModel::joint_index(std::string_view joint_name) const {
  for (std::size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].name == joint_name) return j;
  }
  return std::nullopt;
}

Eigen::VectorXd ControlPattern::joint_velocities(const std::vector<JointSpec>& joints,
                                                 std::span<const double> deflections) const {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints.size()));
  for (std::size_t a = 0; a < axes.size() && a < deflections.size(); ++a) {
    const StickAxis& ax = axes[a];
    if (ax.joint >= joints.size() || !std::isfinite(deflections[a])) continue;
    v[static_cast<Eigen::Index>(ax.joint)] +=
        ax.sign * std::clamp(deflections[a], -1.0, 1.0) * joints[ax.joint].max_velocity;
  }
  return v;
}

std::vector<double> ControlPattern::deflections(const std::vector<JointSpec>& joints,
                                                const Eigen::VectorXd& velocity) const {
  std::vector<double> d;
  d.reserve(axes.size());
  for (const StickAxis& ax : axes) {
    if (ax.joint >= joints.size() || ax.joint >= static_cast<std::size_t>(velocity.size())) {
      d.push_back(0.0);
      continue;
    }
    const double v = velocity[static_cast<Eigen::Index>(ax.joint)];
    d.push_back(std::clamp(ax.sign * v / joints[ax.joint].max_velocity, -1.0, 1.0));
  }
  return d;
}

const ControlPattern* RobotModel::find_pattern(std::string_view pattern_name) const {
  for (const auto& p : control_patterns) {
    if (p.name == pattern_name) return &p;
  }
  return nullptr;
}

Pose RobotModel::forward_kinematics(const double* q) const {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    p += r * joints[j].origin;
    r = r * Eigen::AngleAxisd(q[j], joints[j].axis).toRotationMatrix();
  }
  p += r * tool;
  const Eigen::Vector3d x_tool = r.col(0);
  const Eigen::Vector3d y_tool = r.col(1);
  // Heading: horizontal direction perpendicular to the tool's y axis; when that axis is vertical
  // fall back to the horizontal projection of the tool's x axis.
  Eigen::Vector3d heading = y_tool.cross(Eigen::Vector3d::UnitZ());
  if (heading.norm() < 1e-9) heading = Eigen::Vector3d(x_tool.x(), x_tool.y(), 0.0);
  if (heading.norm() < 1e-9) heading = Eigen::Vector3d::UnitX();
  heading.normalize();
  const double pitch = std::atan2(x_tool.z(), x_tool.dot(heading));
  return Pose(p.x(), p.y(), p.z(), pitch);
}

Eigen::MatrixXd central_differences(const std::vector<double>& time,
                                    const Eigen::MatrixXd& position) {
  const Eigen::Index t = position.rows();
  Eigen::MatrixXd v(t, position.cols());
  if (t < 2) {
    v.setZero();
    return v;
  }
  for (Eigen::Index i = 0; i < t; ++i) {
    const Eigen::Index a = i == 0 ? 0 : i - 1;
    const Eigen::Index b = i == t - 1 ? t - 1 : i + 1;
    v.row(i) = (position.row(b) - position.row(a)) / (time[b] - time[a]);
  }
  return v;
}

Eigen::MatrixXd poses_from_positions(const RobotModel& robot, const Eigen::MatrixXd& position) {
  Eigen::MatrixXd pose(position.rows(), kPoseDim);
  Eigen::VectorXd q(position.cols());
  for (Eigen::Index i = 0; i < position.rows(); ++i) {
    q = position.row(i).transpose();
    pose.row(i) = robot.forward_kinematics(q).transpose();
  }
  return pose;
}

}  // namespace coteach
