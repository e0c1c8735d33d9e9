#pragma once
// One joint of a robot built in code (the reference excavator, the backhoe).
#include <Eigen/Core>
#include <utility>

#include "coteach/core/robot.hpp"

namespace coteach::sim::detail {

/// Limits lo, hi [rad], max velocity vmax [rad/s], operator words for each direction.
inline JointSpec make_joint(const char* name, Eigen::Vector3d axis, Eigen::Vector3d origin,
                            double lo, double hi, double vmax, const char* positive,
                            const char* negative) {
  JointSpec j;
  j.name = name;
  j.axis = std::move(axis);
  j.origin = std::move(origin);
  j.min_position = lo;
  j.max_position = hi;
  j.max_velocity = vmax;
  j.positive_action = positive;
  j.negative_action = negative;
  return j;
}

}  // namespace coteach::sim::detail
