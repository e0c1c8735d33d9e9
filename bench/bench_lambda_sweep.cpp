// Prints how the DP-means penalty lambda and the pitch weight trade subgoal count against
// ground-truth recovery and held-out next-primitive accuracy on simulated truck loading (the
// table in docs/algorithms.md, "Choice of lambda"). Training: seed 1, 6 demos; held out: seed
// 1001, 4 demos. A ground-truth phase start counts as recovered under the rule of
// tests/unit/test_pipeline_sim.cpp (RecoversEveryGroundTruthSubgoal).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "coteach/core/evaluation.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"

int main() {
  using namespace coteach;
  const RobotModel robot = sim::default_excavator();
  sim::SimOptions o;
  o.demos = 6;
  o.seed = 1;
  const auto train = sim::simulate_truck_loading(robot, o);
  o.demos = 4;
  o.seed = 1001;
  const auto held = sim::simulate_truck_loading(robot, o);
  std::vector<Demonstration> td, hd;
  for (const auto& d : train.demos) td.push_back(d.demo);
  for (const auto& d : held.demos) hd.push_back(d.demo);
  const auto truth = sim::ground_truth_subgoals(train);
  std::printf("| pitch weight [m/rad] | lambda | subgoals | recovered | top-1 | baseline top-1 | "
              "top-3 | baseline top-3 |\n|---|---|---|---|---|---|---|---|\n");
  for (const double pw : {0.05, 0.1, 0.2}) {
    for (const double lambda : {0.0036, 0.006, 0.01, 0.015, 0.025}) {
      PolicyParams p;
      p.dpmirl.lambda = lambda;
      p.dpmirl.pitch_weight = pw;
      const InstructionPolicy pol = train_policy(robot, td, p);
      int recovered = 0;
      for (const auto& gt : truth) {
        for (const auto& g : pol.subgoals) {
          if (pol.object_names[g.object] != gt.object) continue;
          bool inside = true;
          for (int d = 0; d < 4; ++d) {
            inside = inside && std::abs(g.mean[d] - gt.mean[d]) <=
                                   std::max(2.0 * gt.stddev[d], d == 3 ? 0.05 : 0.01);
          }
          if (inside) {
            ++recovered;
            break;
          }
        }
      }
      const EvaluationResult r = evaluate_next_primitive(pol, robot, hd);
      std::printf("| %.2f | %.4f | %zu | %d/%zu | %.3f | %.3f | %.3f | %.3f |\n", pw, lambda,
                  pol.subgoal_count(), recovered, truth.size(), r.policy.top1_rate(),
                  r.baseline.top1_rate(), r.policy.top3_rate(), r.baseline.top3_rate());
    }
  }
  return 0;
}
