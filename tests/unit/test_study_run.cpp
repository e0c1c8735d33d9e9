// The simulated study end to end: determinism, assignment, outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "coteach/io/error.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/study/report.hpp"
#include "coteach/study/stats.hpp"
#include "coteach/study/study.hpp"
#include "coteach/study/study_yaml.hpp"

using namespace coteach;
using namespace coteach::study;

namespace {

struct Outputs {
  std::string participants, cycles, report;
};

Outputs run_once(std::size_t n, std::uint64_t seed) {
  const RobotModel robot = sim::default_excavator();
  StudyConfig config;
  config.participants = n;
  config.seed = seed;
  const InstructionPolicy policy = train_study_policy(robot, config);
  const StudyResult r = run_study(robot, policy, config);
  ReportContext context;
  context.robot = robot.name;
  context.policy = "test";
  context.config = "defaults";
  return {participants_csv(r), cycles_csv(r), report_markdown(r, analyze(r), context)};
}

}  // namespace

TEST(StudyRun, SameSeedGivesIdenticalOutputs) {
  const Outputs a = run_once(12, 5);
  const Outputs b = run_once(12, 5);
  EXPECT_EQ(a.participants, b.participants);
  EXPECT_EQ(a.cycles, b.cycles);
  EXPECT_EQ(a.report, b.report);
  const Outputs c = run_once(12, 6);
  EXPECT_NE(a.cycles, c.cycles);
}

TEST(StudyRun, OutputsHaveOneRowPerParticipantAndCycle) {
  const Outputs a = run_once(12, 2);
  std::size_t lines = 0;
  for (const char ch : a.participants) lines += ch == '\n';
  EXPECT_EQ(lines, 13u);  // header + 12
  EXPECT_EQ(a.cycles.rfind("timestamp,participant,group,session,cycle,", 0), 0u);
  EXPECT_NE(a.report.find("One-way ANOVA"), std::string::npos);
  EXPECT_NE(a.report.find("Kruskal-Wallis"), std::string::npos);
  EXPECT_NE(a.report.find("What the simulation shows and what it cannot show"), std::string::npos);
}

TEST(StudyRun, GroupsAreBalancedAndShuffled) {
  const std::vector<Group> g = assign_groups(113, 1);
  int count[3] = {0, 0, 0};
  for (const Group x : g) ++count[static_cast<int>(x)];
  EXPECT_EQ(count[0] + count[1] + count[2], 113);
  for (const int c : count) EXPECT_TRUE(c == 37 || c == 38);
  EXPECT_NE(g, assign_groups(113, 2));
}

TEST(StudyRun, ConfigFileMatchesBuiltInDefaults) {
  // config/study.yaml documents the defaults: loading it must change nothing.
  const StudyConfig d;
  const StudyConfig f = load_study_config(COTEACH_SOURCE_DIR "/config/study.yaml");
  EXPECT_EQ(f.cycles, d.cycles);
  EXPECT_EQ(f.retention_cycles, d.retention_cycles);
  EXPECT_EQ(f.max_cycle_time, d.max_cycle_time);
  EXPECT_EQ(f.velocity_noise, d.velocity_noise);
  EXPECT_EQ(f.dead_zone, d.dead_zone);
  EXPECT_EQ(f.pattern, d.pattern);
  EXPECT_EQ(f.demos, d.demos);
  EXPECT_EQ(f.demo_cycles, d.demo_cycles);
  EXPECT_EQ(f.demo_seed, d.demo_seed);
  EXPECT_EQ(f.plant.hydraulic_lag, d.plant.hydraulic_lag);
  EXPECT_EQ(f.plant.dig_radius, d.plant.dig_radius);
  EXPECT_EQ(f.plant.dig_height, d.plant.dig_height);
  EXPECT_EQ(f.plant.fill_curl, d.plant.fill_curl);
  EXPECT_EQ(f.plant.dump_open, d.plant.dump_open);
  EXPECT_EQ(f.plant.bed_half_length, d.plant.bed_half_length);
  EXPECT_EQ(f.plant.bed_half_width, d.plant.bed_half_width);
  const sim::Range* a[] = {&f.novice.reaction_time,
                           &f.novice.stick_confusion,
                           &f.novice.direction_error,
                           &f.novice.slip_probability,
                           &f.novice.gain,
                           &f.novice.max_deflection,
                           &f.novice.gain_noise,
                           &f.novice.hesitation_probability,
                           &f.novice.hesitation_time,
                           &f.novice.notice_probability,
                           &f.novice.learning_rate,
                           &f.novice.dump_clearance,
                           &f.novice.perception_sd,
                           &f.novice.tolerance,
                           &f.novice.concurrency,
                           &f.novice.attention,
                           &f.novice.compliance,
                           &f.novice.retention,
                           &f.novice.imitation,
                           &f.novice.commitment};
  const sim::Range* b[] = {&d.novice.reaction_time,
                           &d.novice.stick_confusion,
                           &d.novice.direction_error,
                           &d.novice.slip_probability,
                           &d.novice.gain,
                           &d.novice.max_deflection,
                           &d.novice.gain_noise,
                           &d.novice.hesitation_probability,
                           &d.novice.hesitation_time,
                           &d.novice.notice_probability,
                           &d.novice.learning_rate,
                           &d.novice.dump_clearance,
                           &d.novice.perception_sd,
                           &d.novice.tolerance,
                           &d.novice.concurrency,
                           &d.novice.attention,
                           &d.novice.compliance,
                           &d.novice.retention,
                           &d.novice.imitation,
                           &d.novice.commitment};
  static_assert(sizeof(sim::NoviceParams) == sizeof(a) / sizeof(a[0]) * sizeof(sim::Range),
                "every novice parameter is compared");
  for (std::size_t i = 0; i < sizeof(a) / sizeof(a[0]); ++i) {
    EXPECT_EQ(a[i]->lo, b[i]->lo) << i;
    EXPECT_EQ(a[i]->hi, b[i]->hi) << i;
  }
}

