#pragma once
// DP-means (Kulis & Jordan 2012): k-means with a penalty lambda per cluster.
#include <Eigen/Core>
#include <vector>

namespace coteach {

struct DpMeansResult {
  Eigen::MatrixXd centers;   ///< k x d, in order of creation
  std::vector<int> labels;   ///< per point, index into centers
  int iterations = 0;
  bool converged = false;
};

/// points: N x d (one point per row). lambda is a SQUARED distance: a point opens a new cluster
/// when its squared Euclidean distance to every centre exceeds lambda. Starts from one cluster at
/// the global mean, visits points in row order, recomputes centres after each pass, drops empty
/// clusters, and stops when no label changes (or after max_iterations passes).
DpMeansResult dp_means(const Eigen::MatrixXd& points, double lambda, int max_iterations = 100);

}  // namespace coteach
