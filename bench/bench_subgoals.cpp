// DPMIRL and BNIRL side by side (docs/performance.md, "Subgoal learners"; docs/algorithms.md
// §2b) on simulated truck loading at the paper's data sizes (Table I: N = 6,690 / 14,033 /
// 23,341 samples; whole demos of the default 5 cycles, so N is the nearest demo count's): wall
// time of the segmentation alone and of each subgoal learner (iterations and time to
// convergence; every time the shortest of 3 runs), subgoals found, ground-truth phase starts
// recovered (the rule of TruckLoading.RecoversEveryGroundTruthSubgoal), held-out
// next-primitive top-1 / top-3 (seed 1001, 4 demos) and rehearsal completion (study::rehearse,
// the pure follower). The paper's own Table I figures are printed beside, as figures from the
// paper's machine.
//
//   bench_subgoals [--demos 4,8,13] [--placements 50] [--alpha A] [--crp C]
//                  [--iterations T] [--burn-in B] [--seed S]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "coteach/core/bnirl.hpp"
#include "coteach/core/dpmeans.hpp"
#include "coteach/core/dpmirl.hpp"
#include "coteach/core/evaluation.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "coteach/sim/world.hpp"
#include "coteach/study/rehearsal.hpp"

namespace {
using namespace coteach;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// [s] the shortest of kRepeats runs of f (the machine may be shared; results are deterministic).
constexpr int kRepeats = 3;
template <class F>
double best_time(F&& f) {
  double best = 1e300;
  for (int r = 0; r < kRepeats; ++r) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

struct Options {
  std::vector<std::size_t> demos = {4, 8, 13};
  std::size_t placements = 50;
  BnirlParams bnirl;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--demos") {
      o.demos.clear();
      std::stringstream ss(value);
      for (std::string item; std::getline(ss, item, ',');) o.demos.push_back(std::stoul(item));
    } else if (flag == "--placements") {
      o.placements = std::stoul(value);
    } else if (flag == "--alpha") {
      o.bnirl.alpha = std::stod(value);
    } else if (flag == "--crp") {
      o.bnirl.crp_concentration = std::stod(value);
    } else if (flag == "--iterations") {
      o.bnirl.iterations = std::stoi(value);
    } else if (flag == "--burn-in") {
      o.bnirl.burn_in = std::stoi(value);
    } else if (flag == "--seed") {
      o.bnirl.seed = std::stoull(value);
    } else {
      throw std::invalid_argument("unknown option " + flag);
    }
  }
  return o;
}

// Ground-truth phase starts with a learned subgoal mean (or BNIRL point) inside their cloud of
// actual start poses: the rule of TruckLoading.RecoversEveryGroundTruthSubgoal.
std::size_t recovered(const std::vector<sim::GroundTruthSubgoal>& truth,
                      const std::vector<std::string>& object_names,
                      const std::vector<Subgoal>& subgoals,
                      const std::vector<ObjectState>* points = nullptr) {
  std::size_t n = 0;
  for (const auto& gt : truth) {
    for (std::size_t k = 0; k < subgoals.size(); ++k) {
      if (object_names[subgoals[k].object] != gt.object) continue;
      const ObjectState& m = points ? (*points)[k] : subgoals[k].mean;
      bool inside = true;
      for (int d = 0; d < 4; ++d) {
        inside = inside && std::abs(m[d] - gt.mean[d]) <=
                               std::max(2.0 * gt.stddev[d], d == 3 ? 0.05 : 0.01);
      }
      if (inside) {
        ++n;
        break;
      }
    }
  }
  return n;
}

// DP-means passes to convergence, the largest over the objects (dpmirl() does not report them):
// the same per-object points as dpmirl.cpp builds.
int dpmirl_iterations(const std::vector<DpmirlInput>& inputs, std::size_t objects,
                      const DpmirlParams& p) {
  std::vector<std::vector<ObjectState>> per(objects);
  for (const auto& in : inputs) {
    const std::size_t o = nearest_object(in.start_pose, in.objects);
    ObjectState s = to_object_frame(in.start_pose, in.objects[o].position);
    s[3] *= p.pitch_weight;
    per[o].push_back(s);
  }
  int most = 0;
  const Eigen::Vector4d periods(0.0, 0.0, 0.0, 2.0 * std::numbers::pi * p.pitch_weight);
  for (const auto& pts : per) {
    if (pts.empty()) continue;
    Eigen::MatrixXd m(static_cast<Eigen::Index>(pts.size()), 4);
    for (std::size_t r = 0; r < pts.size(); ++r) m.row(static_cast<Eigen::Index>(r)) = pts[r];
    most = std::max(most, dp_means(m, p.lambda, p.max_iterations, periods).iterations);
  }
  return most;
}

struct Row {  // one learner at one size
  double time = 0.0, time_converged = 0.0;  // [s]
  int iterations = 0, iterations_total = 0;
  std::size_t subgoals = 0, recovered = 0, recovered_points = 0;
  double top1 = 0.0, top3 = 0.0, completion = 0.0;
  double baseline_top1 = 0.0;  // the policy's own no-subgoal transition matrix
};

