#pragma once
// DP-means (Kulis & Jordan 2012): k-means with a penalty lambda per cluster.
#include <Eigen/Core>
#include <span>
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

/// The same with periodic axes (an angle, scaled or not): periods[c] > 0 is column c's period,
/// 0 = not periodic. On a periodic axis differences are wrapped to within half a period and
/// centres are periodic_mean of their members, in (-period/2, period/2].
DpMeansResult dp_means(const Eigen::MatrixXd& points, double lambda, int max_iterations,
                       const Eigen::VectorXd& periods);

/// a moved by whole periods into (-period/2, period/2];
/// a unchanged when period is 0.
double wrap_periodic(double a, double period);

/// Mean of values on a circle of the given period (period 0: the plain mean): each value moved
/// by whole periods to within half a period of the direction of their mean resultant, averaged,
/// wrapped into (-period/2, period/2]. Values away from the wrap give exactly their plain mean;
/// +3.1 and -3.1 rad (period 2 pi) give pi, not 0.
double periodic_mean(std::span<const double> values, double period);

}  // namespace coteach
