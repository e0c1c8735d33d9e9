// The whole offline pipeline on simulator data with ground truth: segmentation agreement,
// subgoal recovery, next-primitive accuracy against the no-subgoal baseline, determinism, and
// robots with other joint counts.
#include <gtest/gtest.h>

#include <cmath>

#include "coteach/core/evaluation.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach {
namespace {

const std::filesystem::path kRobots = std::filesystem::path(COTEACH_SOURCE_DIR) / "config/robots";

std::vector<Demonstration> demos_of(const sim::SimulatedDataset& ds) {
  std::vector<Demonstration> out;
  for (const auto& d : ds.demos) out.push_back(d.demo);
  return out;
}

class TruckLoading : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new RobotModel(io::load_robot(kRobots / "excavator.yaml"));
    sim::SimOptions train;
    train.demos = 6;
    train.seed = 1;
    train_ = new sim::SimulatedDataset(sim::simulate_truck_loading(*robot_, train));
    sim::SimOptions held;
    held.demos = 4;
    held.seed = 1001;
    held_ = new sim::SimulatedDataset(sim::simulate_truck_loading(*robot_, held));
    policy_ = new InstructionPolicy(train_policy(*robot_, demos_of(*train_), PolicyParams{}));
    policy_->robot_hash = io::robot_hash(*robot_);
  }
  static void TearDownTestSuite() {
    delete policy_;
    delete held_;
    delete train_;
    delete robot_;
  }
  static RobotModel* robot_;
  static sim::SimulatedDataset* train_;
  static sim::SimulatedDataset* held_;
  static InstructionPolicy* policy_;
};
RobotModel* TruckLoading::robot_ = nullptr;
sim::SimulatedDataset* TruckLoading::train_ = nullptr;
sim::SimulatedDataset* TruckLoading::held_ = nullptr;
InstructionPolicy* TruckLoading::policy_ = nullptr;

// Per-sample agreement of the final segmentation with the simulator's true primitives, at the
// default noise. Samples within 2 samples (80 ms) of a true change count when the prediction
// equals the truth somewhere in that window (see docs/algorithms.md, section 5).
TEST_F(TruckLoading, SegmentationAgreesWithGroundTruth) {
  LabelAgreement total;
  for (const auto& d : train_->demos) {
    const auto segs = segment_demo(policy_->segmentation, d.demo, 0);
    total += label_agreement(labels_from_segments(segs, d.demo.size()), d.true_primitive, 2);
  }
  RecordProperty("exact", std::to_string(total.exact_rate()));
  RecordProperty("tolerant", std::to_string(total.tolerant_rate()));
  std::printf("primitive agreement: exact %.4f, within 2 samples of a change %.4f (%zu samples)\n",
              total.exact_rate(), total.tolerant_rate(), total.samples);
  EXPECT_GE(total.tolerant_rate(), 0.97);
}

// Every ground-truth subgoal (where a phase starts, averaged over its cycles) is recovered: some
// learned subgoal on the same object has its mean inside the cloud of that phase's actual start
// poses, i.e. within 2 standard deviations of the ground-truth mean per component (floors 1 cm and
// 0.05 rad). The spread comes from the expert's per-cycle jitter and timing, so this is the region
// in which the expert really began the phase; neighbouring phases start outside it.
TEST_F(TruckLoading, RecoversEveryGroundTruthSubgoal) {
  const auto truth = sim::ground_truth_subgoals(*train_);
  ASSERT_EQ(truth.size(), sim::truck_loading_phases().size());
  for (const auto& gt : truth) {
    bool recovered = false;
    for (const auto& g : policy_->subgoals) {
      if (policy_->object_names[g.object] != gt.object) continue;
      bool inside = true;
      for (int d = 0; d < 4; ++d) {
        const double tol = std::max(2.0 * gt.stddev[d], d == 3 ? 0.05 : 0.01);
        inside = inside && std::abs(g.mean[d] - gt.mean[d]) <= tol;
      }
      recovered = recovered || inside;
    }
    EXPECT_TRUE(recovered) << gt.object << "/" << gt.phase << " mean " << gt.mean.transpose()
                           << " sd " << gt.stddev.transpose();
  }
  // Far fewer subgoals than segments: DPMIRL summarises, it does not memorise.
  EXPECT_LT(policy_->subgoal_count() * 10, policy_->summary.segments);
}