TEST(StudyRun, ConfigErrorsNameLineAndField) {
  try {
    parse_study_config("study:\n  cycles: 3\nnovice:\n  gain: [2.0, 1.0]\n", "s.yaml");
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "novice.gain");
  }
  try {
    parse_study_config("plant:\n  dig_radius: 0.1\n  colour: red\n", "s.yaml");
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "plant.colour");
    EXPECT_NE(e.message().find("unknown key"), std::string::npos);
  }
  EXPECT_THROW(parse_study_config("study: {cycles: 0}\n", "s.yaml"), io::InputError);
  EXPECT_THROW(parse_study_config("novice: {attention: [0.5, 1.5]}\n", "s.yaml"), io::InputError);
}

namespace {

struct DumpHeights {
  std::vector<double> none, bars;  // [m] training-session mean per participant with a dump
};

DumpHeights dump_heights(std::size_t participants, std::uint64_t seed) {
  const RobotModel robot = sim::default_excavator();
  StudyConfig config;
  config.participants = participants;
  config.seed = seed;
  const InstructionPolicy policy = train_study_policy(robot, config);
  const StudyResult r = run_study(robot, policy, config);
  DumpHeights h;
  for (const ParticipantResult& p : r.participants) {
    if (std::isnan(p.training.dump_height)) continue;
    if (p.group == Group::kNone) h.none.push_back(p.training.dump_height);
    if (p.group == Group::kBars) h.bars.push_back(p.training.dump_height);
  }
  return h;
}

double mean(const std::vector<double>& x) {
  double s = 0.0;
  for (const double v : x) s += v;
  return s / static_cast<double>(x.size());
}

}  // namespace

// The direction the study shows today (docs/study.md): novices guided by the bars dump lower
// over the truck bed than novices without a screen. 60 participants (20 per group) on seed 1:
// no GUI 0.159 m, bars 0.111 m, Mann-Whitney p = 0.0005. Over seeds 1-5 and 11-13 at this size
// the bars are lower by 0.030-0.068 m with p <= 0.037 (docs/testing.md); with 30 or 45
// participants some seed shows no difference, so this is the smallest size kept.
TEST(StudyRun, BarsDumpLowerThanNoGui) {
  const DumpHeights h = dump_heights(60, 1);
  ASSERT_GE(h.none.size(), 15u);
  ASSERT_GE(h.bars.size(), 15u);
  EXPECT_LT(mean(h.bars), mean(h.none) - 0.02) << "bars " << mean(h.bars) << " m, no GUI "
                                               << mean(h.none) << " m";
  EXPECT_LT(mann_whitney(h.bars, h.none).p, 0.05);
}
