#include "coteach/core/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>
#include <stdexcept>
#include <tuple>

namespace coteach {
namespace {

constexpr std::size_t kSubsampleTarget = 4096;

struct Accumulator {
  std::array<double, 3> sum{};
  std::array<double, 3> squares{};
  std::array<std::size_t, 3> count{};
};

struct Totals {
  double sum = 0.0;
  double squares = 0.0;
};

// Four independent lanes of accumulators keep the adds free of loop-carried dependencies; the
// fixed lane order keeps results deterministic.
constexpr int kLanes = 4;

Totals totals(std::span<const double> values) {
  std::array<double, kLanes> s{}, q{};
  const std::size_t n = values.size();
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const double v = values[i + static_cast<std::size_t>(l)];
      s[l] += v;
      q[l] += v * v;
    }
  }
  for (; i < n; ++i) {
    s[0] += values[i];
    q[0] += values[i] * values[i];
  }
  Totals t;
  for (int l = 0; l < kLanes; ++l) {
    t.sum += s[l];
    t.squares += q[l];
  }
  return t;
}

// One Lloyd assignment + update pass (1-D: the nearest mean is decided by the two midpoints).
// Only the outer clusters are accumulated; the middle one is the totals minus those.
Accumulator lloyd_pass(std::span<const double> values, const Totals& total,
                       const std::array<double, 3>& means) {
  const double b01 = 0.5 * (means[0] + means[1]);
  const double b12 = 0.5 * (means[1] + means[2]);
  std::array<double, kLanes> s0{}, s2{}, q0{}, q2{};
  std::array<std::size_t, kLanes> c0{}, c2{};
  const std::size_t n = values.size();
  auto add = [&](int l, double v) {
    const bool lo = v < b01;
    const bool hi = v >= b12;
    const double vl = lo ? v : 0.0;
    const double vh = hi ? v : 0.0;
    s0[l] += vl;
    q0[l] += vl * vl;
    c0[l] += lo;
    s2[l] += vh;
    q2[l] += vh * vh;
    c2[l] += hi;
  };
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (int l = 0; l < kLanes; ++l) add(l, values[i + static_cast<std::size_t>(l)]);
  }
  for (; i < n; ++i) add(0, values[i]);
  Accumulator acc;
  for (int l = 0; l < kLanes; ++l) {
    acc.sum[0] += s0[l];
    acc.squares[0] += q0[l];
    acc.count[0] += c0[l];
    acc.sum[2] += s2[l];
    acc.squares[2] += q2[l];
    acc.count[2] += c2[l];
  }
  acc.count[1] = n - acc.count[0] - acc.count[2];
  acc.sum[1] = total.sum - acc.sum[0] - acc.sum[2];
  acc.squares[1] = total.squares - acc.squares[0] - acc.squares[2];
  return acc;
}

// Lloyd iterations until the partition stops changing. In 1-D the clusters are intervals of the
// sorted values, so equal counts on two passes mean an equal partition. Returns the last pass.
Accumulator lloyd(std::span<const double> values, std::array<double, 3>& means, int& iterations,
                  int max_iterations) {
  const Totals total = totals(values);
  std::array<std::size_t, 3> previous = {std::numeric_limits<std::size_t>::max(), 0, 0};
  Accumulator acc;
  for (int it = 0; it < max_iterations; ++it) {
    ++iterations;
    acc = lloyd_pass(values, total, means);
    for (int k = 0; k < 3; ++k) {
      if (acc.count[k] > 0) means[k] = acc.sum[k] / static_cast<double>(acc.count[k]);
    }
    if (acc.count == previous) break;
    previous = acc.count;
  }
  return acc;
}

// Values near one boundary, sorted, with prefix sums: moving the boundary inside the window
// changes the outer clusters' sums by a contiguous run of these values.
struct BoundaryWindow {
  double lo = 0.0, hi = 0.0;  // the window [lo, hi)
  std::vector<double> v;
  std::vector<double> sum, squares;  // prefix sums, size v.size() + 1

