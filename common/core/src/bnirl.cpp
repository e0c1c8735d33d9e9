#include "coteach/core/bnirl.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "coteach/core/dpmeans.hpp"

namespace coteach {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Uniform in [0, 1) from the top 53 bits of one raw draw: std::*_distribution are not specified
// bit for bit by the standard, the raw std::mt19937_64 stream is.
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Index k drawn with probability proportional to exp(log_w[k]).
std::size_t draw(const std::vector<double>& log_w, std::mt19937_64& rng,
                 std::vector<double>& scratch) {
  double top = -std::numeric_limits<double>::infinity();
  for (const double w : log_w) top = std::max(top, w);
  scratch.resize(log_w.size());
  double total = 0.0;
  for (std::size_t k = 0; k < log_w.size(); ++k) {
    total += std::exp(log_w[k] - top);
    scratch[k] = total;
  }
  const double u = uniform(rng) * total;
  for (std::size_t k = 0; k < scratch.size(); ++k) {
    if (u < scratch[k]) return k;
  }
  return scratch.size() - 1;
}

double log_sum_exp(const std::vector<double>& v) {
  double top = -std::numeric_limits<double>::infinity();
  for (const double x : v) top = std::max(top, x);
  double sum = 0.0;
  for (const double x : v) sum += std::exp(x - top);
  return top + std::log(sum);
}

// The state-action pairs of one object (one restaurant), in input order. States are scaled
// (pitch times pitch_weight) for the metric; `raw` keeps them unscaled for the Gaussians.
struct ObjectPairs {
  std::vector<std::size_t> input;
  std::vector<ObjectState> raw;     // s_i, object frame, pitch [rad]
  std::vector<ObjectState> state;   // s_i scaled: the candidate subgoal points
  std::vector<ObjectState> target;  // s_i + a_i scaled: where the segment's action took it
  std::vector<double> log_new;      // log of the mean likelihood over the candidates (base)
  double period = 0.0;              // pitch period in the scaled space
  std::vector<double> table;        // every distance(i, c), row-major, when n <= kTableMax

