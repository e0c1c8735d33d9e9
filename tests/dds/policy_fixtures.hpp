#pragma once
// Policies trained in-process on simulated truck loading, for the policy-server tests.
#include <string>

#include "coteach/core/policy.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::test {

struct TrainedPolicy {
  sim::SimulatedDataset data;
  InstructionPolicy policy;
  std::string text;  ///< policy file text (io::policy_to_yaml)
};

/// Small but real: a few demos of a few cycles, different content per seed.
inline TrainedPolicy train_test_policy(const RobotModel& robot, std::uint64_t seed,
                                       std::size_t demos = 3, std::size_t cycles = 2) {
  TrainedPolicy t;
  sim::SimOptions opts;
  opts.demos = demos;
  opts.cycles = cycles;
  opts.seed = seed;
  t.data = sim::excavator_geometry(robot) ? sim::simulate_truck_loading(robot, opts)
                                          : sim::simulate_generic(robot, opts);
  std::vector<Demonstration> ds;
  for (const auto& d : t.data.demos) ds.push_back(d.demo);
  t.policy = train_policy(robot, ds, PolicyParams{});
  t.policy.robot_hash = io::robot_hash(robot);
  t.text = io::policy_to_yaml(t.policy);
  return t;
}

}  // namespace coteach::test