  void finish() {
    std::sort(v.begin(), v.end());
    sum.assign(v.size() + 1, 0.0);
    squares.assign(v.size() + 1, 0.0);
    for (std::size_t i = 0; i < v.size(); ++i) {
      sum[i + 1] = sum[i] + v[i];
      squares[i + 1] = squares[i] + v[i] * v[i];
    }
  }
  std::size_t rank(double x) const {
    return static_cast<std::size_t>(std::lower_bound(v.begin(), v.end(), x) - v.begin());
  }
  // Count, sum and sum of squares of the window values in [a, b), a <= b, both inside the window.
  void range(double a, double b, std::size_t& n, double& s, double& q) const {
    const std::size_t i = rank(a), j = rank(b);
    n = j - i;
    s = sum[j] - sum[i];
    q = squares[j] - squares[i];
  }
};

// Lloyd on all values. Near convergence only a few values change cluster per pass, so after a
// full pass the values within a window around each boundary are kept sorted, and while the
// boundaries stay inside their windows a pass is O(log n): the reference sums adjusted by the
// values the boundary swept over. The partition is exactly the full pass's (v < b01 -> 0,
// v >= b12 -> 2); a boundary leaving its window triggers a full pass again.
Accumulator lloyd_full(std::span<const double> values, std::array<double, 3>& means,
                       int& iterations, int max_iterations, bool& converged) {
  converged = false;
  const Totals total = totals(values);
  std::array<std::size_t, 3> previous = {std::numeric_limits<std::size_t>::max(), 0, 0};
  Accumulator acc;
  auto update = [&](const Accumulator& a) {
    ++iterations;
    for (int k = 0; k < 3; ++k) {
      if (a.count[k] > 0) means[k] = a.sum[k] / static_cast<double>(a.count[k]);
    }
    const bool done = a.count == previous;
    previous = a.count;
    return done;
  };
  while (iterations < max_iterations) {
    const double b01 = 0.5 * (means[0] + means[1]);
    const double b12 = 0.5 * (means[1] + means[2]);
    const Accumulator ref = lloyd_pass(values, total, means);
    acc = ref;
    if (update(ref)) {
      converged = true;
      return acc;
    }
    BoundaryWindow w01, w12;
    const double h01 = 0.05 * (means[1] - means[0]);
    const double h12 = 0.05 * (means[2] - means[1]);
    w01.lo = b01 - h01;
    w01.hi = b01 + h01;
    w12.lo = b12 - h12;
    w12.hi = b12 + h12;
    for (const double v : values) {
      if (v >= w01.lo && v < w01.hi) w01.v.push_back(v);
      if (v >= w12.lo && v < w12.hi) w12.v.push_back(v);
    }
    w01.finish();
    w12.finish();
    while (iterations < max_iterations) {
      const double c01 = 0.5 * (means[0] + means[1]);
      const double c12 = 0.5 * (means[1] + means[2]);
      if (!(c01 >= w01.lo && c01 < w01.hi && c12 >= w12.lo && c12 < w12.hi)) break;
      acc = ref;
      std::size_t n;
      double sm, sq;
      // cluster 0 = values < c01
      if (c01 >= b01) {
        w01.range(b01, c01, n, sm, sq);
        acc.count[0] += n, acc.sum[0] += sm, acc.squares[0] += sq;
      } else {
        w01.range(c01, b01, n, sm, sq);
        acc.count[0] -= n, acc.sum[0] -= sm, acc.squares[0] -= sq;
      }
      // cluster 2 = values >= c12
      if (c12 <= b12) {
        w12.range(c12, b12, n, sm, sq);
        acc.count[2] += n, acc.sum[2] += sm, acc.squares[2] += sq;
      } else {
        w12.range(b12, c12, n, sm, sq);
        acc.count[2] -= n, acc.sum[2] -= sm, acc.squares[2] -= sq;
      }
      acc.count[1] = values.size() - acc.count[0] - acc.count[2];
      acc.sum[1] = total.sum - acc.sum[0] - acc.sum[2];
      acc.squares[1] = total.squares - acc.squares[0] - acc.squares[2];
      if (update(acc)) {
        converged = true;
        return acc;
      }
    }
  }
  return acc;
}

