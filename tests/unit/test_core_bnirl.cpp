// BNIRL (docs/algorithms.md §2b) on hand-made state-action pairs with known subgoals: recovery,
// the sampler's log-posterior trace, determinism by seed, parameter checks, and training.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "coteach/core/bnirl.hpp"
#include "coteach/core/policy.hpp"

namespace coteach {
namespace {

// Known subgoals in the object frames (x, y, z [m], pitch [rad]): three at object 0 ("pile"),
// visited in the cycle A -> B -> C -> A, two at object 1 ("truck"), D -> E -> D.
const ObjectState kA(0.10, 0.00, 0.05, -0.5), kB(-0.25, 0.10, 0.30, 0.3),
    kC(0.20, -0.20, 0.40, 1.2), kD(0.05, 0.05, 0.35, 0.0), kE(-0.10, -0.10, 0.25, 2.0);

// Base-frame pose of an object-frame state: the inverse of to_object_frame.
Pose from_object_frame(const ObjectState& s, const Eigen::Vector3d& object) {
  const double b = std::atan2(object.y(), object.x());
  return Pose(object.x() + std::cos(b) * s[0] - std::sin(b) * s[1],
              object.y() + std::sin(b) * s[0] + std::cos(b) * s[1], object.z() + s[2], s[3]);
}

struct HandData {
  std::vector<std::vector<TaskObject>> configs;  // per demo
  std::vector<BnirlInput> inputs;
  std::vector<ObjectState> heading;  // per input, the known subgoal its action heads for
  std::vector<bool> within;          // per input: it heads for a subgoal of its own object
};

// `demos` demos, each with the objects at other bearings and distances; in each, 4 cycles
// A B C at object 0, then 4 cycles D E at object 1. Every visit jitters by 1 cm and 0.02 rad.
HandData hand_data(int demos, std::uint64_t seed) {
  HandData h;
  h.configs.resize(static_cast<std::size_t>(demos));
  std::mt19937_64 rng(seed);
  auto gauss = [&rng] {  // Box-Muller on raw draws: portable
    const double u1 = (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  };
  std::vector<std::pair<std::size_t, ObjectState>> visits;
  for (int k = 0; k < 4; ++k) {
    for (const auto& s : {kA, kB, kC}) visits.emplace_back(0, s);
  }
  for (int k = 0; k < 4; ++k) {
    for (const auto& s : {kD, kE}) visits.emplace_back(1, s);
  }
  for (int d = 0; d < demos; ++d) {
    const double a = 0.3 * d;
    auto& objects = h.configs[static_cast<std::size_t>(d)];
    objects = {{"pile", Eigen::Vector3d(1.6 * std::cos(a), 1.6 * std::sin(a), 0.0)},
               {"truck", Eigen::Vector3d(1.4 * std::cos(a + 1.7), 1.4 * std::sin(a + 1.7), 0.2)}};
    std::vector<Pose> poses;
    for (const auto& [o, s] : visits) {
      ObjectState j = s;
      for (int c = 0; c < 3; ++c) j[c] += 0.01 * gauss();
      j[3] += 0.02 * gauss();
      poses.push_back(from_object_frame(j, objects[o].position));
    }
    for (std::size_t v = 0; v < visits.size(); ++v) {
      const std::size_t next = v + 1 < visits.size() ? v + 1 : v;
      h.inputs.push_back({poses[v], poses[next], objects});
      h.heading.push_back(visits[next].second);
      h.within.push_back(visits[next].first == visits[v].first);
    }
  }
  return h;
}

bool near(const ObjectState& a, const ObjectState& b, double tol_m, double tol_rad) {
  return (a.head<3>() - b.head<3>()).cwiseAbs().maxCoeff() <= tol_m &&
         std::abs(a[3] - b[3]) <= tol_rad;
}

const std::vector<ObjectState>& known() {
  static const std::vector<ObjectState> k = {kA, kB, kC, kD, kE};
  return k;
}

// BNIRL's subgoals are points g that actions head for: every known subgoal is the point of a
// partition of at least 5 pairs (within 1.5 cm and 0.04 rad per component; the jitter is 1 cm
// and 0.02 rad, and the point is drawn given all its members, so it lies near their centre),
// nearly all pairs that head for a known subgoal of their own object are assigned to the
// partition whose point it is (the pair that leaves for the other object has no such subgoal),
// and there are few stragglers.
void expect_recovers(const HandData& h, const BnirlResult& r) {
  ASSERT_EQ(r.assignment.size(), h.inputs.size());
  ASSERT_EQ(r.points.size(), r.subgoals.size());
  for (const ObjectState& k : known()) {
    bool found = false;
    for (std::size_t g = 0; g < r.subgoals.size(); ++g) {
      found |= r.subgoals[g].members >= 5 && near(r.points[g], k, 0.015, 0.04);
    }
    EXPECT_TRUE(found) << "no BNIRL subgoal point at " << k.transpose();
  }
  std::size_t right = 0, judged = 0;
  for (std::size_t i = 0; i < h.inputs.size(); ++i) {
    if (!h.within[i]) continue;
    ++judged;
    right += near(r.points[static_cast<std::size_t>(r.assignment[i])], h.heading[i], 0.02, 0.05);
  }
  EXPECT_GE(static_cast<double>(right), 0.95 * static_cast<double>(judged));
  EXPECT_LE(r.subgoals.size(), 9u);  // 5 known, a few stragglers allowed
}

// Each subgoal Gaussian is DPMIRL's fit of its members' start states (object frame): their mean
// and maximum-likelihood covariance plus DPMIRL's covariance floor.
void expect_gaussians_fit_members(const HandData& h, const BnirlResult& r) {
  const DpmirlParams dp;
  for (std::size_t g = 0; g < r.subgoals.size(); ++g) {
    std::vector<ObjectState> m;
    for (std::size_t i = 0; i < h.inputs.size(); ++i) {
      if (r.assignment[i] != static_cast<int>(g)) continue;
      const auto& in = h.inputs[i];
      ASSERT_EQ(nearest_object(in.start_pose, in.objects), r.subgoals[g].object);
      m.push_back(to_object_frame(in.start_pose, in.objects[r.subgoals[g].object].position));
    }
    ASSERT_EQ(m.size(), r.subgoals[g].members);
    ObjectState mean = ObjectState::Zero();
    for (const auto& x : m) mean += x / static_cast<double>(m.size());
    Eigen::Matrix4d cov = dp.covariance_floor.asDiagonal();
    for (const auto& x : m) cov += (x - mean) * (x - mean).transpose() / double(m.size());
    EXPECT_TRUE(r.subgoals[g].mean.isApprox(mean, 1e-9)) << g;
    EXPECT_TRUE(r.subgoals[g].covariance.isApprox(cov, 1e-9)) << g;
  }
}

TEST(Bnirl, RecoversHandMadeSubgoals) {
  const HandData h = hand_data(8, 11);
  const BnirlResult r = bnirl(h.inputs, 2, BnirlParams{}, DpmirlParams{});
  expect_recovers(h, r);
  expect_gaussians_fit_members(h, r);
  // Grouped by object, in object order; a point is the start state of the input it names.
  for (std::size_t g = 1; g < r.subgoals.size(); ++g) {
    EXPECT_LE(r.subgoals[g - 1].object, r.subgoals[g].object);
  }
  for (std::size_t g = 0; g < r.subgoals.size(); ++g) {
    const BnirlInput& in = h.inputs[r.point_input[g]];
    const ObjectState s = to_object_frame(in.start_pose, in.objects[r.subgoals[g].object].position);
    EXPECT_TRUE(r.points[g].isApprox(s, 1e-12));
  }
}

// The check above can fail: with a flat likelihood (alpha 0.01 /m, actions say nothing), the
// CRP alone partitions the pairs, into few large partitions that mix the known subgoals.
TEST(Bnirl, FlatLikelihoodDoesNotRecover) {
  const HandData h = hand_data(8, 11);
  BnirlParams flat;
  flat.alpha = 0.01;
  const BnirlResult r = bnirl(h.inputs, 2, flat, DpmirlParams{});
  std::size_t right = 0;
  for (std::size_t i = 0; i < h.inputs.size(); ++i) {
    right += near(r.points[static_cast<std::size_t>(r.assignment[i])], h.heading[i], 0.02, 0.05);
  }
  EXPECT_LT(static_cast<double>(right), 0.8 * static_cast<double>(h.inputs.size()));
}

// The sampler samples: after burn-in its log-posterior does not drift down (the mean of the
// second half of the kept sweeps is at least the first half's minus one standard deviation of
// the kept sweeps: the sweeps are correlated, so a standard error would be too tight), it moves
// (not one frozen value), it is far above a chain held at one partition per object, and the
// returned sample is the best kept one.
TEST(Bnirl, LogPosteriorDoesNotDecreaseAfterBurnIn) {
  const HandData h = hand_data(8, 11);
  BnirlParams params;
  params.iterations = 300;
  params.burn_in = 100;
  const BnirlResult r = bnirl(h.inputs, 2, params, DpmirlParams{});
  ASSERT_EQ(r.log_posterior.size(), 300u);
  ASSERT_EQ(r.partitions.size(), 300u);
  const auto mean = [&](std::size_t a, std::size_t b) {
    double s = 0.0;
    for (std::size_t t = a; t < b; ++t) s += r.log_posterior[t];
    return s / static_cast<double>(b - a);
  };
  const double first = mean(100, 200), second = mean(200, 300);
  double var = 0.0;
  for (std::size_t t = 100; t < 300; ++t) {
    var += (r.log_posterior[t] - mean(100, 300)) * (r.log_posterior[t] - mean(100, 300));
  }
  const double sd = std::sqrt(var / 200.0);
  EXPECT_GT(sd, 0.0) << "the chain never moved";
  EXPECT_GE(second, first - sd) << "first " << first << " sd " << sd;
  // One partition per object explains the actions badly: the chain leaves that start.
  BnirlParams one = params;
  one.crp_concentration = 1e-300;  // new partitions all but forbidden
  one.iterations = 2;
  one.burn_in = 0;
  const BnirlResult stuck = bnirl(h.inputs, 2, one, DpmirlParams{});
  EXPECT_EQ(stuck.partitions.back(), 2u);
  EXPECT_GT(first, stuck.log_posterior.back() + 100.0);
  // The returned sample is the maximum a-posteriori one after burn-in.
  ASSERT_GT(r.map_iteration, params.burn_in);
  EXPECT_EQ(r.partitions[static_cast<std::size_t>(r.map_iteration - 1)], r.subgoals.size());
  for (std::size_t t = 100; t < 300; ++t) {
    EXPECT_LE(r.log_posterior[t], r.log_posterior[static_cast<std::size_t>(r.map_iteration - 1)]);
  }
  EXPECT_GE(r.converged_iteration, 1);
  EXPECT_LE(r.converged_iteration, params.iterations);
}

TEST(Bnirl, SameSeedSameResultOtherSeedStillRecovers) {
  const HandData h = hand_data(8, 11);
  BnirlParams params;
  const BnirlResult a = bnirl(h.inputs, 2, params, DpmirlParams{});
  const BnirlResult b = bnirl(h.inputs, 2, params, DpmirlParams{});
  EXPECT_EQ(a.assignment, b.assignment);
  EXPECT_EQ(a.log_posterior, b.log_posterior);  // bit for bit
  EXPECT_EQ(a.point_input, b.point_input);
  ASSERT_EQ(a.subgoals.size(), b.subgoals.size());
  for (std::size_t g = 0; g < a.subgoals.size(); ++g) {
    EXPECT_EQ(a.subgoals[g].mean, b.subgoals[g].mean);
    EXPECT_EQ(a.subgoals[g].covariance, b.subgoals[g].covariance);
  }
  params.seed = 2;
  const BnirlResult c = bnirl(h.inputs, 2, params, DpmirlParams{});
  EXPECT_NE(a.log_posterior, c.log_posterior);  // another chain...
  expect_recovers(h, c);                        // ...to the same subgoals
}

TEST(Bnirl, BadParametersAreNamed) {
  const HandData h = hand_data(1, 3);
  auto message = [&](BnirlParams p, DpmirlParams s = {}) {
    try {
      (void)bnirl(h.inputs, 2, p, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  BnirlParams p;
  p.alpha = 0.0;
  EXPECT_NE(message(p).find("bnirl.alpha"), std::string::npos);
  p = {};
  p.crp_concentration = std::nan("");
  EXPECT_NE(message(p).find("bnirl.crp_concentration"), std::string::npos);
  p = {};
  p.iterations = 0;
  EXPECT_NE(message(p).find("bnirl.iterations"), std::string::npos);
  p = {};
  p.burn_in = p.iterations;
  EXPECT_NE(message(p).find("bnirl.burn_in"), std::string::npos);
  DpmirlParams s;
  s.pitch_weight = -1.0;
  EXPECT_NE(message({}, s).find("pitch_weight"), std::string::npos);
  EXPECT_THROW((void)bnirl(h.inputs, 3, BnirlParams{}, DpmirlParams{}), std::invalid_argument);
  EXPECT_THROW((void)bnirl(h.inputs, 0, BnirlParams{}, DpmirlParams{}), std::invalid_argument);
  EXPECT_TRUE(bnirl({}, 2, BnirlParams{}, DpmirlParams{}).subgoals.empty());
}

// Training selects the learner; the default is DPMIRL, and a BNIRL policy has the same shape
// (subgoals, a Pi row per subgoal, edges between valid subgoals).
TEST(Bnirl, TrainingSelectsTheSubgoalLearner) {
  EXPECT_EQ(PolicyParams{}.subgoal_method, SubgoalMethod::kDpmirl);
  const HandData h = hand_data(4, 5);
  RobotModel robot;
  robot.name = "one";
  robot.joints.resize(1);
  robot.joints[0].name = "j";
  SegmentationModel model;
  model.joints.resize(1);
  std::vector<SegmentedDemo> demos(h.configs.size());
  std::size_t at = 0;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    demos[d].name = "d" + std::to_string(d);
    demos[d].objects = h.configs[d];
    const std::size_t n = h.inputs.size() / demos.size();
    for (std::size_t i = 0; i < n; ++i, ++at) {
      Segment s;
      s.demo = d;
      s.begin = 2 * i;
      s.end = 2 * i + 2;
      s.primitive = static_cast<PrimitiveCode>(1 + i % 2);
      s.start_pose = h.inputs[at].start_pose;
      demos[d].segments.push_back(s);
      VelocityStats v;
      v.count = 2;
      v.mean = Eigen::VectorXd::Constant(1, i % 2 ? 0.5 : -0.5);
      v.m2 = Eigen::VectorXd::Zero(1);
      demos[d].velocity.push_back(v);
    }
  }
  PolicyParams params;
  params.subgoal_method = SubgoalMethod::kBnirl;
  TrainingReport report;
  const InstructionPolicy p = train_policy_from_segments(robot, model, demos, params, &report);
  EXPECT_EQ(p.subgoals.size(), report.bnirl.subgoals.size());
  EXPECT_EQ(report.dpmirl.assignment, report.bnirl.assignment);
  EXPECT_EQ(report.bnirl.log_posterior.size(), 200u);
  EXPECT_EQ(p.subgoal_counts.rows(), static_cast<Eigen::Index>(p.subgoals.size()));
  for (const SubgoalEdge& e : p.edges) {
    EXPECT_LT(e.from, p.subgoals.size());
    EXPECT_LT(e.to, p.subgoals.size());
  }
  const InstructionPolicy dp = train_policy_from_segments(robot, model, demos, {}, &report);
  EXPECT_TRUE(report.bnirl.log_posterior.empty());  // DPMIRL ran: no sampler trace
  EXPECT_GT(dp.subgoals.size(), 0u);
}

}  // namespace
}  // namespace coteach
