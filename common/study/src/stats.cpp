#include "coteach/study/stats.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace coteach::study {
namespace {

double mean_of(std::span<const double> x) {
  return x.empty() ? 0.0 : std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
}

double variance_of(std::span<const double> x) {
  if (x.size() < 2) return 0.0;
  const double m = mean_of(x);
  double s = 0.0;
  for (const double v : x) s += (v - m) * (v - m);
  return s / static_cast<double>(x.size() - 1);
}

double quantile_sorted(const std::vector<double>& s, double q) {
  if (s.empty()) return 0.0;
  const double h = (static_cast<double>(s.size()) - 1.0) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, s.size() - 1);
  return s[lo] + (h - static_cast<double>(lo)) * (s[hi] - s[lo]);
}

// Upper tail, exact 0 and 1 kept (complement is accurate for small p).
template <typename Dist>
double upper_tail(const Dist& d, double x) {
  if (!std::isfinite(x)) return x > 0 ? 0.0 : 1.0;
  return boost::math::cdf(boost::math::complement(d, x));
}

void require_groups(const std::vector<std::vector<double>>& groups) {
  if (groups.size() < 2) throw std::invalid_argument("need at least two groups");
  for (const auto& g : groups) {
    if (g.empty()) throw std::invalid_argument("every group needs at least one value");
  }
}

}  // namespace

Summary summarize(std::span<const double> x) {
  Summary s;
  s.n = x.size();
  if (x.empty()) return s;
  std::vector<double> sorted(x.begin(), x.end());
  std::sort(sorted.begin(), sorted.end());
  s.mean = mean_of(x);
  s.sd = std::sqrt(variance_of(x));
  s.median = quantile_sorted(sorted, 0.5);
  s.q1 = quantile_sorted(sorted, 0.25);
  s.q3 = quantile_sorted(sorted, 0.75);
  s.min = sorted.front();
  s.max = sorted.back();
  return s;
}

std::vector<double> mid_ranks(std::span<const double> x) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> rank(x.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && x[order[j + 1]] == x[order[i]]) ++j;
    const double r = 0.5 * (static_cast<double>(i) + static_cast<double>(j)) + 1.0;
    for (std::size_t k = i; k <= j; ++k) rank[order[k]] = r;
    i = j + 1;
  }
  return rank;
}

namespace {
// sum over tie groups of (t^3 - t)
double tie_sum(std::span<const double> x) {
  std::vector<double> s(x.begin(), x.end());
  std::sort(s.begin(), s.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < s.size();) {
    std::size_t j = i;
    while (j + 1 < s.size() && s[j + 1] == s[i]) ++j;
    const double t = static_cast<double>(j - i + 1);
    sum += t * t * t - t;
    i = j + 1;
  }
  return sum;
}
}  // namespace

AnovaResult one_way_anova(const std::vector<std::vector<double>>& groups) {
  require_groups(groups);
  double total = 0.0;
  std::size_t n = 0;
  for (const auto& g : groups) {
    total += std::accumulate(g.begin(), g.end(), 0.0);
    n += g.size();
  }
  const double grand = total / static_cast<double>(n);
  double ss_between = 0.0, ss_within = 0.0;
  for (const auto& g : groups) {
    const double m = mean_of(g);
    ss_between += static_cast<double>(g.size()) * (m - grand) * (m - grand);
    for (const double v : g) ss_within += (v - m) * (v - m);
  }
  AnovaResult r;
  r.df_between = static_cast<double>(groups.size() - 1);
  r.df_within = static_cast<double>(n - groups.size());
  if (r.df_within <= 0) throw std::invalid_argument("ANOVA needs more values than groups");
  const double ss_total = ss_between + ss_within;
  r.eta_squared = ss_total > 0 ? ss_between / ss_total : 0.0;
  if (ss_within <= 0.0) {
    r.f = ss_between > 0 ? HUGE_VAL : 0.0;
    r.p = ss_between > 0 ? 0.0 : 1.0;
    return r;
  }
  r.f = (ss_between / r.df_between) / (ss_within / r.df_within);
  r.p = upper_tail(boost::math::fisher_f_distribution<double>(r.df_between, r.df_within), r.f);
  return r;
}