Gaussian1d merge(const Gaussian1d& a, double na, const Gaussian1d& b, double nb) {
  const double n = na + nb;
  if (n == 0) return a;
  const double wa = na / n;
  const double wb = nb / n;
  Gaussian1d g;
  g.mean = wa * a.mean + wb * b.mean;
  g.variance = wa * (a.variance + a.mean * a.mean) + wb * (b.variance + b.mean * b.mean) -
               g.mean * g.mean;
  g.weight = a.weight + b.weight;
  return g;
}

}  // namespace

KMeans1dResult kmeans3_1d(std::span<const double> values, int max_iterations) {
  KMeans1dResult r;
  const std::size_t n = values.size();
  if (n == 0) {
    for (auto& c : r.clusters) c = Gaussian1d{0.0, 1.0, 0.0};
    return r;
  }
  // Deterministic initialisation: the 1/6, 1/2, 5/6 quantiles of a strided subsample (every
  // ceil(n / 4096)-th value). Lloyd then runs on subsamples 16 times denser each time and finally
  // on all values: each level starts close to its fixed point, so the full data needs few passes.
  auto strided = [&](std::size_t stride) {
    std::vector<double> sub;
    sub.reserve(n / stride + 1);
    for (std::size_t i = 0; i < n; i += stride) sub.push_back(values[i]);
    return sub;
  };
  std::size_t stride = std::max<std::size_t>(1, (n + kSubsampleTarget - 1) / kSubsampleTarget);
  std::vector<double> sorted = strided(stride);
  std::sort(sorted.begin(), sorted.end());
  auto quantile = [&](double q) {
    return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
  };
  std::array<double, 3> means = {quantile(1.0 / 6.0), quantile(0.5), quantile(5.0 / 6.0)};
  if (max_iterations < 1) throw std::invalid_argument("k-means max_iterations must be >= 1");
  // The subsamples only warm-start the full data, each with its own budget (stopping one early
  // just starts the next level less close); the full data must reach a Lloyd fixed point.
  int warm = 0;
  for (; stride > 1; stride /= 16) {
    const std::vector<double> sub = strided(stride);
    int level = 0;
    lloyd(sub, means, level, max_iterations);
    warm += level;
  }
  int it = 0;
  bool converged = false;
  const Accumulator acc = lloyd_full(values, means, it, max_iterations, converged);
  if (!converged) {
    throw std::runtime_error("k-means (k = 3) on " + std::to_string(n) +
                             " values did not converge in " + std::to_string(max_iterations) +
                             " Lloyd passes (segmentation max_iterations); raise it");
  }
  r.iterations = warm + it;
  // Clusters in ascending order of mean (Lloyd keeps the order of 1-D means; sorting guards
  // degenerate inputs with coinciding means).
  std::array<int, 3> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return means[a] < means[b]; });
  for (int k = 0; k < 3; ++k) {
    const int src = order[k];
    const std::size_t c = acc.count[src];
    r.counts[k] = c;
    r.clusters[k].mean = means[src];
    const double var =
        c > 0 ? acc.squares[src] / static_cast<double>(c) - means[src] * means[src] : 0.0;
    r.clusters[k].variance = std::max(var, 0.0);
    r.clusters[k].weight = static_cast<double>(c) / static_cast<double>(n);
  }
  return r;
}

const char* class_fit_name(ClassFit fit) {
  switch (fit) {
    case ClassFit::kEm:
      return "em";
    case ClassFit::kAuto:
      return "auto";
    case ClassFit::kKMeans:
      break;
  }
  return "kmeans";
}