  std::size_t size() const { return input.size(); }
  // ||a_i - a_CL(s_i, g_c)|| with a_CL = g_c - s_i: the proportional controller that reaches
  // candidate c over the segment. Equal to ||target_i - g_c||, pitch wrapped.
  double compute(std::size_t i, std::size_t c) const {
    ObjectState d = target[i] - state[c];
    d[3] = wrap_periodic(d[3], period);
    return d.norm();
  }
  // The same number from the table when there is one (the values are identical either way).
  double distance(std::size_t i, std::size_t c) const {
    return table.empty() ? compute(i, c) : table[i * size() + c];
  }
};

// Objects with at most this many pairs keep their n x n distances (at most 18 MB each).
constexpr std::size_t kTableMax = 1500;

// One object's sampler state: a partition label per pair, a candidate and a size per partition.
struct Chain {
  std::vector<int> z;
  std::vector<std::size_t> point;
  std::vector<std::size_t> count;
};

// Removes pair i from its partition; an emptied partition is dropped (the last takes its label).
void remove_pair(Chain& c, std::size_t i) {
  const auto j = static_cast<std::size_t>(c.z[i]);
  c.z[i] = -1;
  if (--c.count[j] > 0) return;
  const std::size_t last = c.count.size() - 1;
  if (j != last) {
    c.point[j] = c.point[last];
    c.count[j] = c.count[last];
    for (int& label : c.z) {
      if (label == static_cast<int>(last)) label = static_cast<int>(j);
    }
  }
  c.point.pop_back();
  c.count.pop_back();
}

// Candidate drawn from its posterior given the member pairs (uniform base over the candidates).
std::size_t draw_point(const ObjectPairs& p, const std::vector<std::size_t>& members, double alpha,
                       std::mt19937_64& rng, std::vector<double>& log_w,
                       std::vector<double>& scratch) {
  log_w.assign(p.size(), 0.0);
  for (std::size_t c = 0; c < p.size(); ++c) {
    double sum = 0.0;
    for (const std::size_t i : members) sum += p.distance(i, c);
    log_w[c] = -alpha * sum;
  }
  return draw(log_w, rng, scratch);
}

// Gibbs step for every assignment z_i in pair order: P(z_i = j | z_-i, g) is proportional to
// n_j exp(-alpha d(i, g_j)) for an existing partition and to eta_crp times the base-averaged
// likelihood for a new one (exact for the finite base: Neal 2000, algorithm 2), whose point is
// then drawn from its posterior given pair i.
void sweep_assignments(const ObjectPairs& p, Chain& c, const BnirlParams& params,
                       std::mt19937_64& rng, std::vector<double>& log_w,
                       std::vector<double>& scratch) {
  const double log_eta = std::log(params.crp_concentration);
  std::vector<std::size_t> single(1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    remove_pair(c, i);
    const std::size_t k = c.count.size();
    log_w.resize(k + 1);
    for (std::size_t j = 0; j < k; ++j) {
      log_w[j] = std::log(static_cast<double>(c.count[j])) -
                 params.alpha * p.distance(i, c.point[j]);
    }
    log_w[k] = log_eta + p.log_new[i];
    const std::size_t pick = draw(log_w, rng, scratch);
    if (pick == k) {
      single[0] = i;
      c.point.push_back(draw_point(p, single, params.alpha, rng, log_w, scratch));
      c.count.push_back(0);
    }
    c.z[i] = static_cast<int>(pick);
    ++c.count[pick];
  }
}

// Gibbs step for every partition's subgoal point given its members, in partition order.
void resample_points(const ObjectPairs& p, Chain& c, double alpha, std::mt19937_64& rng,
                     std::vector<double>& log_w, std::vector<double>& scratch) {
  std::vector<std::vector<std::size_t>> members(c.count.size());
  for (std::size_t i = 0; i < p.size(); ++i) members[static_cast<std::size_t>(c.z[i])].push_back(i);
  for (std::size_t j = 0; j < members.size(); ++j) {
    c.point[j] = draw_point(p, members[j], alpha, rng, log_w, scratch);
  }
}

// log P(z) P(g) P(a | s, z, g) of one object's sample: the CRP (Ewens) prior, the uniform base
// over the M candidates per partition, and the likelihood with its normaliser: in the 4-D scaled
// action space, the integral of exp(-alpha ||x||) is 12 pi^2 / alpha^4.
double log_posterior(const ObjectPairs& p, const Chain& c, const BnirlParams& params) {
  const double eta = params.crp_concentration;
  const auto n = static_cast<double>(p.size());
  const auto k = static_cast<double>(c.count.size());
  double lp = k * std::log(eta) + std::lgamma(eta) - std::lgamma(n + eta);
  for (const std::size_t m : c.count) lp += std::lgamma(static_cast<double>(m));
  lp -= k * std::log(n);
  const double log_norm =
      std::log(12.0 * std::numbers::pi * std::numbers::pi) - 4.0 * std::log(params.alpha);
  for (std::size_t i = 0; i < p.size(); ++i) {
    lp -= params.alpha * p.distance(i, c.point[static_cast<std::size_t>(c.z[i])]) + log_norm;
  }
  return lp;
}

void check_params(const BnirlParams& params, const DpmirlParams& space) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (!(params.alpha > 0.0) || !std::isfinite(params.alpha)) {
    fail("bnirl.alpha must be finite and > 0, got " + std::to_string(params.alpha));
  }
  if (!(params.crp_concentration > 0.0) || !std::isfinite(params.crp_concentration)) {
    fail("bnirl.crp_concentration must be finite and > 0, got " +
         std::to_string(params.crp_concentration));
  }
  if (params.iterations < 1) {
    fail("bnirl.iterations must be >= 1, got " + std::to_string(params.iterations));
  }
  if (params.burn_in < 0 || params.burn_in >= params.iterations) {
    fail("bnirl.burn_in must be in [0, bnirl.iterations), got " + std::to_string(params.burn_in));
  }
  if (!(space.pitch_weight > 0.0) || !std::isfinite(space.pitch_weight)) {
    fail("pitch_weight must be finite and > 0, got " + std::to_string(space.pitch_weight));
  }
}

