#include "coteach/core/dpmeans.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace coteach {

double wrap_periodic(double a, double period) {
  if (!(period > 0.0)) return a;
  a = std::remainder(a, period);  // [-period/2, period/2]
  return a == -0.5 * period ? 0.5 * period : a;
}

double periodic_mean(std::span<const double> values, double period) {
  if (values.empty()) return 0.0;
  double sum = 0.0;
  if (!(period > 0.0)) {
    for (const double v : values) sum += v;
    return sum / static_cast<double>(values.size());
  }
  // Reference: the direction of the mean resultant on the circle (0 when it vanishes). Every
  // value is moved by whole periods to within half a period of it, then averaged; values that
  // need no move are summed as they are, so data away from the wrap gets its plain mean.
  const double to_angle = 2.0 * std::numbers::pi / period;
  double s = 0.0, c = 0.0;
  for (const double v : values) {
    s += std::sin(v * to_angle);
    c += std::cos(v * to_angle);
  }
  const double reference = std::atan2(s, c) / to_angle;
  for (const double v : values) sum += v + period * std::round((reference - v) / period);
  return wrap_periodic(sum / static_cast<double>(values.size()), period);
}

DpMeansResult dp_means(const Eigen::MatrixXd& points, double lambda, int max_iterations) {
  return dp_means(points, lambda, max_iterations, Eigen::VectorXd::Zero(points.cols()));
}

namespace {

// The points being clustered, with their periodic axes (docs/algorithms.md §2).
struct PointSet {
  const Eigen::MatrixXd& points;
  const Eigen::VectorXd& periods;  // per column; 0 = not periodic
  bool periodic = false;           // any column periodic
  Eigen::Index n = 0, d = 0;

  PointSet(const Eigen::MatrixXd& p, const Eigen::VectorXd& per)
      : points(p), periods(per), n(p.rows()), d(p.cols()) {
    for (Eigen::Index c = 0; c < d; ++c) periodic = periodic || periods[c] > 0.0;
  }

  // Squared distance of point i to a centre, periodic axes wrapped to within half a period.
  double distance2(Eigen::Index i, const Eigen::VectorXd& center) const {
    if (!periodic) return (points.row(i).transpose() - center).squaredNorm();
    double d2 = 0.0;
    for (Eigen::Index c = 0; c < d; ++c) {
      const double x = wrap_periodic(points(i, c) - center[c], periods[c]);
      d2 += x * x;
    }
    return d2;
  }

  // Means of the members of every cluster (periodic axes: periodic_mean), and member counts.
  std::pair<std::vector<Eigen::VectorXd>, std::vector<std::size_t>> means(
      const std::vector<int>& labels, std::size_t k) const {
    std::vector<Eigen::VectorXd> sums(k, Eigen::VectorXd::Zero(d));
    std::vector<std::size_t> counts(k, 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto l = static_cast<std::size_t>(labels[static_cast<std::size_t>(i)]);
      sums[l] += points.row(i).transpose();
      ++counts[l];
    }
    for (std::size_t l = 0; l < k; ++l) {
      if (counts[l] > 0) sums[l] /= static_cast<double>(counts[l]);
    }
    for (Eigen::Index c = 0; c < d && periodic; ++c) {
      if (!(periods[c] > 0.0)) continue;
      std::vector<std::vector<double>> values(k);
      for (Eigen::Index i = 0; i < n; ++i) {
        values[static_cast<std::size_t>(labels[static_cast<std::size_t>(i)])].push_back(
            points(i, c));
      }
      for (std::size_t l = 0; l < k; ++l) sums[l][c] = periodic_mean(values[l], periods[c]);
    }
    return std::make_pair(sums, counts);
  }

  // One assignment pass in fixed point order; a point farther than sqrt(lambda) from every
  // centre opens a new cluster at itself, which later points of the same pass can join.
  void assign(std::vector<Eigen::VectorXd>& centers, double lambda,
              std::vector<int>& labels) const {
    for (Eigen::Index i = 0; i < n; ++i) {
      double best = std::numeric_limits<double>::infinity();
      int arg = -1;
      for (std::size_t c = 0; c < centers.size(); ++c) {
        const double d2 = distance2(i, centers[c]);
        if (d2 < best) {
          best = d2;
          arg = static_cast<int>(c);
        }
      }
      if (best > lambda) {
        centers.push_back(points.row(i).transpose());
        arg = static_cast<int>(centers.size() - 1);
      }
      labels[static_cast<std::size_t>(i)] = arg;
    }
  }

  // Update: means of members; empty clusters dropped, survivors keep their creation order.
  void update(std::vector<Eigen::VectorXd>& centers, std::vector<int>& labels) const {
    const auto [mean, counts] = means(labels, centers.size());
    std::vector<int> remap(centers.size(), -1);
    std::vector<Eigen::VectorXd> kept;
    for (std::size_t c = 0; c < centers.size(); ++c) {
      if (counts[c] == 0) continue;
      remap[c] = static_cast<int>(kept.size());
      kept.push_back(mean[c]);
    }
    for (auto& l : labels) l = remap[static_cast<std::size_t>(l)];
    centers = std::move(kept);
  }
};

}  // namespace

DpMeansResult dp_means(const Eigen::MatrixXd& points, double lambda, int max_iterations,
                       const Eigen::VectorXd& periods) {
  if (!(lambda > 0.0)) throw std::invalid_argument("DP-means lambda must be > 0");
  if (periods.size() != points.cols()) {
    throw std::invalid_argument("DP-means needs one period per column (0 = not periodic)");
  }
  DpMeansResult r;
  const PointSet set(points, periods);
  const Eigen::Index n = set.n;
  const Eigen::Index d = set.d;
  r.labels.assign(static_cast<std::size_t>(n), -1);
  if (n == 0) {
    r.centers.resize(0, d);
    r.converged = true;
    return r;
  }
  std::vector<Eigen::VectorXd> centers{points.colwise().mean().transpose()};
  if (set.periodic) {
    centers.front() = set.means(std::vector<int>(static_cast<std::size_t>(n), 0), 1).first[0];
  }
  std::vector<int> previous;
  for (int it = 0; it < max_iterations; ++it) {
    r.iterations = it + 1;
    set.assign(centers, lambda, r.labels);
    set.update(centers, r.labels);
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
