// The live simulated operator (what coteach-sim runs with `operator: novice`): guided by an
// instruction screen fed one sample at a time, it loads the truck, and its cycle metrics count
// what the instructions said about its actions.
#include <gtest/gtest.h>

#include "coteach/core/inference.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/study/live_operator.hpp"

using namespace coteach;
using namespace coteach::study;

namespace {

struct LiveRun {
  std::vector<CycleMetrics> cycles;
  std::vector<double> trajectory;  // boom angle per sample
  std::size_t erroneous_answers = 0;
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
  for (std::size_t i = 0; i < max_samples && op.dumps() < 2; ++i) {
    op.step();
    const Instruction& ins =
        instructor.step(op.plant().time(), op.plant().position().data(),
                        op.measured_velocity().data());
    op.answer(ins.current, ins.erroneous);
    op.show(ins.joystick);  // seen at the next sample, as over DDS
    r.erroneous_answers += ins.erroneous;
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
  std::size_t erroneous = 0;
  for (const auto& c : a.cycles) erroneous += c.erroneous;
  EXPECT_LE(erroneous, a.erroneous_answers);  // rising edges of the flag, not samples
  EXPECT_FALSE(std::isnan(a.cycles[0].dump_height));

  // Same seed, same novice and task: the same trajectory; another seed, another one.
  const LiveRun b = run(robot, policy, sim::Display::kBars, 7, 25 * 240);
  EXPECT_EQ(a.trajectory, b.trajectory);
  const LiveRun c = run(robot, policy, sim::Display::kBars, 8, 25 * 240);
  EXPECT_NE(a.trajectory, c.trajectory);
}