TEST_F(TruckLoading, SubgoalPolicyBeatsNoSubgoalBaselineOnHeldOutSeeds) {
  const EvaluationResult r = evaluate_next_primitive(*policy_, *robot_, demos_of(*held_));
  std::printf("next-primitive top-1: policy %.3f, baseline %.3f; top-3: %.3f vs %.3f (%zu)\n",
              r.policy.top1_rate(), r.baseline.top1_rate(), r.policy.top3_rate(),
              r.baseline.top3_rate(), r.policy.boundaries);
  ASSERT_GT(r.policy.boundaries, 100u);
  EXPECT_GT(r.policy.top1_rate(), r.baseline.top1_rate());
  EXPECT_GE(r.policy.top3_rate(), r.baseline.top3_rate());
}

TEST_F(TruckLoading, TrainingIsDeterministic) {
  InstructionPolicy again = train_policy(*robot_, demos_of(*train_), PolicyParams{});
  again.robot_hash = io::robot_hash(*robot_);
  EXPECT_EQ(io::policy_to_yaml(again), io::policy_to_yaml(*policy_));
}

// Expert replay through the Instructor (docs/algorithms.md, section 4): the instruction never
// reverses A -> B -> A within 0.5 s, changes at most about once per segment, follows the expert
// (who ignores it) most of the time by adopting the expert's own moves, and few of the expert's
// actions look erroneous.
TEST_F(TruckLoading, ExpertReplayIsRarelyErroneousAndInstructionsDoNotFlicker) {
  Instructor ins(*policy_, *robot_, "iso");
  std::size_t actions = 0, erroneous = 0, changes = 0, reversals = 0, moving = 0, matching = 0;
  std::size_t segments = 0;
  for (const auto& d : held_->demos) {
    ins.reset(d.demo.objects);
    bool prev_err = false;
    PrimitiveCode prev_current = 0, before_change = 0;
    double changed_at = -1e9;
    for (std::size_t i = 0; i < d.demo.size(); ++i) {
      const Eigen::VectorXd v = d.demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
      const Eigen::VectorXd q = d.demo.position.row(static_cast<Eigen::Index>(i)).transpose();
      const PrimitiveCode previous = ins.last().instructed;
      const Instruction& out = ins.step(d.demo.time[i], q.data(), v.data());
      if (out.current != prev_current) ++actions;
      if (out.erroneous && !prev_err) ++erroneous;
      if (out.changed) {
        ++changes;
        if (out.instructed == before_change && out.time - changed_at < 0.5) ++reversals;
        before_change = previous;
        changed_at = out.time;
      }
      if (out.current != stationary_primitive(4)) {
        ++moving;
        matching += out.operator_matches ? 1 : 0;
      }
      prev_err = out.erroneous;
      prev_current = out.current;
    }
    segments += segment_demo(policy_->segmentation, d.demo, 0).size();
  }
  std::printf("expert replay: %zu actions, %zu erroneous, %zu instruction changes (%zu changed "
              "back within 0.5 s), %zu segments, instruction matched in %.1f %% of moving "
              "samples\n",
              actions, erroneous, changes, reversals, segments,
              100.0 * static_cast<double>(matching) / static_cast<double>(moving));
  EXPECT_EQ(reversals, 0u);
  // An expert is the reference: at most 5 % of its actions may look erroneous.
  EXPECT_LE(erroneous * 20, actions);
  EXPECT_LE(changes, segments + segments / 2);
  // The instruction leads the operator by their reaction time, so even a perfect match of
  // plans leaves a gap at every change; 0.404 measured with adoption, 0.322 without it
  // (guidance.adopt_time 1000).
  EXPECT_GE(static_cast<double>(matching), 0.37 * static_cast<double>(moving))
      << "the plan does not follow a competent operator's own moves";
}