KruskalResult kruskal_wallis(const std::vector<std::vector<double>>& groups) {
  require_groups(groups);
  std::vector<double> all;
  for (const auto& g : groups) all.insert(all.end(), g.begin(), g.end());
  const std::vector<double> rank = mid_ranks(all);
  const double n = static_cast<double>(all.size());
  double h = 0.0;
  std::size_t offset = 0;
  for (const auto& g : groups) {
    double r = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) r += rank[offset + i];
    offset += g.size();
    h += r * r / static_cast<double>(g.size());
  }
  h = 12.0 / (n * (n + 1.0)) * h - 3.0 * (n + 1.0);
  const double correction = 1.0 - tie_sum(all) / (n * n * n - n);
  KruskalResult k;
  k.df = static_cast<double>(groups.size() - 1);
  if (correction <= 0.0) return k;  // every value equal: no evidence of any difference
  k.h = h / correction;
  k.p = upper_tail(boost::math::chi_squared_distribution<double>(k.df), std::max(k.h, 0.0));
  return k;
}

WelchResult welch_t(std::span<const double> a, std::span<const double> b) {
  if (a.size() < 2 || b.size() < 2) throw std::invalid_argument("Welch t needs n >= 2 per group");
  WelchResult w;
  const double va = variance_of(a) / static_cast<double>(a.size());
  const double vb = variance_of(b) / static_cast<double>(b.size());
  w.mean_difference = mean_of(a) - mean_of(b);
  const double se2 = va + vb;
  if (se2 <= 0.0) {
    w.t = w.mean_difference == 0.0 ? 0.0 : std::copysign(HUGE_VAL, w.mean_difference);
    w.df = static_cast<double>(a.size() + b.size() - 2);
    w.p = w.mean_difference == 0.0 ? 1.0 : 0.0;
    return w;
  }
  w.t = w.mean_difference / std::sqrt(se2);
  w.df =
      se2 * se2 /
      (va * va / static_cast<double>(a.size() - 1) + vb * vb / static_cast<double>(b.size() - 1));
  w.p = std::min(
      1.0, 2.0 * upper_tail(boost::math::students_t_distribution<double>(w.df), std::abs(w.t)));
  return w;
}

MannWhitneyResult mann_whitney(std::span<const double> a, std::span<const double> b) {
  if (a.empty() || b.empty()) throw std::invalid_argument("Mann-Whitney needs both samples");
  std::vector<double> all(a.begin(), a.end());
  all.insert(all.end(), b.begin(), b.end());
  const std::vector<double> rank = mid_ranks(all);
  const double n1 = static_cast<double>(a.size()), n2 = static_cast<double>(b.size());
  const double n = n1 + n2;
  double r1 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) r1 += rank[i];
  MannWhitneyResult m;
  m.u = r1 - n1 * (n1 + 1.0) / 2.0;
  const double mu = n1 * n2 / 2.0;
  const double var = n1 * n2 / 12.0 * ((n + 1.0) - tie_sum(all) / (n * (n - 1.0)));
  if (var <= 0.0) return m;
  const double diff = m.u - mu;
  const double corrected = std::max(std::abs(diff) - 0.5, 0.0);
  m.z = std::copysign(corrected / std::sqrt(var), diff);
  m.p = std::min(1.0, 2.0 * upper_tail(boost::math::normal_distribution<double>(), std::abs(m.z)));
  return m;
}

std::vector<double> holm_adjust(std::span<const double> p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> out(p.size());
  double running = 0.0;
  const double m = static_cast<double>(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const double adj = std::min(1.0, (m - static_cast<double>(i)) * p[order[i]]);
    running = std::max(running, adj);  // step-down: adjusted p-values never decrease
    out[order[i]] = running;
  }
  return out;
}

}  // namespace coteach::study
