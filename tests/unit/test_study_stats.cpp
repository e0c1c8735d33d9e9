// Statistics of the simulated study against textbook examples with published results.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coteach/study/stats.hpp"

using namespace coteach::study;

namespace {
// R's `sleep` data (Cushny & Peebles, Student 1908): extra hours of sleep per drug.
const std::vector<double> kSleep1 = {0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0};
const std::vector<double> kSleep2 = {1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4};
}  // namespace

TEST(StudyStats, SummaryMeanSdMedianQuartiles) {
  const std::vector<double> x = {2, 4, 4, 4, 5, 5, 7, 9};
  const Summary s = summarize(x);
  EXPECT_EQ(s.n, 8u);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.sd, std::sqrt(32.0 / 7.0), 1e-12);  // sample SD
  EXPECT_DOUBLE_EQ(s.median, 4.5);
  EXPECT_DOUBLE_EQ(s.q1, 4.0);  // R quantile type 7
  EXPECT_DOUBLE_EQ(s.q3, 5.5);
}

TEST(StudyStats, OneWayAnovaTextbookExample) {
  // Wikipedia "One-way analysis of variance", worked example: SSB = 84, SSW = 68, F = 9.26 on
  // (2, 15) df. For d1 = 2 the F upper tail is (1 + 2F/d2)^(-d2/2) in closed form.
  const std::vector<std::vector<double>> g = {
      {6, 8, 4, 5, 3, 4}, {8, 12, 9, 11, 6, 8}, {13, 9, 11, 8, 7, 12}};
  const AnovaResult r = one_way_anova(g);
  EXPECT_NEAR(r.f, 42.0 / (68.0 / 15.0), 1e-9);
  EXPECT_DOUBLE_EQ(r.df_between, 2.0);
  EXPECT_DOUBLE_EQ(r.df_within, 15.0);
  EXPECT_NEAR(r.p, std::pow(1.0 + 2.0 * r.f / 15.0, -7.5), 1e-12);
  EXPECT_NEAR(r.p, 0.002398, 1e-6);
  EXPECT_NEAR(r.eta_squared, 84.0 / 152.0, 1e-12);
}

TEST(StudyStats, KruskalWallisHollanderWolfe) {
  // Hollander & Wolfe (1973), p. 116 (R: example(kruskal.test)): H = 0.7714, df = 2, p = 0.68.
  const std::vector<std::vector<double>> g = {
      {2.9, 3.0, 2.5, 2.6, 3.2}, {3.8, 2.7, 4.0, 2.4}, {2.8, 3.4, 3.7, 2.2, 2.0}};
  const KruskalResult r = kruskal_wallis(g);
  EXPECT_NEAR(r.h, 0.771429, 1e-6);
  EXPECT_DOUBLE_EQ(r.df, 2.0);
  EXPECT_NEAR(r.p, std::exp(-r.h / 2.0), 1e-12);  // chi-squared, 2 df
  EXPECT_NEAR(r.p, 0.6800, 1e-4);
}

TEST(StudyStats, KruskalWallisTieCorrection) {
  // By hand: ranks 1.5 1.5 | 3 4; H = 12/20 (9/2 + 49/2) - 15 = 2.4; ties: 1 - 6/60 = 0.9.
  const KruskalResult r = kruskal_wallis({{1, 1}, {2, 3}});
  EXPECT_NEAR(r.h, 2.4 / 0.9, 1e-12);
  EXPECT_NEAR(r.p, std::erfc(std::sqrt(r.h / 2.0)), 1e-12);  // chi-squared, 1 df
}

TEST(StudyStats, WelchTSleepData) {
  // R: t.test(extra ~ group, data = sleep): t = -1.8608, df = 17.776, p-value = 0.07939.
  const WelchResult r = welch_t(kSleep1, kSleep2);
  EXPECT_NEAR(r.t, -1.8608, 1e-4);
  EXPECT_NEAR(r.df, 17.776, 1e-3);
  EXPECT_NEAR(r.p, 0.07939, 1e-5);
  EXPECT_NEAR(r.mean_difference, 0.75 - 2.33, 1e-12);
}

TEST(StudyStats, MannWhitneySleepDataWithTies) {
  // R: wilcox.test(extra ~ group, data = sleep, exact = FALSE) (normal approximation, tie and
  // continuity correction): W = 25.5, p-value = 0.06933.
  const MannWhitneyResult r = mann_whitney(kSleep1, kSleep2);
  EXPECT_DOUBLE_EQ(r.u, 25.5);
  EXPECT_LT(r.z, 0.0);
  EXPECT_NEAR(r.p, 0.06933, 1e-5);
  const MannWhitneyResult swapped = mann_whitney(kSleep2, kSleep1);
  EXPECT_DOUBLE_EQ(swapped.u, 100.0 - 25.5);
  EXPECT_NEAR(swapped.p, r.p, 1e-12);
}

TEST(StudyStats, MidRanks) {
  const std::vector<double> x = {3, 1, 3, 2};
  EXPECT_EQ(mid_ranks(x), (std::vector<double>{3.5, 1.0, 3.5, 2.0}));
}

TEST(StudyStats, HolmStepDown) {
  // sorted 0.01, 0.03, 0.04 -> 3 * 0.01, max(0.03, 2 * 0.03), max(0.06, 1 * 0.04)
  const std::vector<double> p = {0.01, 0.04, 0.03};
  const std::vector<double> h = holm_adjust(p);
  EXPECT_NEAR(h[0], 0.03, 1e-15);
  EXPECT_NEAR(h[1], 0.06, 1e-15);
  EXPECT_NEAR(h[2], 0.06, 1e-15);
  EXPECT_DOUBLE_EQ(holm_adjust(std::vector<double>{0.5, 0.6, 0.9})[0], 1.0);  // capped
}

TEST(StudyStats, DegenerateInputs) {
  EXPECT_THROW(one_way_anova({{1.0, 2.0}}), std::invalid_argument);
  EXPECT_THROW(welch_t(std::vector<double>{1.0}, std::vector<double>{1.0, 2.0}),
               std::invalid_argument);
  const KruskalResult all_equal = kruskal_wallis({{1, 1}, {1, 1}});
  EXPECT_DOUBLE_EQ(all_equal.p, 1.0);
  const AnovaResult no_spread = one_way_anova({{1, 1}, {2, 2}});
  EXPECT_DOUBLE_EQ(no_spread.p, 0.0);
}
