// The live simulated operator (what coteach-sim runs with `operator: novice`): guided by an
// instruction screen fed one sample at a time, it loads the truck, and its cycle metrics count
// what the instructions said about its actions.
#include <gtest/gtest.h>

#include <algorithm>

#include "coteach/core/inference.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/random.hpp"
#include "coteach/study/live_operator.hpp"

using namespace coteach;
using namespace coteach::study;

namespace {

struct LiveRun {
  std::vector<CycleMetrics> cycles;
  std::vector<double> trajectory;  // boom angle per sample
  std::size_t erroneous_answers = 0;  // samples answered with the erroneous flag set
  std::size_t erroneous_edges = 0;    // times the flag went from clear to set
  std::size_t action_changes = 0;     // changes of the answered primitive after the first sample
};

LiveRun run(const RobotModel& robot, const InstructionPolicy& policy, sim::Display display,
        std::uint64_t seed, std::size_t max_samples) {
  StudyConfig config;
  LiveOperator op(robot, config, display, seed);
  Instructor instructor(policy, robot, config.pattern);
  const sim::TruckTask task = draw_task(robot, seed);
  op.begin(task);
  instructor.reset(task.objects());
  LiveRun r;
  bool flagged = false;
  PrimitiveCode current = 0;
  for (std::size_t i = 0; i < max_samples && op.dumps() < 2; ++i) {
    op.step();
    const Instruction& ins =
        instructor.step(op.plant().time(), op.plant().position().data(),
                        op.measured_velocity().data());
    op.answer(ins.current, ins.erroneous);
    op.show(ins.joystick);  // seen at the next sample, as over DDS
    r.erroneous_answers += ins.erroneous;
    r.erroneous_edges += ins.erroneous && !flagged;
    r.action_changes += i > 0 && ins.current != current;
    flagged = ins.erroneous;
    current = ins.current;
    r.trajectory.push_back(op.plant().position()[1]);
  }
  r.cycles = op.cycles();
  return r;
}

}  // namespace

TEST(LiveOperator, GuidedNoviceLoadsTheTruckAndCountsItsActions) {
  const RobotModel robot = sim::default_excavator();
  StudyConfig config;
  config.demos = 3;
  const InstructionPolicy policy = train_study_policy(robot, config);
  const LiveRun a = run(robot, policy, sim::Display::kBars, 7, 25 * 240);
  ASSERT_GE(a.cycles.size(), 1u);
  EXPECT_TRUE(a.cycles[0].completed);
  EXPECT_GT(a.cycles[0].cycle_time, 2.0);   // [s] a real cycle, not an artefact
  EXPECT_LT(a.cycles[0].cycle_time, 120.0);
  EXPECT_GT(a.cycles[0].primitives, 3u);    // the answers' primitives are what is counted
  // The run ends at the second dump: the two cycles cover every answered sample, so their
  // counts are the flag's rising edges and the primitive changes counted here, sample by sample.
  ASSERT_EQ(a.cycles.size(), 2u);
  std::size_t erroneous = 0, primitives = 0;
  for (const auto& c : a.cycles) {
    EXPECT_TRUE(c.completed);
    erroneous += c.erroneous;
    primitives += c.primitives;
  }
  EXPECT_EQ(erroneous, a.erroneous_edges);
  EXPECT_EQ(primitives, a.action_changes);
  // A guided novice makes erroneous actions (docs/study.md: about 19 per cycle with bars), and
  // a flag lasts while its action does: fewer rising edges than flagged samples.
  EXPECT_GT(erroneous, 0u);
  EXPECT_LT(erroneous, a.erroneous_answers);
  EXPECT_FALSE(std::isnan(a.cycles[0].dump_height));

  // Same seed, same novice and task: the same trajectory; another seed, another one.
  const LiveRun b = run(robot, policy, sim::Display::kBars, 7, 25 * 240);
  EXPECT_EQ(a.trajectory, b.trajectory);
  const LiveRun c = run(robot, policy, sim::Display::kBars, 8, 25 * 240);
  EXPECT_NE(a.trajectory, c.trajectory);
}

// The spill count of the simulator's summary (docs/study.md, "Spills in the demo"): a spill is
// counted once per load released off the bed, on the sample of the release, and nowhere else;
// the count starts at 0 with each session. Over several sessions it is not a constant.
TEST(LiveOperator, CountsEachLoadReleasedOffTheBedOnceAsASpill) {
  const RobotModel robot = sim::default_excavator();
  StudyConfig config;
  config.demos = 3;
  const InstructionPolicy policy = train_study_policy(robot, config);
  LiveOperator op(robot, config, sim::Display::kBars, 1);
  Instructor instructor(policy, robot, config.pattern);
  std::vector<std::size_t> per_session;
  for (std::uint64_t session = 0; session < 8; ++session) {
    const sim::TruckTask task = draw_task(robot, sim::derive_seed(1, session, 3));
    op.begin(task);
    op.show({});
    instructor.reset(task.objects());
    ASSERT_EQ(op.spills(), 0u);
    std::size_t spills = 0, releases = 0;
    double cycle_start = 0.0;
    while (op.dumps() < 3 && op.plant().time() - cycle_start < config.max_cycle_time - 1e-9) {
      const bool loaded = op.plant().judge().loaded();
      const sim::PlantEvent e = op.step();
      const sim::TaskJudge& judge = op.plant().judge();
      if (loaded && !judge.loaded()) {
        ++releases;
        EXPECT_TRUE(e == sim::PlantEvent::kDump || e == sim::PlantEvent::kSpill);
      }
      if (e == sim::PlantEvent::kSpill) {
        ++spills;
        EXPECT_TRUE(loaded) << "a spill without a load at " << op.plant().time() << " s";
        EXPECT_TRUE(!judge.over_bed() || judge.last_dump_height() < 0.0)
            << "a spill over the bed at " << op.plant().time() << " s";
      }
      if (e == sim::PlantEvent::kDump) cycle_start = op.plant().time();
      const Instruction& ins = instructor.step(op.plant().time(), op.plant().position().data(),
                                               op.measured_velocity().data());
      op.answer(ins.current, ins.erroneous);
      op.show(ins.joystick);
    }
    EXPECT_EQ(releases, op.dumps() + spills);
    EXPECT_EQ(op.spills(), spills);
    std::size_t in_cycles = 0;
    for (const CycleMetrics& c : op.cycles()) in_cycles += c.spills;
    EXPECT_EQ(in_cycles, spills) << "session " << session;
    per_session.push_back(spills);
  }
  EXPECT_NE(*std::min_element(per_session.begin(), per_session.end()),
            *std::max_element(per_session.begin(), per_session.end()))
      << "the same spill count in every session";
}