// The pairs per nearest object, in that object's radial frame (as DPMIRL), with the base's
// log-averaged likelihood of every pair precomputed (it does not change while sampling).
std::vector<ObjectPairs> object_pairs(std::span<const BnirlInput> inputs, std::size_t object_count,
                                      const BnirlParams& params, const DpmirlParams& space) {
  std::vector<ObjectPairs> out(object_count);
  for (ObjectPairs& p : out) p.period = kTwoPi * space.pitch_weight;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const BnirlInput& in = inputs[i];
    if (in.objects.size() != object_count) {
      throw std::invalid_argument("BNIRL input has a task configuration with " +
                                  std::to_string(in.objects.size()) + " objects, expected " +
                                  std::to_string(object_count));
    }
    const std::size_t o = nearest_object(in.start_pose, in.objects);
    const Eigen::Vector3d& centre = in.objects[o].position;
    const ObjectState s = to_object_frame(in.start_pose, centre);
    ObjectState a = to_object_frame(in.end_pose, centre) - s;  // the action: the motion
    a[3] = wrap_periodic(a[3], kTwoPi);
    ObjectState scaled = s;
    scaled[3] *= space.pitch_weight;
    a[3] *= space.pitch_weight;
    ObjectPairs& p = out[o];
    p.input.push_back(i);
    p.raw.push_back(s);
    p.state.push_back(scaled);
    p.target.push_back(scaled + a);
  }
  std::vector<double> v;
  for (ObjectPairs& p : out) {
    if (p.size() <= kTableMax) {
      p.table.resize(p.size() * p.size());
      for (std::size_t i = 0; i < p.size(); ++i) {
        for (std::size_t c = 0; c < p.size(); ++c) p.table[i * p.size() + c] = p.compute(i, c);
      }
    }
    const double log_m = std::log(static_cast<double>(p.size()));
    p.log_new.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      v.resize(p.size());
      for (std::size_t c = 0; c < p.size(); ++c) v[c] = -params.alpha * p.distance(i, c);
      p.log_new[i] = log_sum_exp(v) - log_m;
    }
  }
  return out;
}

}  // namespace

namespace {

// One partition's Gaussian from its members' unscaled start states, exactly as DPMIRL fits a
// cluster: the mean (pitch: the circular mean), the maximum-likelihood covariance (pitch
// deviations wrapped), plus the covariance floor.
Subgoal fit_subgoal(const ObjectPairs& p, const std::vector<std::size_t>& members,
                    std::size_t object, const DpmirlParams& space) {
  Subgoal g;
  g.object = object;
  g.members = members.size();
  g.mean.setZero();
  g.covariance.setZero();
  std::vector<double> pitches;
  for (const std::size_t i : members) {
    g.mean += p.raw[i];
    pitches.push_back(p.raw[i][3]);
  }
  g.mean /= static_cast<double>(g.members);
  g.mean[3] = periodic_mean(pitches, kTwoPi);
  for (const std::size_t i : members) {
    ObjectState d = p.raw[i] - g.mean;
    d[3] = wrap_periodic(d[3], kTwoPi);
    g.covariance += d * d.transpose();
  }
  g.covariance /= static_cast<double>(g.members);
  g.covariance += space.covariance_floor.asDiagonal();
  return g;
}

// Appends one object's subgoals (its partitions in the order of their first member) and writes
// its pairs' assignments.
void append_subgoals(const ObjectPairs& p, const Chain& c, std::size_t object,
                     const DpmirlParams& space, BnirlResult& out) {
  const std::size_t first = out.subgoals.size();
  std::vector<int> order(c.count.size(), -1);  // partition -> index among this object's subgoals
  std::vector<std::vector<std::size_t>> members;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto j = static_cast<std::size_t>(c.z[i]);
    if (order[j] < 0) {
      order[j] = static_cast<int>(members.size());
      members.emplace_back();
      ObjectState point = p.state[c.point[j]];
      point[3] /= space.pitch_weight;
      out.points.push_back(point);
      out.point_input.push_back(p.input[c.point[j]]);
    }
    members[static_cast<std::size_t>(order[j])].push_back(i);
    out.assignment[p.input[i]] = static_cast<int>(first) + order[j];
  }
  for (const auto& m : members) out.subgoals.push_back(fit_subgoal(p, m, object, space));
}