namespace {

// One E-step: the responsibilities' sums (s0), and their first and second moments about the
// current means (s1, s2; the variances stay accurate when a component is much narrower than its
// distance to 0), with the log-likelihood `ll` of the current iterate.
struct EStep {
  std::array<double, 3> mean{}, s0{}, s1{}, s2{};
  double ll = 0.0;
};

EStep e_step(std::span<const double> values, const std::array<Gaussian1d, 3>& components,
             const std::array<bool, 3>& active) {
  EStep e;
  std::array<double, 3> offset{}, inv_2var{};
  for (int k = 0; k < 3; ++k) {
    const Gaussian1d& g = components[k];
    e.mean[k] = g.mean;
    offset[k] = active[k] ? std::log(g.weight) - 0.5 * std::log(2.0 * std::numbers::pi *
                                                               g.variance)
                          : 0.0;
    inv_2var[k] = 1.0 / (2.0 * g.variance);
  }
  for (const double v : values) {
    std::array<double, 3> l{};
    double m = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      if (!active[k]) continue;
      const double d = v - e.mean[k];
      l[k] = offset[k] - d * d * inv_2var[k];
      m = std::max(m, l[k]);
    }
    double total = 0.0;
    for (int k = 0; k < 3; ++k) {
      l[k] = active[k] ? std::exp(l[k] - m) : 0.0;
      total += l[k];
    }
    e.ll += m + std::log(total);
    for (int k = 0; k < 3; ++k) {
      const double resp = l[k] / total;
      const double d = v - e.mean[k];
      e.s0[k] += resp;
      e.s1[k] += resp * d;
      e.s2[k] += resp * d * d;
    }
  }
  return e;
}

// Ascending means, as k-means gives them (EM may let two components pass each other).
void sort_by_mean(Mixture1dResult& r) {
  std::array<int, 3> order = {0, 1, 2};
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return r.components[a].mean < r.components[b].mean; });
  const Mixture1dResult unordered = r;
  for (int k = 0; k < 3; ++k) {
    r.components[k] = unordered.components[order[k]];
    r.counts[k] = unordered.counts[order[k]];
  }
}

}  // namespace

Mixture1dResult em_mixture3_1d(std::span<const double> values, const KMeans1dResult& start,
                               double variance_floor, int max_iterations) {
  if (max_iterations < 1) throw std::invalid_argument("EM max_iterations must be >= 1");
  if (!(variance_floor > 0.0)) throw std::invalid_argument("EM variance floor must be > 0");
  const std::size_t n = values.size();
  const double nd = static_cast<double>(n);
  Mixture1dResult r;
  std::array<bool, 3> active{};
  int n_active = 0;
  for (int k = 0; k < 3; ++k) {
    r.components[k] = start.clusters[k];
    r.components[k].variance = std::max(r.components[k].variance, variance_floor);
    r.counts[k] = static_cast<double>(start.counts[k]);
    active[k] = start.counts[k] > 0;
    n_active += active[k];
  }
  // One component (or none) with data: its Gaussian already is the maximum-likelihood fit.
  if (n_active < 2) {
    r.converged = true;
    return r;
  }
  // Stop when the mean log-likelihood per sample gains less than this [nats].
  constexpr double kTolerance = 1e-10;
  double previous_ll = -std::numeric_limits<double>::infinity();
  while (true) {
    const EStep e = e_step(values, r.components, active);
    const auto& mean = e.mean;
    const auto& s0 = e.s0;
    const auto& s1 = e.s1;
    const auto& s2 = e.s2;
    const double ll = e.ll;
    // `ll` is the likelihood of the current iterate: converged when it no longer rises.
    if (ll - previous_ll < kTolerance * nd) {
      r.converged = true;
      break;
    }
    if (r.iterations == max_iterations) break;  // documented stop: the last iterate
    previous_ll = ll;
    bool emptied = false;
    for (int k = 0; k < 3; ++k) emptied = emptied || (active[k] && s0[k] < 1.0);
    if (emptied) break;  // documented stop: never an (almost) empty component
    for (int k = 0; k < 3; ++k) {
      if (!active[k]) continue;
      const double shift = s1[k] / s0[k];
      Gaussian1d& g = r.components[k];
      g.mean = mean[k] + shift;
      g.variance = std::max(s2[k] / s0[k] - shift * shift, variance_floor);
      g.weight = s0[k] / nd;
      r.counts[k] = s0[k];
    }
    ++r.iterations;
  }
  sort_by_mean(r);
  return r;
}

