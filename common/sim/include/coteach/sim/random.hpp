#pragma once
// Portable random numbers for the simulator. std::mt19937_64 is fully specified by the standard,
// but the std::*_distribution classes are not, so the same seed would give different data with
// different standard libraries. All distributions here are built from raw 64-bit draws.
#include <cstdint>
#include <random>

namespace coteach::sim {

/// SplitMix64 finaliser: a bijective 64-bit mixer, used to derive independent seeds.
std::uint64_t mix_seed(std::uint64_t x);

/// Seed for one independent stream: depends only on (seed, index, stream), so e.g. demo i's data
/// does not change when more demos are simulated.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t index, std::uint64_t stream);

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t next() { return engine_(); }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal by Box-Muller (one value per two uniform draws; no cached spare, so the
  /// stream position never depends on earlier calls' parity).
  double normal();
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
  /// True with probability p.
  bool bernoulli(double p) { return uniform() < p; }
  /// Uniform integer in [0, n), n > 0 (rejection sampling, no modulo bias).
  std::uint64_t below(std::uint64_t n);

 private:
  std::mt19937_64 engine_;
};

}  // namespace coteach::sim
