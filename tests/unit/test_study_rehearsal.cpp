// `coteach rehearse` in core: the pure follower of the screen in the simulated plant.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "coteach/core/policy.hpp"
#include "coteach/sim/world.hpp"
#include "coteach/study/rehearsal.hpp"

using namespace coteach;
using namespace coteach::study;

namespace {

PrimitiveCode code(const char* s) { return primitive_from_string(s, 2); }

InstructionPolicy trained(const sim::World& world) {
  sim::SimOptions options;  // 6 demos of 5 cycles, seed 1: what `coteach simulate` makes
  std::vector<Demonstration> demos;
  for (const auto& d : world.simulate(options).demos) demos.push_back(d.demo);
  return train_policy(world.robot, demos, PolicyParams{});
}

std::vector<Demonstration> expert_demos(const sim::World& world) {
  std::vector<Demonstration> demos;
  for (const auto& d : world.simulate(sim::SimOptions{}).demos) demos.push_back(d.demo);
  return demos;
}

TEST(Reversals, CountsOnlyABAWithinTheWindow) {
  const std::vector<std::pair<double, PrimitiveCode>> changes = {
      {1.0, code("12")},  // A -> B
      {1.3, code("21")},  // B -> A after 0.3 s: a reversal
      {2.0, code("12")},  // A -> B after 0.7 s: not one
      {3.0, code("23")},  // B -> C
      {3.2, code("12")},  // C -> B after 0.2 s: a reversal (back to what came before C)
  };
  EXPECT_EQ(count_reversals(code("21"), changes, 0.5), 2u);
  EXPECT_EQ(count_reversals(code("21"), changes, 0.25), 1u);
  EXPECT_EQ(count_reversals(code("21"), {}, 0.5), 0u);
}

// The follower of the screen loads the truck in novel placements, at expert pace, without
// spilling, reversals or stand-stills longer than the experts' holds (the targets, on a
// small sample; the 100-placement figures are in docs/performance.md).
TEST(Rehearsal, FollowingTheScreenLoadsTheTruck) {
  const sim::World& world = sim::world("excavator");
  const InstructionPolicy policy = trained(world);
  const double expert = demo_cycle_time(world, expert_demos(world), "iso");
  ASSERT_GT(expert, 5.0);
  ASSERT_LT(expert, 30.0);
  for (const double reaction : {0.04, 0.32}) {
    SCOPED_TRACE("reaction " + std::to_string(reaction));
    RehearsalConfig config;
    config.placements = 12;
    config.reaction = reaction;
    config.seed = 5;
    const RehearsalResult r = rehearse(policy, world, config, expert);
    EXPECT_GE(r.completion, 0.95);
    EXPECT_LE(r.cycle_ratio, 1.3);
    EXPECT_LE(r.spills_per_load, 0.05);
    EXPECT_LE(r.reversals_per_minute, 1.0);
    EXPECT_LE(r.longest_still, r.longest_expert_hold);
    EXPECT_EQ(r.dumps, r.cycles_done);
  }
}

TEST(Rehearsal, SameSeedSameResultOtherSeedOtherPlacements) {
  const sim::World& world = sim::world("excavator");
  const InstructionPolicy policy = trained(world);
  RehearsalConfig config;
  config.placements = 3;
  const RehearsalResult a = rehearse(policy, world, config, 10.0);
  const RehearsalResult b = rehearse(policy, world, config, 10.0);
  ASSERT_EQ(a.placements.size(), b.placements.size());
  for (std::size_t p = 0; p < a.placements.size(); ++p) {
    EXPECT_EQ(a.placements[p].duration, b.placements[p].duration);
    EXPECT_EQ(a.placements[p].changes, b.placements[p].changes);
  }
  config.seed = 2;
  const RehearsalResult c = rehearse(policy, world, config, 10.0);
  EXPECT_NE(a.simulated_time, c.simulated_time);
}

TEST(Rehearsal, RejectsEmptyRuns) {
  const sim::World& world = sim::world("excavator");
  const InstructionPolicy policy = trained(world);
  RehearsalConfig config;
  config.placements = 0;
  EXPECT_THROW(rehearse(policy, world, config, 10.0), std::invalid_argument);
  config.placements = 1;
  config.cycles = 0;
  EXPECT_THROW(rehearse(policy, world, config, 10.0), std::invalid_argument);
}

// The experts' reference cycle is judged by the world's own rules on the recorded joints: the
// cycles add up to the time from each demo's start to its last dump, which the ground truth
// places between the start of the last cycle's "dump" phase and the start of its "raise".
TEST(Rehearsal, ExpertCycleComesFromTheDemonstrations) {
  const sim::World& world = sim::world("excavator");
  sim::SimOptions options;
  options.demos = 2;
  options.cycles = 3;
  const sim::SimulatedDataset ds = world.simulate(options);
  const auto phase = [&](const char* name) {
    return static_cast<int>(std::find(ds.phase_names.begin(), ds.phase_names.end(), name) -
                            ds.phase_names.begin());
  };
  std::vector<Demonstration> demos;
  double lower = 0.0, upper = 0.0;
  for (const auto& d : ds.demos) {
    demos.push_back(d.demo);
    for (const sim::PhaseStart& p : d.phase_starts) {
      if (p.cycle != options.cycles - 1) continue;
      if (p.phase == phase("dump")) lower += d.demo.time[p.sample] - d.demo.time.front();
      if (p.phase == phase("raise")) upper += d.demo.time[p.sample] - d.demo.time.front();
    }
  }
  ASSERT_GT(lower, 0.0);
  const double cycle = demo_cycle_time(world, demos, "iso");
  EXPECT_GE(cycle * 6.0, lower);
  EXPECT_LE(cycle * 6.0, upper);
}

// The experts' own spills are judged by the same rules as the follower's: the same recorded
// cycle, with the truck moved 0.2 m further out along its radial axis, releases the load short
// of the bed. That is a spill, and the cycle has no dump to end it.
TEST(Rehearsal, ExpertsSpillsAreJudgedByTheWorldsRules) {
  const sim::World& world = sim::world("excavator");
  sim::SimOptions options;
  options.demos = 1;
  options.cycles = 1;
  std::vector<Demonstration> demos = {world.simulate(options).demos.front().demo};
  const DemoReference as_recorded = judge_demos(world, demos, "iso");
  ASSERT_EQ(as_recorded.pickups, 1u);
  ASSERT_EQ(as_recorded.dumps, 1u);
  EXPECT_EQ(as_recorded.spills, 0u);
  EXPECT_DOUBLE_EQ(as_recorded.spills_per_load, 0.0);
  EXPECT_GT(as_recorded.cycle_time, 0.0);
  for (TaskObject& o : demos.front().objects) {
    if (o.name != "truck") continue;
    const double r = o.position.head<2>().norm();
    o.position.head<2>() *= (r + 0.2) / r;
  }
  const DemoReference moved = judge_demos(world, demos, "iso");
  EXPECT_EQ(moved.pickups, 1u);
  EXPECT_EQ(moved.dumps, 0u);
  EXPECT_EQ(moved.spills, 1u);
  EXPECT_DOUBLE_EQ(moved.spills_per_load, 1.0);
  EXPECT_TRUE(std::isnan(moved.cycle_time));
}

}  // namespace