namespace {

// The three clusters a joint's classes are made of: k-means clusters or EM components.
struct Clusters {
  std::array<Gaussian1d, 3> g;
  std::array<double, 3> n{};  // samples (effective samples for EM)
};

Clusters clusters_of(const KMeans1dResult& km) {
  Clusters c;
  for (int k = 0; k < 3; ++k) {
    c.g[k] = km.clusters[k];
    c.n[k] = static_cast<double>(km.counts[k]);
  }
  return c;
}

Clusters clusters_of(const Mixture1dResult& em) { return {em.components, em.counts}; }

// One joint's three classes from its clusters (docs/algorithms.md §1): `total` samples were
// pooled, `vmax` [rad/s] is the joint's maximum velocity.
JointClassModel joint_class_model(const Clusters& km, double vmax,
                                  const SegmentationParams& params, std::size_t total) {
  const double floor_speed = params.min_motion_fraction * vmax;
  // Variance floor keeps densities finite for a joint recorded without noise.
  const double var_floor = std::pow(1e-4 * vmax, 2);

  // Stationary: the cluster whose mean is nearest zero. Others are positive or negative by the
  // sign of their mean; two on one side (a joint moving one way only) are pooled; a cluster
  // slower than the floor is not a motion and joins the stationary class.
  int s = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(km.g[k].mean) < std::abs(km.g[s].mean)) s = k;
  }
  Gaussian1d stat = km.g[s];
  double n_stat = km.n[s];
  Gaussian1d pos{0, 0, 0}, neg{0, 0, 0};
  double n_pos = 0, n_neg = 0;
  for (int k = 0; k < 3; ++k) {
    if (k == s || km.n[k] == 0.0) continue;
    const Gaussian1d& c = km.g[k];
    if (std::abs(c.mean) < floor_speed) {
      stat = merge(stat, n_stat, c, km.n[k]);
      n_stat += km.n[k];
    } else if (c.mean > 0) {
      pos = n_pos > 0 ? merge(pos, n_pos, c, km.n[k]) : c;
      n_pos += km.n[k];
    } else {
      neg = n_neg > 0 ? merge(neg, n_neg, c, km.n[k]) : c;
      n_neg += km.n[k];
    }
  }
  JointClassModel jm;
  stat.variance = std::max(stat.variance, var_floor);
  if (n_stat == 0) stat = Gaussian1d{0.0, std::max(var_floor, std::pow(floor_speed / 3, 2)), 0};
  const double stat_sd = std::sqrt(stat.variance);
  const double weight_floor = 1.0 / static_cast<double>(std::max<std::size_t>(total, 1000));
  auto synthetic = [&](double sign) {
    // Stands in for a motion never observed: centred well outside the stationary band so a
    // live operator moving that way is still recognised.
    const double m = std::max(2.0 * floor_speed, 4.0 * stat_sd);
    return Gaussian1d{sign * m, std::pow(0.5 * m, 2), weight_floor};
  };
  jm.classes[0] = n_pos > 0 ? pos : synthetic(+1.0);
  jm.synthetic[0] = !(n_pos > 0);
  jm.classes[1] = stat;
  jm.classes[2] = n_neg > 0 ? neg : synthetic(-1.0);
  jm.synthetic[2] = !(n_neg > 0);
  for (auto& c : jm.classes) {
    c.variance = std::max(c.variance, var_floor);
    c.weight = std::max(c.weight, weight_floor);
  }
  return jm;
}

}  // namespace

