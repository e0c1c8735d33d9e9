#pragma once
// Group comparisons for the simulated study: one-way ANOVA, Kruskal-Wallis, Welch t,
// Mann-Whitney U and the Holm correction. p-values come from Boost.Math distributions.
#include <cstddef>
#include <span>
#include <vector>

namespace coteach::study {

struct Summary {
  std::size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< sample standard deviation (n - 1); 0 for n < 2
  double median = 0.0;
  double q1 = 0.0;  ///< quartiles by linear interpolation (type 7, as R and gnuplot)
  double q3 = 0.0;
  double min = 0.0;
  double max = 0.0;
};
Summary summarize(std::span<const double> x);

/// One-way ANOVA: F = MS_between / MS_within with (k - 1, N - k) degrees of freedom.
struct AnovaResult {
  double f = 0.0;
  double df_between = 0.0;
  double df_within = 0.0;
  double p = 1.0;
  double eta_squared = 0.0;  ///< SS_between / SS_total (effect size)
};
AnovaResult one_way_anova(const std::vector<std::vector<double>>& groups);

/// Kruskal-Wallis H on mid-ranks with the tie correction H / (1 - sum(t^3 - t) / (N^3 - N)),
/// p from chi-squared with k - 1 degrees of freedom.
struct KruskalResult {
  double h = 0.0;
  double df = 0.0;
  double p = 1.0;
};
KruskalResult kruskal_wallis(const std::vector<std::vector<double>>& groups);

/// Welch's unequal-variance t test (two-sided), Welch-Satterthwaite degrees of freedom.
struct WelchResult {
  double t = 0.0;
  double df = 0.0;
  double p = 1.0;
  double mean_difference = 0.0;  ///< mean(a) - mean(b)
};
WelchResult welch_t(std::span<const double> a, std::span<const double> b);

/// Mann-Whitney U (two-sided): U of sample a, normal approximation with the tie-corrected
/// variance and a continuity correction of 0.5.
struct MannWhitneyResult {
  double u = 0.0;  ///< U statistic of a (number of pairs a > b, ties counted 1/2)
  double z = 0.0;
  double p = 1.0;
};
MannWhitneyResult mann_whitney(std::span<const double> a, std::span<const double> b);

/// Holm step-down adjusted p-values (same order as the input), each capped at 1.
std::vector<double> holm_adjust(std::span<const double> p);

/// Mid-ranks (1-based, ties get their average rank) of x.
std::vector<double> mid_ranks(std::span<const double> x);

}  // namespace coteach::study
