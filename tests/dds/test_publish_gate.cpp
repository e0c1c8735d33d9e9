// The trainer's publish gate without DDS: a policy that teaches the task passes, policies that
// cannot teach it fail with the threshold and the measured figure, robots that do not fit the
// world fail with a reason (no exception), and the `publish_gate` section parses strictly.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "coteach/app/config.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/world.hpp"
#include "publish_gate.hpp"
#include "trainer_node.hpp"

namespace coteach::trainer {
namespace {

/// The excavator world's default expert (what `coteach simulate` writes with its defaults:
/// 6 demos of 5 cycles, seed 1), trained with params.
InstructionPolicy train_on_default_expert(const PolicyParams& params = {}) {
  const sim::World& w = sim::world("excavator");
  std::vector<Demonstration> demos;
  for (const auto& d : w.simulate(sim::SimOptions{}).demos) demos.push_back(d.demo);
  InstructionPolicy p = train_policy(w.robot, demos, params);
  p.robot_hash = io::robot_hash(w.robot);
  return p;
}

const InstructionPolicy& good_policy() {
  static const InstructionPolicy p = train_on_default_expert();
  return p;
}

void print(const char* what, const GateResult& r) {
  std::printf("%s: %s: %s\n", what, r.figures_text().c_str(),
              r.passed ? "passed" : r.reason_text().c_str());
}

bool has_reason(const GateResult& r, const std::string& start) {
  for (const auto& s : r.reasons) {
    if (s.rfind(start, 0) == 0) return true;
  }
  return false;
}

TEST(PublishGate, PolicyTrainedOnTheExpertsPasses) {
  PublishGate gate{PublishGateConfig{}};
  const sim::World& w = sim::world("excavator");
  const GateResult r = gate.evaluate(good_policy(), &w.robot);
  print("default-trained policy", r);
  EXPECT_TRUE(r.passed) << r.reason_text();
  EXPECT_TRUE(r.rehearsed);
  EXPECT_EQ(r.figures.placements, 20u);
  EXPECT_EQ(r.figures.cycles_asked, 60u);
  EXPECT_GE(r.figures.completion, 0.9);
  EXPECT_GT(r.figures.expert_cycle_time, 0.0);
  // Without a description: the policy's robot hash names the world's robot.
  const GateResult again = gate.evaluate(good_policy(), nullptr);
  EXPECT_TRUE(again.passed) << again.reason_text();
  EXPECT_EQ(again.figures.cycles_done, r.figures.cycles_done);  // deterministic
}

// A subgoal counts as reached only inside an absurd radius: the instructions never move on from
// the first target, so the follower never loads the truck.
TEST(PublishGate, PolicyThatNeverArrivesIsHeldBackForCompletion) {
  PolicyParams params;
  params.guidance.arrive_mahalanobis2 = 1e6;
  const InstructionPolicy broken = train_on_default_expert(params);
  PublishGate gate{PublishGateConfig{}};
  const GateResult r = gate.evaluate(broken, &sim::world("excavator").robot);
  print("arrive_mahalanobis2 1e6", r);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(r.rehearsed);
  ASSERT_FALSE(r.reasons.empty());
  EXPECT_TRUE(has_reason(r, "completion 0.")) << r.reason_text();
  EXPECT_NE(r.reason_text().find("< 0.9"), std::string::npos) << r.reason_text();
  EXPECT_TRUE(has_reason(r, "cycle ratio unmeasured: no cycle completed")) << r.reason_text();
}

// One demonstration of a single cycle is too few to learn where the load tips: the follower
// spills 0.70 of its loads at the gate's defaults (and completes 36 of 60 cycles). (Two cycles
// of this expert were too few before the openings of docs/algorithms.md §4: 0.143 spills per
// load; with them 0.091, under the gate's 0.1.)
TEST(PublishGate, PolicyFromTooFewDemosIsHeldBackForSpills) {
  const sim::World& w = sim::world("excavator");
  sim::SimOptions o;
  o.demos = 1;
  o.cycles = 1;
  o.seed = 74;
  std::vector<Demonstration> demos;
  for (const auto& d : w.simulate(o).demos) demos.push_back(d.demo);
  InstructionPolicy weak = train_policy(w.robot, demos, PolicyParams{});
  weak.robot_hash = io::robot_hash(w.robot);
  PublishGate gate{PublishGateConfig{}};
  const GateResult r = gate.evaluate(weak, &w.robot);
  print("1 demo of 1 cycle", r);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(has_reason(r, "spills per load ")) << r.reason_text();
  EXPECT_NE(r.reason_text().find(" > 0.1"), std::string::npos) << r.reason_text();
}

// Each threshold names itself and the measured figure; the good policy fails thresholds set
// beyond what it achieves.
TEST(PublishGate, EachThresholdReportsItsFigure) {
  PublishGateConfig c;
  c.placements = 5;
  c.completion = 1.0;
  c.max_cycle_ratio = 0.01;
  c.max_spills_per_load = 0.0;
  c.max_reversals_per_minute = 0.0;
  PublishGate gate{c};
  const GateResult r = gate.evaluate(good_policy(), &sim::world("excavator").robot);
  print("strict thresholds", r);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(has_reason(r, "cycle ratio ")) << r.reason_text();
  EXPECT_NE(r.reason_text().find(" > 0.01"), std::string::npos) << r.reason_text();
  if (r.figures.completion < 1.0) {
    EXPECT_TRUE(has_reason(r, "completion ")) << r.reason_text();
  }
  if (r.figures.spills > 0) {
    EXPECT_TRUE(has_reason(r, "spills per load ")) << r.reason_text();
  }
}

TEST(PublishGate, RobotOfAnotherWorldFailsWithAReason) {
  PublishGateConfig c;
  c.world = "backhoe";
  c.placements = 2;
  PublishGate gate{c};
  const GateResult r = gate.evaluate(good_policy(), &sim::world("excavator").robot);
  EXPECT_FALSE(r.passed);
  EXPECT_FALSE(r.rehearsed);
  ASSERT_EQ(r.reasons.size(), 1u);
  EXPECT_NE(r.reasons[0].find("does not fit world 'backhoe'"), std::string::npos)
      << r.reasons[0];
  // Without a description and not the world's robot: nothing to rehearse on.
  const GateResult unknown = gate.evaluate(good_policy(), nullptr);
  EXPECT_FALSE(unknown.passed);
  EXPECT_NE(unknown.reason_text().find("description is unknown"), std::string::npos)
      << unknown.reason_text();
}

TEST(PublishGate, DescriptionThatDoesNotMatchThePolicyFails) {
  PublishGate gate{PublishGateConfig{}};
  const RobotModel other = sim::world("backhoe").robot;
  const GateResult r = gate.evaluate(good_policy(), &other);
  EXPECT_FALSE(r.passed);
  EXPECT_NE(r.reason_text().find("another robot description"), std::string::npos)
      << r.reason_text();
}

TEST(PublishGate, DisabledPassesWithoutRehearsing) {
  PublishGateConfig c;
  c.enabled = false;
  PublishGate gate{c};
  InstructionPolicy broken = good_policy();
  broken.edges.clear();
  const GateResult r = gate.evaluate(broken, nullptr);
  EXPECT_TRUE(r.passed);
  EXPECT_FALSE(r.rehearsed);
}

TEST(PublishGate, StopRequestEndsTheRehearsal) {
  PublishGate gate{PublishGateConfig{}};
  int asked = 0;
  EXPECT_THROW(gate.evaluate(good_policy(), nullptr, [&] { return ++asked >= 2; }), GateStopped);
  EXPECT_EQ(asked, 2);
}

// --- configuration ---------------------------------------------------------------------------

PublishGateConfig parse(const std::string& text) {
  app::ConfigMap m = app::ConfigMap::from_text(text, "trainer.yaml");
  PublishGateConfig c;
  read_publish_gate(m.child("publish_gate"), c);
  m.finish();
  return c;
}

void expect_rejected(const std::string& text, int line, const std::string& field) {
  try {
    parse(text);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "trainer.yaml") << text;
    EXPECT_EQ(e.line(), line) << text << ": " << e.what();
    EXPECT_EQ(e.field(), field) << text << ": " << e.what();
  }
}

TEST(PublishGateConfig, DefaultsWhenAbsent) {
  const PublishGateConfig c = parse("");
  EXPECT_TRUE(c.enabled);
  EXPECT_EQ(c.world, "excavator");
  EXPECT_EQ(c.placements, 20);
  EXPECT_EQ(c.cycles, 3);
  EXPECT_DOUBLE_EQ(c.reaction, 0.04);
  EXPECT_EQ(c.seed, 1u);
  EXPECT_DOUBLE_EQ(c.completion, 0.9);
  EXPECT_DOUBLE_EQ(c.max_cycle_ratio, 1.5);
  EXPECT_DOUBLE_EQ(c.max_spills_per_load, 0.1);
  EXPECT_DOUBLE_EQ(c.max_reversals_per_minute, 1.0);
}

TEST(PublishGateConfig, ReadsEveryKey) {
  const PublishGateConfig c = parse(
      "publish_gate:\n  enabled: false\n  world: backhoe\n  placements: 7\n  cycles: 2\n"
      "  reaction: 0.1\n  seed: 42\n  completion: 0.5\n  max_cycle_ratio: 2.5\n"
      "  max_spills_per_load: 0.2\n  max_reversals_per_minute: 3\n");
  EXPECT_FALSE(c.enabled);
  EXPECT_EQ(c.world, "backhoe");
  EXPECT_EQ(c.placements, 7);
  EXPECT_EQ(c.cycles, 2);
  EXPECT_DOUBLE_EQ(c.reaction, 0.1);
  EXPECT_EQ(c.seed, 42u);
  EXPECT_DOUBLE_EQ(c.completion, 0.5);
  EXPECT_DOUBLE_EQ(c.max_cycle_ratio, 2.5);
  EXPECT_DOUBLE_EQ(c.max_spills_per_load, 0.2);
  EXPECT_DOUBLE_EQ(c.max_reversals_per_minute, 3.0);
}

TEST(PublishGateConfig, BadValuesNameFileLineAndField) {
  expect_rejected("publish_gate:\n  world: moon\n", 2, "publish_gate.world");
  expect_rejected("publish_gate:\n  enabled: true\n  placements: 0\n", 3,
                  "publish_gate.placements");
  expect_rejected("publish_gate:\n  cycles: -1\n", 2, "publish_gate.cycles");
  expect_rejected("publish_gate:\n  reaction: -0.1\n", 2, "publish_gate.reaction");
  expect_rejected("publish_gate:\n  seed: -3\n", 2, "publish_gate.seed");
  expect_rejected("publish_gate:\n  completion: 1.5\n", 2, "publish_gate.completion");
  expect_rejected("publish_gate:\n  max_cycle_ratio: 0\n", 2, "publish_gate.max_cycle_ratio");
  expect_rejected("publish_gate:\n  max_spills_per_load: -1\n", 2,
                  "publish_gate.max_spills_per_load");
  expect_rejected("publish_gate:\n  max_reversals_per_minute: .nan\n", 2,
                  "publish_gate.max_reversals_per_minute");
  expect_rejected("publish_gate:\n  completion: most\n", 2, "publish_gate.completion");
  expect_rejected("publish_gate:\n  completoin: 0.5\n", 2, "publish_gate.completoin");
  expect_rejected("publish_gate: yes\n", 1, "publish_gate");
}

TEST(PublishGateConfig, TrainerConfigReadsTheSection) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("coteach_gate_config_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "trainer.yaml";
  std::ofstream(file) << "model_store: store\npublish_gate:\n  enabled: false\n  placements: 4\n";
  app::LaunchOptions o;
  o.config = file;
  const TrainerConfig c = load_trainer_config(o);
  EXPECT_FALSE(c.publish_gate.enabled);
  EXPECT_EQ(c.publish_gate.placements, 4);
  std::ofstream(file) << "model_store: store\npublish_gate:\n  max_cycle_ratio: -2\n";
  try {
    load_trainer_config(o);
    ADD_FAILURE() << "negative ratio accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "publish_gate.max_cycle_ratio");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace coteach::trainer