// First sweep (1-based) at least one standard deviation below the post-burn-in mean.
int converged_sweep(const std::vector<double>& lp, int burn_in) {
  const auto begin = static_cast<std::size_t>(burn_in);
  const auto n = static_cast<double>(lp.size() - begin);
  double mean = 0.0, var = 0.0;
  for (std::size_t t = begin; t < lp.size(); ++t) mean += lp[t];
  mean /= n;
  for (std::size_t t = begin; t < lp.size(); ++t) var += (lp[t] - mean) * (lp[t] - mean);
  const double band = mean - std::sqrt(var / n);
  for (std::size_t t = 0; t < lp.size(); ++t) {
    if (lp[t] >= band) return static_cast<int>(t) + 1;
  }
  return static_cast<int>(lp.size());
}

}  // namespace

BnirlResult bnirl(std::span<const BnirlInput> inputs, std::size_t object_count,
                  const BnirlParams& params, const DpmirlParams& space) {
  if (object_count == 0) throw std::invalid_argument("BNIRL needs at least one task object");
  check_params(params, space);
  const std::vector<ObjectPairs> pairs = object_pairs(inputs, object_count, params, space);
  std::mt19937_64 rng(params.seed);
  std::vector<double> log_w, scratch;
  // Start: every pair of an object in one partition, its point drawn given all of them.
  std::vector<Chain> chains(object_count);
  for (std::size_t o = 0; o < object_count; ++o) {
    const ObjectPairs& p = pairs[o];
    if (p.size() == 0) continue;
    chains[o].z.assign(p.size(), 0);
    chains[o].count = {p.size()};
    std::vector<std::size_t> all(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) all[i] = i;
    chains[o].point = {draw_point(p, all, params.alpha, rng, log_w, scratch)};
  }
  BnirlResult out;
  std::vector<Chain> best = chains;
  double best_lp = -std::numeric_limits<double>::infinity();
  for (int t = 1; t <= params.iterations; ++t) {
    double lp = 0.0;
    std::size_t k = 0;
    for (std::size_t o = 0; o < object_count; ++o) {
      if (pairs[o].size() == 0) continue;
      sweep_assignments(pairs[o], chains[o], params, rng, log_w, scratch);
      resample_points(pairs[o], chains[o], params.alpha, rng, log_w, scratch);
      lp += log_posterior(pairs[o], chains[o], params);
      k += chains[o].count.size();
    }
    out.log_posterior.push_back(lp);
    out.partitions.push_back(k);
    // The maximum a-posteriori sample after burn-in (the first on ties).
    if (t > params.burn_in && lp > best_lp) {
      best_lp = lp;
      best = chains;
      out.map_iteration = t;
    }
  }
  out.converged_iteration = converged_sweep(out.log_posterior, params.burn_in);
  out.assignment.assign(inputs.size(), -1);
  for (std::size_t o = 0; o < object_count; ++o) {
    if (pairs[o].size() > 0) append_subgoals(pairs[o], best[o], o, space, out);
  }
  return out;
}

}  // namespace coteach