// The erroneous-action rule on real data, from below: the expert replay above is rarely flagged,
// and the same recordings played with every velocity's sign flipped (each stick moved the wrong
// way, positions as recorded) are flagged often, also where the mirrored action is one the
// experts do execute elsewhere (the probability branch of the rule, not only "never executed").
TEST_F(TruckLoading, MirroredExpertActionsAreFlaggedErroneous) {
  Instructor ins(*policy_, *robot_, "iso");
  std::size_t actions = 0, erroneous = 0, known = 0, known_erroneous = 0;
  for (const auto& d : held_->demos) {
    ins.reset(d.demo.objects);
    PrimitiveCode prev_current = 0;
    for (std::size_t i = 0; i < d.demo.size(); ++i) {
      const Eigen::VectorXd v = -d.demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
      const Eigen::VectorXd q = d.demo.position.row(static_cast<Eigen::Index>(i)).transpose();
      const Instruction& out = ins.step(d.demo.time[i], q.data(), v.data());
      const bool new_action = i > 0 && out.current != prev_current;
      if (new_action && out.current != stationary_primitive(4)) {
        ++actions;
        const bool is_known = policy_->primitive_index(out.current).has_value();
        known += is_known;
        if (out.erroneous) {
          ++erroneous;
          known_erroneous += is_known;
        }
      }
      prev_current = out.current;
    }
  }
  std::printf("mirrored replay: %zu actions, %zu erroneous; %zu executed by experts somewhere, "
              "%zu of them erroneous here\n",
              actions, erroneous, known, known_erroneous);
  // Measured: 141 of 301 mirrored actions flagged (47 %), every one of them a primitive the
  // experts execute somewhere; the expert's own replay: 5 of 454 (1.1 %).
  ASSERT_GT(actions, 100u);
  EXPECT_GE(erroneous * 100, actions * 30);
  ASSERT_GT(known, 100u);
  EXPECT_GE(known_erroneous * 100, known * 30);
}

// One noisy sample (a velocity spike on a joint) changes neither the operator's primitive nor
// the instruction.
TEST_F(TruckLoading, OneNoisySampleDoesNotChangeTheInstruction) {
  Instructor ins(*policy_, *robot_, "iso");
  const auto& d = held_->demos[0].demo;
  ins.reset(d.objects);
  const Eigen::VectorXd q = d.position.row(0).transpose();
  Eigen::VectorXd still = Eigen::VectorXd::Zero(4);
  for (int i = 0; i < 20; ++i) ins.step(0.04 * i, q.data(), still.data());
  const Instruction before = ins.last();
  Eigen::VectorXd spike = still;
  spike[1] = 0.5;  // boom, one sample
  const Instruction& during = ins.step(0.8, q.data(), spike.data());
  EXPECT_NE(during.raw, before.current) << "the spike is visible in the raw class";
  EXPECT_EQ(during.current, before.current);
  EXPECT_EQ(during.instructed, before.instructed);
  const Instruction& after = ins.step(0.84, q.data(), still.data());
  EXPECT_EQ(after.instructed, before.instructed);
  EXPECT_FALSE(after.changed);
}

// The same binaries and code with 2-joint and 6-joint robot descriptions.
class OtherRobots : public ::testing::TestWithParam<const char*> {};

TEST_P(OtherRobots, TrainsInstructsAndEvaluatesEndToEnd) {
  const RobotModel robot = io::load_robot(kRobots / GetParam());
  // The generic task (which joints move, the waypoints) is fixed by the seed; demos 4 and 5 are
  // held out (their object placement and timing differ from the first four).
  sim::SimOptions opts;
  opts.demos = 6;
  opts.seed = 5;
  sim::SimulatedDataset train = sim::simulate_generic(robot, opts);
  sim::SimulatedDataset held = train;
  train.demos.resize(4);
  held.demos.erase(held.demos.begin(), held.demos.begin() + 4);
  InstructionPolicy p = train_policy(robot, demos_of(train), PolicyParams{});
  p.robot_hash = io::robot_hash(robot);
  EXPECT_EQ(p.dof, robot.dof());
  EXPECT_GE(p.subgoal_count(), 2u);
  EXPECT_GE(p.primitive_count(), 4u);
  const InstructionPolicy loaded = io::parse_policy(io::policy_to_yaml(p), "mem", &robot);
  const EvaluationResult r = evaluate_next_primitive(loaded, robot, demos_of(held));
  EXPECT_GT(r.policy.boundaries, 10u);
  EXPECT_GE(r.policy.top3_rate(), 0.5);
  LabelAgreement total;
  for (const auto& d : train.demos) {
    const auto segs = segment_demo(p.segmentation, d.demo, 0);
    total += label_agreement(labels_from_segments(segs, d.demo.size()), d.true_primitive, 2);
  }
  EXPECT_GE(total.tolerant_rate(), 0.95) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Descriptions, OtherRobots,
                         ::testing::Values("wheel_loader.yaml", "arm6.yaml"));

}  // namespace
}  // namespace coteach
