// Core pipeline benchmarks (docs/performance.md): segmentation of N 4-D samples in memory and
// end to end from CSV (the paper's table: N = 6690 / 14033 / 23341, plus 1,000,000), training,
// the default simulated dataset, and one inference query.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>

#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/core/segmentation.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace {
using namespace coteach;

const RobotModel& robot() {
  static const RobotModel r = sim::default_excavator();
  return r;
}

// Simulated truck-loading demos holding exactly n samples in total (the last one truncated).
const std::vector<Demonstration>& demos_with(std::size_t n) {
  static std::map<std::size_t, std::vector<Demonstration>> cache;
  auto& out = cache[n];
  if (!out.empty()) return out;
  sim::SimOptions o;
  o.seed = 7;
  o.demos = 1;
  std::size_t have = 0;
  for (std::uint64_t s = 0; have < n; ++s) {
    o.seed = 7 + s;
    const auto ds = sim::simulate_truck_loading(robot(), o);
    Demonstration d = ds.demos[0].demo;
    const std::size_t take = std::min(n - have, d.size());
    d.time.resize(take);
    d.position.conservativeResize(static_cast<Eigen::Index>(take), Eigen::NoChange);
    d.velocity.conservativeResize(static_cast<Eigen::Index>(take), Eigen::NoChange);
    d.pose.conservativeResize(static_cast<Eigen::Index>(take), Eigen::NoChange);
    d.name = "demo_" + std::to_string(out.size());
    have += take;
    out.push_back(std::move(d));
  }
  return out;
}

std::size_t segment_all(const std::vector<Demonstration>& demos) {
  const SegmentationModel m = fit_segmentation(robot(), demos, SegmentationParams{});
  std::size_t segs = 0;
  for (std::size_t d = 0; d < demos.size(); ++d) segs += segment_demo(m, demos[d], d).size();
  return segs;
}

void BM_SegmentInMemory(benchmark::State& state) {
  const auto& demos = demos_with(static_cast<std::size_t>(state.range(0)));
  std::size_t segs = 0;
  for (auto _ : state) {
    segs = segment_all(demos);
    benchmark::DoNotOptimize(segs);
  }
  state.counters["segments"] = static_cast<double>(segs);
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.range(0)), benchmark::Counter::kIsIterationInvariantRate |
                                               benchmark::Counter::kInvert);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SegmentInMemory)->Arg(6690)->Arg(14033)->Arg(23341)->Arg(1000000)
    ->Unit(benchmark::kMillisecond);

// Reads the CSVs (velocity columns present, as recorded) and segments them.
void BM_SegmentFromCsv(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const auto& demos = demos_with(n);
  const auto dir = std::filesystem::temp_directory_path() / ("coteach-bench-" + std::to_string(n));
  std::filesystem::create_directories(dir);
  std::vector<std::filesystem::path> files;
  for (const auto& d : demos) {
    files.push_back(dir / (d.name + ".csv"));
    io::write_demo_csv(files.back(), d, robot());
  }
  std::size_t segs = 0;
  for (auto _ : state) {
    std::vector<Demonstration> loaded;
    for (const auto& f : files) loaded.push_back(io::load_demo_csv(f, robot()));
    segs = segment_all(loaded);
    benchmark::DoNotOptimize(segs);
  }
  std::filesystem::remove_all(dir);
  state.counters["segments"] = static_cast<double>(segs);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SegmentFromCsv)->Arg(6690)->Arg(14033)->Arg(23341)->Arg(1000000)
    ->Unit(benchmark::kMillisecond);

void BM_TrainPolicy(benchmark::State& state) {
  const auto& demos = demos_with(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    InstructionPolicy p = train_policy(robot(), demos, PolicyParams{});
    benchmark::DoNotOptimize(p.subgoals.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_TrainPolicy)->Arg(23341)->Arg(1000000)->Unit(benchmark::kMillisecond);

// The default simulated dataset (6 scripted truck-loading demos x 5 cycles at 25 Hz): what
// `coteach simulate` and the study's policy training start from. Target < 1 s.
void BM_SimulateTruckLoading(benchmark::State& state) {
  std::size_t samples = 0;
  for (auto _ : state) {
    const sim::SimulatedDataset ds = sim::simulate_truck_loading(robot(), sim::SimOptions{});
    samples = 0;
    for (const auto& d : ds.demos) samples += d.demo.size();
    benchmark::DoNotOptimize(samples);
  }
  state.counters["samples"] = static_cast<double>(samples);
}
BENCHMARK(BM_SimulateTruckLoading)->Unit(benchmark::kMillisecond);

// One Instructor::step on a recorded sample stream (cycled), with the trained default policy.
void BM_InferenceQuery(benchmark::State& state) {
  const auto& demos = demos_with(23341);
  static const InstructionPolicy policy = train_policy(robot(), demos, PolicyParams{});
  Instructor ins(policy, robot(), "iso");
  const Demonstration& d = demos[0];
  ins.reset(d.objects);
  std::vector<Eigen::VectorXd> v, q;
  for (std::size_t i = 0; i < d.size(); ++i) {
    v.push_back(d.velocity.row(static_cast<Eigen::Index>(i)).transpose());
    q.push_back(d.position.row(static_cast<Eigen::Index>(i)).transpose());
  }
  std::size_t i = 0;
  double t = 0;
  for (auto _ : state) {
    const Instruction& out = ins.step(t, q[i].data(), v[i].data());
    benchmark::DoNotOptimize(out.instructed);
    t += 0.04;
    if (++i == v.size()) {
      i = 0;
      ins.reset(d.objects);
    }
  }
  state.counters["subgoals"] = static_cast<double>(policy.subgoal_count());
  state.counters["primitives"] = static_cast<double>(policy.primitive_count());
}
BENCHMARK(BM_InferenceQuery)->Unit(benchmark::kNanosecond);

// Parsing and validating a policy as the policy server does on a hot swap (io::parse_policy:
// schema, shapes, numbers, probabilities, content hash; the robot check needs a robot hash,
// which this in-memory policy has not), on the text of the default policy trained from 23,341
// samples.
void BM_ParsePolicy(benchmark::State& state) {
  static const std::string text = [] {
    InstructionPolicy policy = train_policy(robot(), demos_with(23341), PolicyParams{});
    policy.robot_hash = std::string(64, 'a');  // as a file-trained policy carries it
    return io::policy_to_yaml(policy);
  }();
  for (auto _ : state) {
    InstructionPolicy p = io::parse_policy(text, "policy", nullptr);
    benchmark::DoNotOptimize(p);
  }
  state.counters["bytes"] = static_cast<double>(text.size());
}
BENCHMARK(BM_ParsePolicy)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
