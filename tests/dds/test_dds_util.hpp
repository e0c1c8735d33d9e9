#pragma once
// Shared helpers of the DDS tests: isolation from the environment and unique domains.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace coteach::test {

/// Fast DDS picks these up automatically; a test must not depend on the machine it runs on.
inline void clear_dds_environment() {
  ::unsetenv("ROS_DISCOVERY_SERVER");
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");
}

/// A fresh, empty directory for the running test, "<suite>.<test>" below the working directory
/// (the tier's run directory), so a failed test's files and logs stay there to be read.
inline std::filesystem::path fresh_test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::current_path() /
                   (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Removes the shared-memory port files of one domain that a killed process left in /dev/shm.
/// Fast DDS names them by port; the ports of a domain are 7400 + 250 * domain + offsets below
/// 250, so this never touches another test's files. Call only once this domain's processes ended.
inline void remove_shm_leftovers(int domain) {
  const int base = 7400 + 250 * domain;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string n = e.path().filename().string();
    for (const std::string prefix : {"fastrtps_port", "sem.fastrtps_port"}) {
      if (n.rfind(prefix, 0) != 0) continue;
      const int port = std::atoi(n.c_str() + prefix.size());
      if (port >= base && port < base + 250) std::filesystem::remove(e.path(), ec);
    }
  }
}

/// Domain ids of the DDS tests; every test has its own, so tests can run in parallel. Ranges
/// (Fast DDS allows 0..232): 140-159 browser display tests (tests/browser/CMakeLists.txt, one
/// per case), 171-179 pub/sub, 180-199 service bench tests, 200-209 the display tier's DDS tests
/// (208-209 the simulator's joystick topic), 210-219 performance bench, 220-229 demo and
/// recovery tests.
enum TestDomain : int {
  kDomainRoundTrip = 171,
  kDomainLatestLateJoin = 172,
  kDomainDeadline = 173,
  kDomainLossless = 174,
  kDomainServiceLoop = 175,
  kDomainSecurity = 176,  // 176..179
  kDomainWirePolicyServer = 195,
  kDomainWireIngest = 196,
  kDomainWireDisplay = 197,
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