// The phase in words comes from the plan's objects (Instruction::from_object and the target's
// object, docs/algorithms.md "Phase"): where the plant picks a load up, the screen says "at
// pile"; where it dumps, "at truck", in both worlds. Nothing in the rule knows either object.
TEST(Rehearsal, PhaseNamesTheObjectWhereThePlantWorks) {
  for (const char* name : {"excavator", "backhoe"}) {
    SCOPED_TRACE(name);
    const sim::World& world = sim::world(name);
    const InstructionPolicy policy = trained(world);
    const auto index_of = [&](const std::string& object) {
      const auto& n = policy.object_names;
      return static_cast<std::size_t>(std::find(n.begin(), n.end(), object) - n.begin());
    };
    const std::size_t pile = index_of("pile"), truck = index_of("truck");
    ASSERT_LT(pile, policy.object_names.size());
    ASSERT_LT(truck, policy.object_names.size());
    RehearsalConfig config;
    config.placements = 6;
    config.seed = 5;
    std::size_t pickups = 0, dumps = 0, pickups_at_pile = 0, dumps_at_truck = 0;
    rehearse(policy, world, config, 0.0, {}, [&](const RehearsalSample& s) {
      const Instruction& in = *s.instruction;
      const bool at = in.from_object == in.target.object;
      if (s.event == sim::PlantEvent::kPickup) {
        ++pickups;
        pickups_at_pile += at && in.from_object == pile;
      } else if (s.event == sim::PlantEvent::kDump) {
        ++dumps;
        dumps_at_truck += at && in.from_object == truck;
      }
    });
    ASSERT_GE(pickups, 12u);
    ASSERT_GE(dumps, 12u);
    EXPECT_GE(pickups_at_pile, pickups * 9 / 10) << pickups_at_pile << " of " << pickups;
    EXPECT_GE(dumps_at_truck, dumps * 9 / 10) << dumps_at_truck << " of " << dumps;
  }
}
