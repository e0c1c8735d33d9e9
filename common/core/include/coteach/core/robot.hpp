#pragma once
// Robot description: joints, kinematics for the end-effector pose, joystick mapping.
// Pure data + forward kinematics; loading from YAML lives in coteach/io/robot_yaml.hpp.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace coteach {

/// End-effector pose: x, y, z [m] in the robot base frame, pitch [rad] (bucket angle).
using Pose = Eigen::Vector4d;
inline constexpr int kPoseDim = 4;

/// Most joints a robot description may have (primitive codes pack 2 bits per joint).
inline constexpr std::size_t kMaxJoints = 32;

struct JointSpec {
  std::string name;
  double min_position = 0.0;  ///< [rad]
  double max_position = 0.0;  ///< [rad]
  double max_velocity = 0.0;  ///< [rad/s], > 0
  /// Rotation axis (unit) in the parent frame; positive rotation follows the right-hand rule.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  /// [m] joint origin in the parent frame (parent of joint 0 is the base frame).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::string positive_action;  ///< operator words for positive velocity, e.g. "boom up"
  std::string negative_action;  ///< operator words for negative velocity, e.g. "boom down"
};

/// One joystick axis: deflection in [-1, 1] drives one joint.
/// joint velocity [rad/s] = sign * deflection * joint.max_velocity.
struct StickAxis {
  std::string stick;       ///< physical stick, e.g. "left", "right"
  std::string axis;        ///< "x" (+ = right) or "y" (+ = forward/push)
  std::size_t joint = 0;   ///< index into RobotModel::joints
  double sign = 1.0;       ///< +1 or -1
};

struct ControlPattern {
  std::string name;  ///< e.g. "iso", "sae"
  std::vector<StickAxis> axes;

  /// The one rule from sticks to joints. Joint velocities [rad/s], one per joint, that stick
  /// deflections command (one per axis, in axes' order; missing ones count as 0): each axis adds
  /// sign * clamp(deflection, -1, 1) * max_velocity of its joint. A deflection that is not
  /// finite, or an axis whose joint is not in `joints`, adds nothing.
  Eigen::VectorXd joint_velocities(const std::vector<JointSpec>& joints,
                                   std::span<const double> deflections) const;
  /// And back: the deflection of each axis that commands joint velocities v [rad/s],
  /// clamp(sign * v[joint] / max_velocity, -1, 1); 0 for an axis whose joint is out of range.
  std::vector<double> deflections(const std::vector<JointSpec>& joints,
                                  const Eigen::VectorXd& velocity) const;
};

struct RobotModel {
  std::string name;
  double sample_rate = 25.0;  ///< [Hz] nominal sample rate of recordings and the live stream
  std::vector<JointSpec> joints;
  Eigen::Vector3d tool = Eigen::Vector3d::Zero();  ///< [m] end-effector point in last joint frame
  std::vector<ControlPattern> control_patterns;

  std::size_t dof() const { return joints.size(); }
  std::optional<std::size_t> joint_index(std::string_view joint_name) const;
  const ControlPattern* find_pattern(std::string_view pattern_name) const;

  /// End-effector pose for joint positions q [rad] (dof() entries).
  /// Position: tool point in the base frame. Pitch: rotation of the tool frame about its own
  /// y axis once the heading (yaw) is removed; for chains whose pitch joints share one horizontal
  /// axis (excavators, loaders) it is the signed sum of those joint angles, unwrapped to (-pi, pi].
  Pose forward_kinematics(const double* q) const;
  Pose forward_kinematics(const Eigen::VectorXd& q) const { return forward_kinematics(q.data()); }
};

}  // namespace coteach