SegmentationModel fit_segmentation(const RobotModel& robot, std::span<const Demonstration> demos,
                                   const SegmentationParams& params) {
  if (!(params.eta > 0.0 && params.eta < 1.0)) {
    throw std::invalid_argument("segmentation eta must lie in (0, 1)");
  }
  if (!(params.min_duration >= 0.0)) {
    throw std::invalid_argument("segmentation min_duration must be >= 0 s");
  }
  SegmentationModel model;
  model.params = params;
  const std::size_t dof = robot.dof();
  std::size_t total = 0;
  for (const auto& d : demos) {
    if (static_cast<std::size_t>(d.velocity.cols()) != dof) {
      throw std::invalid_argument("demonstration '" + d.name + "' has " +
                                  std::to_string(d.velocity.cols()) + " joints, robot has " +
                                  std::to_string(dof));
    }
    total += d.size();
  }
  std::vector<double> pool(total);
  std::vector<JointClassModel> km_joints, em_joints;
  for (std::size_t j = 0; j < dof; ++j) {
    std::size_t at = 0;
    for (const auto& d : demos) {
      const auto col = d.velocity.col(static_cast<Eigen::Index>(j));
      std::copy(col.data(), col.data() + col.size(), pool.begin() + static_cast<long>(at));
      at += static_cast<std::size_t>(col.size());
    }
    const KMeans1dResult km = kmeans3_1d(pool, params.max_iterations);
    const double vmax = robot.joints[j].max_velocity;
    JointClassModel hard = joint_class_model(clusters_of(km), vmax, params, total);
    hard.iterations = km.iterations;
    km_joints.push_back(hard);
    if (params.class_fit == ClassFit::kKMeans) continue;
    // The same variance floor as the class Gaussians get (joint_class_model).
    const Mixture1dResult em =
        em_mixture3_1d(pool, km, std::pow(1e-4 * vmax, 2), params.max_iterations);
    JointClassModel soft = joint_class_model(clusters_of(em), vmax, params, total);
    soft.iterations = km.iterations;
    soft.em_iterations = em.iterations;
    soft.em_converged = em.converged;
    em_joints.push_back(soft);
    const double widening = std::sqrt(hard.classes[1].variance / soft.classes[1].variance);
    model.stationary_width_ratio = std::max(model.stationary_width_ratio, widening);
  }
  if (params.class_fit == ClassFit::kAuto) {
    model.params.class_fit = model.stationary_width_ratio > kAutoWidthRatio ? ClassFit::kEm
                                                                             : ClassFit::kKMeans;
  }
  model.joints = model.params.class_fit == ClassFit::kEm ? std::move(em_joints)
                                                         : std::move(km_joints);
  return model;
}

std::string describe_class_fit(const SegmentationModel& model, ClassFit asked) {
  std::string s = class_fit_name(model.params.class_fit);
  if (asked != ClassFit::kAuto) return s;
  char ratio[32];
  std::snprintf(ratio, sizeof ratio, "%.2f", model.stationary_width_ratio);
  return s + " (auto: widest k-means stationary class " + ratio + "x the mixture's, " +
         (model.params.class_fit == ClassFit::kEm ? "over " : "not over ") +
         std::to_string(static_cast<int>(kAutoWidthRatio)) + ")";
}

MotionClassifier::MotionClassifier(const SegmentationModel& model)
    : log_odds_(std::log((1.0 - model.params.eta) / model.params.eta)),
      direction_by_sign_(model.params.class_fit == ClassFit::kEm) {
  if (model.params.class_fit == ClassFit::kAuto) {
    throw std::invalid_argument(
        "segmentation model with class_fit auto: fit_segmentation resolves it to kmeans or em");
  }
  for (const JointClassModel& jm : model.joints) {
    Joint j;
    for (int k = 0; k < 3; ++k) {
      const Gaussian1d& g = jm.classes[k];
      j.mean[k] = g.mean;
      j.offset[k] = std::log(g.weight) - 0.5 * std::log(2.0 * std::numbers::pi * g.variance);
      j.inv_2var[k] = 1.0 / (2.0 * g.variance);
    }
    joints_.push_back(j);
  }
}

