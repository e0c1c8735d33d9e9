#include "coteach/core/dpmirl.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "coteach/core/dpmeans.hpp"

namespace coteach {

ObjectState to_object_frame(const Pose& pose, const Eigen::Vector3d& object_position) {
  const double bearing = std::atan2(object_position.y(), object_position.x());
  const double c = std::cos(bearing);
  const double s = std::sin(bearing);
  const double dx = pose.x() - object_position.x();
  const double dy = pose.y() - object_position.y();
  return ObjectState(c * dx + s * dy, -s * dx + c * dy, pose.z() - object_position.z(), pose[3]);
}

std::size_t nearest_object(const Pose& pose, std::span<const TaskObject> objects) {
  std::size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const double d2 = (pose.head<3>() - objects[o].position).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = o;
    }
  }
  return best;
}

DpmirlResult dpmirl(std::span<const DpmirlInput> inputs, std::size_t object_count,
                    const DpmirlParams& params) {
  if (object_count == 0) throw std::invalid_argument("DPMIRL needs at least one task object");
  if (!(params.pitch_weight > 0.0)) throw std::invalid_argument("pitch_weight must be > 0");
  DpmirlResult out;
  out.assignment.assign(inputs.size(), -1);
  std::vector<std::vector<std::size_t>> members(object_count);
  std::vector<ObjectState> states(inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (inputs[i].objects.size() != object_count) {
      throw std::invalid_argument("DPMIRL input has a task configuration with " +
                                  std::to_string(inputs[i].objects.size()) + " objects, expected " +
                                  std::to_string(object_count));
    }
    const std::size_t o = nearest_object(inputs[i].start_pose, inputs[i].objects);
    states[i] = to_object_frame(inputs[i].start_pose, inputs[i].objects[o].position);
    members[o].push_back(i);
  }
  for (std::size_t o = 0; o < object_count; ++o) {
    const auto& idx = members[o];
    if (idx.empty()) continue;
    Eigen::MatrixXd pts(static_cast<Eigen::Index>(idx.size()), kPoseDim);
    for (std::size_t r = 0; r < idx.size(); ++r) {
      ObjectState s = states[idx[r]];
      s[3] *= params.pitch_weight;
      pts.row(static_cast<Eigen::Index>(r)) = s.transpose();
    }
    // Pitch is an angle (forward kinematics gives it in (-pi, pi]): DP-means wraps its
    // differences and averages it on the circle, so bucket angles either side of +-pi are
    // neighbours, not 2 pi apart.
    const Eigen::Vector4d periods(0.0, 0.0, 0.0, 2.0 * std::numbers::pi * params.pitch_weight);
    const DpMeansResult dp = dp_means(pts, params.lambda, params.max_iterations, periods);
    const std::size_t first = out.subgoals.size();
    std::vector<std::vector<double>> pitches(static_cast<std::size_t>(dp.centers.rows()));
    for (Eigen::Index c = 0; c < dp.centers.rows(); ++c) {
      Subgoal g;
      g.object = o;
      g.mean.setZero();
      g.covariance.setZero();
      out.subgoals.push_back(g);
    }
    for (std::size_t r = 0; r < idx.size(); ++r) {
      Subgoal& g = out.subgoals[first + static_cast<std::size_t>(dp.labels[r])];
      g.mean += states[idx[r]];
      ++g.members;
      out.assignment[idx[r]] = static_cast<int>(first) + dp.labels[r];
      pitches[static_cast<std::size_t>(dp.labels[r])].push_back(states[idx[r]][3]);
    }
    for (std::size_t k = first; k < out.subgoals.size(); ++k) {
      out.subgoals[k].mean /= static_cast<double>(out.subgoals[k].members);
      out.subgoals[k].mean[3] = periodic_mean(pitches[k - first], 2.0 * std::numbers::pi);
    }
    for (std::size_t r = 0; r < idx.size(); ++r) {
      Subgoal& g = out.subgoals[first + static_cast<std::size_t>(dp.labels[r])];
      ObjectState d = states[idx[r]] - g.mean;
      d[3] = wrap_periodic(d[3], 2.0 * std::numbers::pi);
      g.covariance += d * d.transpose();
    }
    for (std::size_t k = first; k < out.subgoals.size(); ++k) {
      Subgoal& g = out.subgoals[k];
      // Maximum-likelihood covariance plus a floor: one member still gives a proper Gaussian.
      g.covariance /= static_cast<double>(g.members);
      g.covariance += params.covariance_floor.asDiagonal();
    }
  }
  return out;
}

double subgoal_log_likelihood(const Subgoal& subgoal, const Pose& pose,
                              std::span<const TaskObject> objects) {
  const ObjectState s = to_object_frame(pose, objects[subgoal.object].position);
  const Eigen::LLT<Eigen::Matrix4d> llt(subgoal.covariance);
  ObjectState d = s - subgoal.mean;
  d[3] = wrap_periodic(d[3], 2.0 * std::numbers::pi);  // pitch is an angle
  const Eigen::Vector4d z = llt.matrixL().solve(d);
  const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  return -0.5 * (z.squaredNorm() + log_det + kPoseDim * std::log(2.0 * std::numbers::pi));
}

}  // namespace coteach
