#pragma once
// The fixture of the bench tests: the real service binaries as child processes on a unique
// loopback domain per test, each test in its own directory; this process observes over DDS.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/msg/StatusPubSubTypes.h"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "test_dds_util.hpp"

namespace coteach::test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::Clock;

inline constexpr const char* kPolicyServerExe = COTEACH_POLICY_SERVER_EXE;
inline constexpr const char* kSimExe = COTEACH_SIM_EXE;
inline constexpr const char* kTrainerExe = COTEACH_TRAINER_EXE;
inline constexpr const char* kDisplayExe = COTEACH_DISPLAY_EXE;
inline constexpr const char* kIngestExe = COTEACH_INGEST_EXE;
inline constexpr const char* kSegmenterExe = COTEACH_SEGMENTER_EXE;
inline const fs::path kRobotFile = fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml";

inline double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

class BenchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    clear_dds_environment();
    dir_ = fresh_test_dir();
    fs::create_directories(dir_ / "store");
    robot_ = io::load_robot(kRobotFile);
  }

  void TearDown() override {
    // Children first (their destructors kill what is still running), then the test's own
    // participant; only then is it safe to look for shared-memory leftovers of this domain.
    children_.clear();
    participant_.reset();
    remove_shm_leftovers();
  }

  void remove_shm_leftovers() { test::remove_shm_leftovers(domain_); }

  void open_participant(int domain) {
    domain_ = domain;
    dds::NetworkConfig net;
    net.domain = domain;
    participant_ = std::make_unique<dds::Participant>(net, "bench_test");
  }

  std::string write_config(const std::string& name, const std::string& body) {
    const fs::path p = dir_ / (name + ".yaml");
    std::ofstream(p) << "name: " << name << "\nnetwork: {domain: " << domain_ << "}\n" << body;
    return p.string();
  }

  ChildProcess& launch(const std::string& exe, const std::string& config_path,
                       const std::string& log_name) {
    children_.push_back(std::make_unique<ChildProcess>(
        exe, std::vector<std::string>{"--config", config_path},
        (dir_ / (log_name + ".log")).string()));
    return *children_.back();
  }

  std::string log_of(const std::string& log_name) {
    std::ifstream in(dir_ / (log_name + ".log"));
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  /// A status counter's value, 0 when the service does not report it.
  static std::uint64_t counter(const msg::ServiceStatus& s, const std::string& name) {
    for (const auto& c : s.counters()) {
      if (c.name() == name) return c.value();
    }
    return 0;
  }

  /// The newest status of `name` received so far (older ones queued are discarded), or the next
  /// one within the timeout when none has arrived yet.
  template <class Reader>
  std::optional<msg::ServiceStatus> latest_status(Reader& r, const std::string& name,
                                                  std::chrono::milliseconds timeout) {
    std::optional<msg::ServiceStatus> last;
    while (auto s = r.try_take()) {
      if (s->name() == name) last = s;
    }
    if (last) return last;
    return wait_status(r, name, [](const auto&) { return true; }, timeout);
  }

  /// Waits (bounded) for a status of `name` that satisfies pred.
  template <class Reader, class Pred>
  std::optional<msg::ServiceStatus> wait_status(Reader& r, const std::string& name, Pred pred,
                                                std::chrono::milliseconds timeout) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      auto s = r.take(100ms);
      if (s && s->name() == name && pred(*s)) return s;
    }
    return std::nullopt;
  }

  fs::path dir_;
  int domain_ = 0;
  RobotModel robot_;
  std::unique_ptr<dds::Participant> participant_;
  std::vector<std::unique_ptr<ChildProcess>> children_;
};

/// A simulated dataset in the project's file formats, with its own copy of the robot.
inline void write_sim_dataset(const fs::path& dir, const RobotModel& robot, std::uint64_t seed,
                              int demos = 3) {
  sim::SimOptions opts;
  opts.demos = demos;
  opts.cycles = 2;
  opts.seed = seed;
  fs::create_directories(dir);
  fs::copy_file(kRobotFile, dir / "robot.yaml", fs::copy_options::overwrite_existing);
  sim::write_dataset(dir, sim::simulate_truck_loading(robot, opts), "robot.yaml");
}

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}


}  // namespace coteach::test