Motion MotionClassifier::classify(std::size_t joint, double v) const {
  const Joint& j = joints_[joint];
  // Beyond a motion cluster's mean the answer is that motion whatever the tails say.
  if (v >= j.mean[0]) return Motion::kPositive;
  if (v <= j.mean[2]) return Motion::kNegative;
  auto log_density = [&](int k) {
    const double d = v - j.mean[k];
    return j.offset[k] - d * d * j.inv_2var[k];
  };
  const double l1 = log_density(0);
  const double l2 = log_density(1);
  const double l3 = log_density(2);
  // Posterior p2 > eta  <=>  l2 + log((1-eta)/eta) > log(e^l1 + e^l3); the log-sum-exp lies in
  // [max, max + ln 2], so it is evaluated only when that bound does not decide.
  const double lhs = l2 + log_odds_;
  const double m = std::max(l1, l3);
  bool stationary;
  if (lhs > m + std::numbers::ln2) {
    stationary = true;
  } else if (lhs <= m) {
    stationary = false;
  } else {
    stationary = lhs > m + std::log1p(std::exp(std::min(l1, l3) - m));
  }
  if (stationary) return Motion::kStationary;
  // A mixture's motion components are broad and need not be symmetric (a narrow fast one on one
  // side, a wide one on the other): there the direction is the velocity's sign.
  if (direction_by_sign_ && v != 0.0) return v > 0.0 ? Motion::kPositive : Motion::kNegative;
  return l1 > l3 ? Motion::kPositive : Motion::kNegative;
}

PrimitiveCode MotionClassifier::classify(const double* velocity) const {
  PrimitiveCode code = 0;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    code |= static_cast<PrimitiveCode>(classify(j, velocity[j])) << (2 * j);
  }
  return code;
}

std::vector<PrimitiveCode> classify_samples(const SegmentationModel& model,
                                            const Eigen::MatrixXd& velocity) {
  const auto t = static_cast<std::size_t>(velocity.rows());
  std::vector<PrimitiveCode> labels(t, 0);
  const MotionClassifier classifier(model);
  for (std::size_t j = 0; j < model.dof(); ++j) {
    const double* col = velocity.col(static_cast<Eigen::Index>(j)).data();
    const unsigned shift = static_cast<unsigned>(2 * j);
    for (std::size_t i = 0; i < t; ++i) {
      labels[i] |= static_cast<PrimitiveCode>(classifier.classify(j, col[i])) << shift;
    }
  }
  return labels;
}

int min_duration_samples(double min_duration, double sample_period) {
  return std::max(1, static_cast<int>(std::ceil((min_duration - kDurationTolerance) /
                                                sample_period)));
}

namespace {

// The runs of equal labels as a doubly linked list, with a queue of the runs shorter than the
// minimum duration; short runs are absorbed shortest-first (docs/algorithms.md §1).
class RunList {
 public:
  struct Run {
    std::size_t begin, end;  // samples [begin, end)
    PrimitiveCode code;
    long prev, next;
    bool alive;
  };

  RunList(const std::vector<PrimitiveCode>& labels, const std::vector<double>& time,
          double min_duration)
      : time_(time), min_duration_(min_duration) {
    const std::size_t t = labels.size();
    period_ = t > 1 ? (time[t - 1] - time[0]) / static_cast<double>(t - 1) : 0.0;
    for (std::size_t i = 0; i < t;) {
      std::size_t j = i + 1;
      while (j < t && labels[j] == labels[i]) ++j;
      const long id = static_cast<long>(runs_.size());
      runs_.push_back({i, j, labels[i], id - 1, id + 1, true});
      i = j;
    }
    runs_.back().next = -1;
    // Every joint digit is 1..3 (never 0), so any label's digit count is the joint count.
    for (PrimitiveCode x = labels[0]; x; x >>= 2) ++dof_;
    if (min_duration > 0.0) {
      for (long id = 0; id < static_cast<long>(runs_.size()); ++id) enqueue_if_short(id);
    }
  }

  /// Absorbs every short run into a neighbour, shortest first.
  void merge_short_runs() {
    while (!queue_.empty()) {
      const long id = std::get<2>(*queue_.begin());
      queue_.erase(queue_.begin());
      Run& r = runs_[id];
      if (!r.alive) continue;
      if (r.prev < 0 && r.next < 0) break;  // only one run left
      absorb(id, target_of(r));
    }
  }

  const std::vector<Run>& runs() const { return runs_; }

 private:
  using Key = std::tuple<double, std::size_t, long>;  // duration, begin, id

