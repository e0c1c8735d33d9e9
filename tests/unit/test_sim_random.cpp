// Portable random numbers: the same seed gives the same stream on every platform.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "coteach/sim/random.hpp"

namespace coteach::sim {
namespace {

TEST(SimRandom, EngineIsTheStandardMersenneTwister) {
  // The standard fixes the 10000th output of a default-seeded mt19937_64.
  Rng rng(5489u);
  std::uint64_t x = 0;
  for (int i = 0; i < 10000; ++i) x = rng.next();
  EXPECT_EQ(x, 9981545732273789042ull);
}

TEST(SimRandom, UniformUsesTheTop53Bits) {
  Rng a(42);
  std::mt19937_64 raw(42);
  for (int i = 0; i < 1000; ++i) {
    const double u = a.uniform();
    EXPECT_EQ(u, static_cast<double>(raw() >> 11) * 0x1.0p-53);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(SimRandom, NormalHasUnitMomentsAndIsReproducible) {
  Rng a(7), b(7);
  double sum = 0.0, sum2 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a.normal();
    ASSERT_EQ(x, b.normal());
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

TEST(SimRandom, BelowIsUniformAndInRange) {
  Rng rng(3);
  int counts[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 50000; ++i) {
    const auto k = rng.below(5);
    ASSERT_LT(k, 5u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(SimRandom, DerivedSeedsAreDistinct) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t s = 0; s < 4; ++s) {
    for (std::uint64_t i = 0; i < 50; ++i) {
      for (std::uint64_t k = 0; k < 4; ++k) seeds.insert(derive_seed(s, i, k));
    }
  }
  EXPECT_EQ(seeds.size(), 4u * 50u * 4u);
  // The three arguments play different roles: exchanging any two gives another seed (a plain
  // sum or xor of them would not).
  const std::uint64_t s = derive_seed(1, 2, 3);
  EXPECT_NE(s, derive_seed(2, 1, 3));
  EXPECT_NE(s, derive_seed(1, 3, 2));
  EXPECT_NE(s, derive_seed(3, 2, 1));
}

}  // namespace
}  // namespace coteach::sim
