#pragma once
// Shared helpers of the DDS tests: isolation from the environment and unique domains.
#include <cstdlib>

namespace coteach::test {

/// Fast DDS picks these up automatically; a test must not depend on the machine it runs on.
inline void clear_dds_environment() {
  ::unsetenv("ROS_DISCOVERY_SERVER");
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
}

/// Domain ids of the DDS tests; every test has its own, so tests can run in parallel. Ranges
/// (Fast DDS allows 0..232): 171-179 pub/sub, 180-199 service bench tests, 200-209 browser display
/// tests, 210-219 performance bench, 220-229 demo and recovery tests.
enum TestDomain : int {
  kDomainRoundTrip = 171,
  kDomainLatestLateJoin = 172,
  kDomainDeadline = 173,
  kDomainLossless = 174,
  kDomainBenchInstructions = 181,
  kDomainBenchHotSwap = 182,
  kDomainBenchSignals = 183,
  kDomainBenchTrainer = 184,
  kDomainBenchDisplay = 185,
  kDomainBenchPipeline = 186,
  kDomainBenchSegmenter = 187,
  kDomainBenchFollow = 188,
  kDomainBenchStatuses = 189,
};

}  // namespace coteach::test
