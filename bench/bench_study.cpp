// The simulated teaching study at the paper's size: 113 participants, 3 training cycles plus a
// 3-cycle retention session, every 25 Hz sample through the in-process Instructor.
#include <benchmark/benchmark.h>

#include "coteach/sim/excavator_sim.hpp"
#include "coteach/study/report.hpp"
#include "coteach/study/study.hpp"

namespace {

using namespace coteach;

void BM_Study113(benchmark::State& state) {
  const RobotModel robot = sim::default_excavator();
  study::StudyConfig config;
  config.participants = 113;
  config.seed = 1;
  std::size_t samples = 0;
  for (auto _ : state) {
    // Training included: `coteach study` trains the policy on every run.
    const InstructionPolicy policy = study::train_study_policy(robot, config);
    const study::StudyResult result = study::run_study(robot, policy, config);
    const auto analysis = study::analyze(result);
    benchmark::DoNotOptimize(analysis.data());
    samples = result.samples;
  }
  state.counters["samples"] = static_cast<double>(samples);
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(samples), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Study113)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
