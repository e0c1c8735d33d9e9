#pragma once
// DPMIRL (paper Algorithm 1): segment start states assigned to the nearest task object, expressed
// in that object's frame, clustered per object with DP-means; each cluster is a Gaussian subgoal.
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach {

/// State in an object frame: (x, y, z) [m] relative to the object centre in the object's radial
/// frame (x horizontal from the robot base towards the object, z up, y = z cross x), plus pitch
/// [rad]. The radial frame keeps subgoals valid when an object is placed at another bearing.
using ObjectState = Eigen::Vector4d;

ObjectState to_object_frame(const Pose& pose, const Eigen::Vector3d& object_position);

/// Index of the object nearest to the pose's position (Euclidean, x y z) [m].
std::size_t nearest_object(const Pose& pose, std::span<const TaskObject> objects);

struct DpmirlParams {
  double lambda = 0.01;        ///< DP-means penalty: squared distance (0.1 m radius) in the scaled state space
  double pitch_weight = 0.1;   ///< [m/rad] pitch scale in the clustering metric
  /// Added to the diagonal of every subgoal covariance: x, y, z [m^2], pitch [rad^2].
  Eigen::Vector4d covariance_floor = Eigen::Vector4d(1e-4, 1e-4, 1e-4, 3e-3);
  int max_iterations = 100;
};

struct Subgoal {
  std::size_t object = 0;            ///< index into the policy's object list
  ObjectState mean = ObjectState::Zero();
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Identity();  ///< regularised
  std::size_t members = 0;           ///< segment start states in the cluster
};

struct DpmirlInput {
  Pose start_pose;                   ///< segment start pose in the base frame
  std::span<const TaskObject> objects;  ///< the configuration of that segment's demo
};

struct DpmirlResult {
  std::vector<Subgoal> subgoals;     ///< grouped by object (object order), then creation order
  std::vector<int> assignment;       ///< per input, subgoal index
};

/// Object names must match across inputs (same order); callers validate that.
DpmirlResult dpmirl(std::span<const DpmirlInput> inputs, std::size_t object_count,
                    const DpmirlParams& params);

/// Log-likelihood of a base-frame pose under a subgoal given the object positions.
double subgoal_log_likelihood(const Subgoal& subgoal, const Pose& pose,
                              std::span<const TaskObject> objects);

}  // namespace coteach