  double end_time(std::size_t end) const {
    const std::size_t t = time_.size();
    return end < t ? time_[end] : time_[t - 1] + period_;
  }
  double duration(const Run& r) const { return end_time(r.end) - time_[r.begin]; }
  Key key(long id) const { return {duration(runs_[id]), runs_[id].begin, id}; }
  void enqueue_if_short(long id) {
    if (duration(runs_[id]) < min_duration_ - kDurationTolerance) queue_.insert(key(id));
  }
  void unlink(long id) {
    Run& r = runs_[id];
    r.alive = false;
    if (r.prev >= 0) runs_[r.prev].next = r.next;
    if (r.next >= 0) runs_[r.next].prev = r.prev;
  }

  // The neighbour a short run joins: the one agreeing on more joints, else the longer one
  // (the earlier one on a tie).
  long target_of(const Run& r) const {
    if (r.prev < 0) return r.next;
    if (r.next < 0) return r.prev;
    const Run& a = runs_[r.prev];
    const Run& b = runs_[r.next];
    const std::size_t ga = primitive_agreement(r.code, a.code, dof_);
    const std::size_t gb = primitive_agreement(r.code, b.code, dof_);
    if (ga != gb) return ga > gb ? r.prev : r.next;
    return duration(b) > duration(a) ? r.next : r.prev;
  }

  void absorb(long id, long target) {
    const Run& r = runs_[id];
    Run& tr = runs_[target];
    queue_.erase(key(target));
    if (target == r.prev) {
      tr.end = r.end;
    } else {
      tr.begin = r.begin;
    }
    unlink(id);
    // Equal neighbours coalesce into the target.
    if (tr.next >= 0 && runs_[tr.next].code == tr.code) {
      const long n = tr.next;
      queue_.erase(key(n));
      tr.end = runs_[n].end;
      unlink(n);
    }
    if (tr.prev >= 0 && runs_[tr.prev].code == tr.code) {
      const long p = tr.prev;
      queue_.erase(key(p));
      tr.begin = runs_[p].begin;
      unlink(p);
    }
    enqueue_if_short(target);
  }

  const std::vector<double>& time_;
  double min_duration_;
  double period_ = 0.0;
  std::size_t dof_ = 0;
  std::vector<Run> runs_;
  std::set<Key> queue_;
};

}  // namespace

std::vector<Segment> segment_labels(const std::vector<PrimitiveCode>& labels,
                                    const std::vector<double>& time, double min_duration,
                                    std::size_t demo_index, const Eigen::MatrixXd& pose) {
  const std::size_t t = labels.size();
  std::vector<Segment> out;
  if (t == 0) return out;
  RunList list(labels, time, min_duration);
  list.merge_short_runs();
  for (const auto& r : list.runs()) {
    if (!r.alive) continue;
    Segment s;
    s.demo = demo_index;
    s.begin = r.begin;
    s.end = r.end;
    s.start_time = time[r.begin];
    s.end_time = r.end < t ? time[r.end] : time[t - 1];
    s.primitive = r.code;
    if (pose.rows() > static_cast<Eigen::Index>(r.begin)) {
      s.start_pose = pose.row(static_cast<Eigen::Index>(r.begin)).transpose();
    }
    out.push_back(s);
  }
  return out;
}

std::vector<PrimitiveCode> labels_from_segments(const std::vector<Segment>& segments,
                                                std::size_t size) {
  std::vector<PrimitiveCode> labels(size, 0);
  for (const auto& s : segments) {
    std::fill(labels.begin() + static_cast<long>(s.begin), labels.begin() + static_cast<long>(s.end),
              s.primitive);
  }
  return labels;
}

std::vector<Segment> segment_demo(const SegmentationModel& model, const Demonstration& demo,
                                  std::size_t demo_index) {
  std::vector<Segment> out = segment_labels(classify_samples(model, demo.velocity), demo.time,
                                            model.params.min_duration, demo_index, demo.pose);
  if (demo.position.rows() == static_cast<Eigen::Index>(demo.size())) {
    for (Segment& s : out) {
      s.start_position = demo.position.row(static_cast<Eigen::Index>(s.begin)).transpose();
    }
  }
  return out;
}

}  // namespace coteach