struct Size {
  std::size_t demos = 0, samples = 0, segments = 0;
  double segmentation_time = 0.0;  // [s]
  Row dpmirl, bnirl;
};

// Policy-side figures: held-out accuracy and rehearsal completion.
void judge(const InstructionPolicy& policy, const sim::World& world,
           const std::vector<Demonstration>& held, double expert_cycle, std::size_t placements,
           Row& row) {
  const EvaluationResult e = evaluate_next_primitive(policy, world.robot, held);
  row.top1 = e.policy.top1_rate();
  row.top3 = e.policy.top3_rate();
  row.baseline_top1 = e.baseline.top1_rate();
  study::RehearsalConfig rc;
  rc.placements = placements;
  row.completion = study::rehearse(policy, world, rc, expert_cycle).completion;
}

}  // namespace

namespace {

void progress(const Size& s, const char* what) {
  std::fprintf(stderr, "bench_subgoals: %zu demos (N = %zu): %s\n", s.demos, s.samples, what);
}

// DPMIRL's subgoals, time and passes, and its policy judged.
void run_dpmirl(const std::vector<DpmirlInput>& inputs, std::size_t objects,
                const std::vector<SegmentedDemo>& segmented, const SegmentationModel& model,
                const sim::SimulatedDataset& ds, const std::vector<Demonstration>& held,
                double expert_cycle, const Options& opt, const sim::World& world, Size& s) {
  const PolicyParams params;
  DpmirlResult dp;
  // DP-means stops converged: the time to convergence is the time.
  s.dpmirl.time = s.dpmirl.time_converged =
      best_time([&] { dp = dpmirl(inputs, objects, params.dpmirl); });
  s.dpmirl.iterations = s.dpmirl.iterations_total = dpmirl_iterations(inputs, objects,
                                                                      params.dpmirl);
  const InstructionPolicy policy =
      train_policy_from_segments(world.robot, model, segmented, params);
  s.dpmirl.subgoals = dp.subgoals.size();
  s.dpmirl.recovered = recovered(sim::ground_truth_subgoals(ds), policy.object_names,
                                 policy.subgoals);
  progress(s, "DPMIRL policy: held-out evaluation and rehearsal");
  judge(policy, world, held, expert_cycle, opt.placements, s.dpmirl);
}

// BNIRL's subgoals, time to convergence (a second run stopped at the convergence sweep: the
// same seed gives the same chain up to there) and its policy judged.
void run_bnirl(const std::vector<BnirlInput>& inputs, std::size_t objects,
               const std::vector<SegmentedDemo>& segmented, const SegmentationModel& model,
               const sim::SimulatedDataset& ds, const std::vector<Demonstration>& held,
               double expert_cycle, const Options& opt, const sim::World& world, Size& s) {
  PolicyParams params;
  params.subgoal_method = SubgoalMethod::kBnirl;
  params.bnirl = opt.bnirl;
  BnirlResult b;
  s.bnirl.time = best_time([&] { b = bnirl(inputs, objects, params.bnirl, params.dpmirl); });
  BnirlParams upto = params.bnirl;
  upto.iterations = b.converged_iteration;
  upto.burn_in = 0;
  s.bnirl.time_converged = best_time([&] { (void)bnirl(inputs, objects, upto, params.dpmirl); });
  s.bnirl.iterations = b.converged_iteration;
  s.bnirl.iterations_total = params.bnirl.iterations;
  const InstructionPolicy policy =
      train_policy_from_segments(world.robot, model, segmented, params);
  const auto truth = sim::ground_truth_subgoals(ds);
  s.bnirl.subgoals = b.subgoals.size();
  s.bnirl.recovered = recovered(truth, policy.object_names, policy.subgoals);
  s.bnirl.recovered_points = recovered(truth, policy.object_names, b.subgoals, &b.points);
  std::fprintf(stderr, "bench_subgoals: BNIRL log-posterior: sweep 1 %.1f, MAP %.1f (sweep %d)\n",
               b.log_posterior.front(),
               b.log_posterior[static_cast<std::size_t>(b.map_iteration - 1)], b.map_iteration);
  progress(s, "BNIRL policy: held-out evaluation and rehearsal");
  judge(policy, world, held, expert_cycle, opt.placements, s.bnirl);
}

Size run_size(std::size_t n_demos, const Options& opt, const sim::World& world,
              const std::vector<Demonstration>& held) {
  sim::SimOptions so;
  so.demos = n_demos;
  so.seed = 1;
  const sim::SimulatedDataset ds = world.simulate(so);
  std::vector<Demonstration> demos;
  Size s;
  s.demos = n_demos;
  for (const auto& d : ds.demos) {
    demos.push_back(d.demo);
    s.samples += d.demo.size();
  }
  progress(s, "segmentation");
  const PolicyParams defaults;
  SegmentationModel model;
  std::vector<SegmentedDemo> segmented;
  s.segmentation_time = best_time([&] {  // fit the class model, then segment every demo
    model = fit_segmentation(world.robot, demos, defaults.segmentation);
    segmented.clear();
    for (std::size_t d = 0; d < demos.size(); ++d) {
      segmented.push_back(segment_for_training(model, demos[d], d));
    }
  });
  // The learners' inputs as train_policy_from_segments builds them.
  std::vector<DpmirlInput> dp_inputs;
  std::vector<BnirlInput> bn_inputs;
  for (const SegmentedDemo& d : segmented) {
    for (std::size_t i = 0; i < d.segments.size(); ++i) {
      dp_inputs.push_back({d.segments[i].start_pose, d.objects});
      const Pose& end = d.segments[i + 1 < d.segments.size() ? i + 1 : i].start_pose;
      bn_inputs.push_back({d.segments[i].start_pose, end, d.objects});
    }
  }
  s.segments = dp_inputs.size();
  const std::size_t objects = demos[0].objects.size();
  const double expert_cycle = study::demo_cycle_time(world, demos, "iso");
  progress(s, "DPMIRL");
  run_dpmirl(dp_inputs, objects, segmented, model, ds, held, expert_cycle, opt, world, s);
  progress(s, "BNIRL");
  run_bnirl(bn_inputs, objects, segmented, model, ds, held, expert_cycle, opt, world, s);
  return s;
}

// The paper's Table I (its machine: i7-6700K @ 4 GHz, 24 GB RAM), by its sizes.
struct PaperRow {
  std::size_t samples;
  int primitives_s, bp_ar_hmm_s;
};
const PaperRow kPaper[] = {{6690, 21, 1639}, {14033, 41, 6690}, {23341, 68, 14752}};

void print_tables(const std::vector<Size>& sizes, const Options& opt, std::size_t truth) {
  std::printf("Segmentation (this machine) beside the paper's Table I (figures from the paper's "
              "machine, i7-6700K @ 4 GHz, 24 GB RAM; not measured here)\n\n");
  std::printf("| demos | N (here) | segments | segmentation here [s] | paper N | paper: action "
              "primitives [s] | paper: BP-AR-HMM [s] |\n|---|---|---|---|---|---|---|\n");
  for (const Size& s : sizes) {
    const PaperRow* p = &kPaper[0];  // the paper's size nearest to ours
    for (const PaperRow& r : kPaper) {
      const auto gap = [&](const PaperRow& x) {
        return std::abs(static_cast<double>(x.samples) - static_cast<double>(s.samples));
      };
      if (gap(r) < gap(*p)) p = &r;
    }
    std::printf("| %zu | %zu | %zu | %.3f | %zu | %d | %d |\n", s.demos, s.samples, s.segments,
                s.segmentation_time, p->samples, p->primitives_s, p->bp_ar_hmm_s);
  }
  std::printf("\nSubgoal learners (this machine). BNIRL: alpha %.3g /m, eta_crp %.3g, %d sweeps, "
              "burn-in %d, seed %llu; rehearsal: %zu placements x 3 cycles, seed 1\n\n",
              opt.bnirl.alpha, opt.bnirl.crp_concentration, opt.bnirl.iterations,
              opt.bnirl.burn_in, static_cast<unsigned long long>(opt.bnirl.seed),
              opt.placements);
  std::printf("| N | learner | iterations to convergence | time to convergence [s] | total "
              "[s] | subgoals | phase starts recovered | top-1 (no-subgoal baseline) | top-3 | "
              "rehearsal completion |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Size& s : sizes) {
    const Row& d = s.dpmirl;
    std::printf("| %zu | DPMIRL | %d | %.4f | %.4f | %zu | %zu/%zu | %.3f (%.3f) | %.3f | %.1f %% "
                "|\n",
                s.samples, d.iterations, d.time_converged, d.time, d.subgoals, d.recovered,
                truth, d.top1, d.baseline_top1, d.top3, 100.0 * d.completion);
    const Row& b = s.bnirl;
    std::printf("| %zu | BNIRL | %d of %d | %.3f | %.3f | %zu | %zu/%zu (points: %zu/%zu) | %.3f "
                "(%.3f) | %.3f | %.1f %% |\n",
                s.samples, b.iterations, b.iterations_total, b.time_converged, b.time,
                b.subgoals, b.recovered, truth, b.recovered_points, truth, b.top1,
                b.baseline_top1, b.top3, 100.0 * b.completion);
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options opt = parse(argc, argv);
    const sim::World& world = sim::world("excavator");
    sim::SimOptions ho;
    ho.demos = 4;
    ho.seed = 1001;
    std::vector<Demonstration> held;
    for (const auto& d : world.simulate(ho).demos) held.push_back(d.demo);
    const std::size_t truth = sim::truck_loading_phases().size();
    std::vector<Size> sizes;
    const auto t0 = Clock::now();
    for (const std::size_t n : opt.demos) sizes.push_back(run_size(n, opt, world, held));
    std::fprintf(stderr, "bench_subgoals: done in %.1f s\n", seconds_since(t0));
    print_tables(sizes, opt, truth);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_subgoals: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
