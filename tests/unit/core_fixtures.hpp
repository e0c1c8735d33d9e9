#pragma once
// Small hand-made robots and demonstrations for the core unit tests.
#include <cmath>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::test {

/// A planar n-joint robot: joint 0 about z, the rest about -y, links of 0.2 m along x.
inline RobotModel planar_robot(std::size_t dof) {
  RobotModel r;
  r.name = "planar-" + std::to_string(dof);
  r.sample_rate = 25.0;
  for (std::size_t j = 0; j < dof; ++j) {
    JointSpec js;
    js.name = "j" + std::to_string(j);
    js.min_position = -3.0;
    js.max_position = 3.0;
    js.max_velocity = 1.0;
    js.axis = j == 0 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(0, -1, 0);
    js.origin = j == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.2, 0, 0);
    js.positive_action = js.name + " +";
    js.negative_action = js.name + " -";
    r.joints.push_back(js);
  }
  r.tool = Eigen::Vector3d(0.1, 0, 0);
  ControlPattern p;
  p.name = "iso";
  const char* axes[] = {"x", "y"};
  for (std::size_t j = 0; j < dof; ++j) {
    p.axes.push_back({j < 2 ? "left" : "right", axes[j % 2], j, 1.0});
  }
  r.control_patterns.push_back(p);
  return r;
}

/// Builds a demonstration from per-sample velocities (T x n) at 25 Hz: positions integrate the
/// velocities, poses by forward kinematics.
inline Demonstration demo_from_velocity(const RobotModel& robot, const Eigen::MatrixXd& velocity,
                                        std::vector<TaskObject> objects = {}) {
  Demonstration d;
  d.name = "hand";
  const auto t = velocity.rows();
  d.velocity = velocity;
  d.position = Eigen::MatrixXd::Zero(t, velocity.cols());
  for (Eigen::Index i = 0; i < t; ++i) {
    d.time.push_back(static_cast<double>(i) / robot.sample_rate);
    if (i > 0) d.position.row(i) = d.position.row(i - 1) + velocity.row(i) / robot.sample_rate;
  }
  d.pose = poses_from_positions(robot, d.position);
  d.objects = std::move(objects);
  return d;
}

// A 2-joint robot sweeping joint 0 back and forth between two objects; at each object it moves
// joint 1 up then down. The primitive "21" follows "12" at object a but "32" at object b.
// pause_at_b: samples of "22" (holding still) after each swing to b.
inline Demonstration sweep_demo(const RobotModel& robot, int cycles, int pause_at_b = 0) {
  std::vector<Eigen::RowVector2d> v;
  auto hold = [&](double a, double b, int n) {
    for (int i = 0; i < n; ++i) v.emplace_back(a, b);
  };
  for (int c = 0; c < cycles; ++c) {
    hold(0.5, 0.0, 40);   // 12: swing + towards b
    hold(0.0, 0.0, pause_at_b);  // 22: an optional hold at b
    hold(0.0, 0.4, 15);   // 21: joint 1 up
    hold(0.0, -0.4, 15);  // 23: joint 1 down
    hold(-0.5, 0.0, 40);  // 32: swing back towards a
    hold(0.0, 0.4, 15);   // 21
    hold(0.0, -0.4, 15);  // 23
  }
  Eigen::MatrixXd m(static_cast<Eigen::Index>(v.size()), 2);
  for (std::size_t i = 0; i < v.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = v[i];
  Demonstration d = demo_from_velocity(robot, m);
  const Pose a = d.pose.row(0).transpose();
  const Pose b = d.pose.row(40).transpose();
  d.objects = {{"a", a.head<3>()}, {"b", b.head<3>()}};
  return d;
}

}  // namespace coteach::test
