#include "coteach/core/dpmeans.hpp"

#include <limits>
#include <stdexcept>

namespace coteach {

DpMeansResult dp_means(const Eigen::MatrixXd& points, double lambda, int max_iterations) {
  if (!(lambda > 0.0)) throw std::invalid_argument("DP-means lambda must be > 0");
  DpMeansResult r;
  const Eigen::Index n = points.rows();
  const Eigen::Index d = points.cols();
  r.labels.assign(static_cast<std::size_t>(n), -1);
  if (n == 0) {
    r.centers.resize(0, d);
    r.converged = true;
    return r;
  }
  std::vector<Eigen::VectorXd> centers{points.colwise().mean().transpose()};
  std::vector<int> previous;
  for (int it = 0; it < max_iterations; ++it) {
    r.iterations = it + 1;
    // Assignment in fixed point order; a point farther than sqrt(lambda) from every centre opens a
    // new cluster at itself, which later points of the same pass can join.
    for (Eigen::Index i = 0; i < n; ++i) {
      double best = std::numeric_limits<double>::infinity();
      int arg = -1;
      for (std::size_t c = 0; c < centers.size(); ++c) {
        const double d2 = (points.row(i).transpose() - centers[c]).squaredNorm();
        if (d2 < best) {
          best = d2;
          arg = static_cast<int>(c);
        }
      }
      if (best > lambda) {
        centers.push_back(points.row(i).transpose());
        arg = static_cast<int>(centers.size() - 1);
      }
      r.labels[static_cast<std::size_t>(i)] = arg;
    }
    // Update: means of members; empty clusters dropped, survivors keep their creation order.
    std::vector<Eigen::VectorXd> sums(centers.size(), Eigen::VectorXd::Zero(d));
    std::vector<std::size_t> counts(centers.size(), 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto l = static_cast<std::size_t>(r.labels[static_cast<std::size_t>(i)]);
      sums[l] += points.row(i).transpose();
      ++counts[l];
    }
    std::vector<int> remap(centers.size(), -1);
    std::vector<Eigen::VectorXd> kept;
    for (std::size_t c = 0; c < centers.size(); ++c) {
      if (counts[c] == 0) continue;
      remap[c] = static_cast<int>(kept.size());
      kept.push_back(sums[c] / static_cast<double>(counts[c]));
    }
    for (auto& l : r.labels) l = remap[static_cast<std::size_t>(l)];
    centers = std::move(kept);
    if (r.labels == previous) {
      r.converged = true;
      break;
    }
    previous = r.labels;
  }
  r.centers.resize(static_cast<Eigen::Index>(centers.size()), d);
  for (std::size_t c = 0; c < centers.size(); ++c) {
    r.centers.row(static_cast<Eigen::Index>(c)) = centers[c].transpose();
  }
  return r;
}

}  // namespace coteach
