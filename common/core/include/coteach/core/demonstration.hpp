#pragma once
// A recorded demonstration and the task configuration it was recorded in.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "coteach/core/robot.hpp"

namespace coteach {

/// A task object (e.g. pile, truck): centre position [m] in the robot base frame.
struct TaskObject {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

struct Demonstration {
  std::string name;               ///< identifier, e.g. the CSV file stem
  std::vector<double> time;       ///< [s], strictly increasing
  Eigen::MatrixXd position;       ///< T x n joint positions [rad]
  Eigen::MatrixXd velocity;       ///< T x n joint velocities [rad/s]
  Eigen::MatrixXd pose;           ///< T x 4 end-effector pose: x, y, z [m], pitch [rad]
  std::vector<TaskObject> objects;  ///< task configuration during this demonstration

  std::size_t size() const { return time.size(); }
};

/// Joint velocities by central differences (one-sided at both ends) for non-uniform time [s].
/// position: T x n [rad]; returns T x n [rad/s]. Requires T >= 2 and strictly increasing time.
Eigen::MatrixXd central_differences(const std::vector<double>& time, const Eigen::MatrixXd& position);

/// Fills pose (T x 4) from position by forward kinematics.
Eigen::MatrixXd poses_from_positions(const RobotModel& robot, const Eigen::MatrixXd& position);

}  // namespace coteach
