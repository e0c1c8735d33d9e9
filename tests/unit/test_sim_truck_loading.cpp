// Truck-loading scripted expert: determinism, consistency, phases and ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "coteach/core/dpmirl.hpp"
#include "coteach/core/primitive.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "sim_fixtures.hpp"

namespace coteach::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const SimulatedDataset& default_dataset() {
  static const SimulatedDataset ds = simulate_truck_loading(default_excavator(), SimOptions{});
  return ds;
}

void expect_same_demo(const SimulatedDemo& a, const SimulatedDemo& b) {
  EXPECT_EQ(a.demo.name, b.demo.name);
  EXPECT_EQ(a.demo.time, b.demo.time);
  EXPECT_EQ(a.demo.position, b.demo.position);
  EXPECT_EQ(a.demo.velocity, b.demo.velocity);
  EXPECT_EQ(a.demo.pose, b.demo.pose);
  EXPECT_EQ(a.true_velocity, b.true_velocity);
  EXPECT_EQ(a.true_primitive, b.true_primitive);
  EXPECT_EQ(a.phase, b.phase);
  ASSERT_EQ(a.demo.objects.size(), b.demo.objects.size());
  for (std::size_t o = 0; o < a.demo.objects.size(); ++o) {
    EXPECT_EQ(a.demo.objects[o].position, b.demo.objects[o].position);
  }
}

int phase_index(const SimulatedDataset& ds, const std::string& name) {
  for (std::size_t p = 0; p < ds.phase_names.size(); ++p) {
    if (ds.phase_names[p] == name) return static_cast<int>(p);
  }
  ADD_FAILURE() << "no phase " << name;
  return -1;
}

TEST(SimTruckLoading, PhasesAndObjects) {
  const SimulatedDataset& ds = default_dataset();
  EXPECT_EQ(ds.phase_names,
            (std::vector<std::string>{"lower_pile", "reach", "dig", "lift", "swing_to_truck",
                                      "lower_truck", "dump", "raise", "swing_to_pile"}));
  EXPECT_EQ(ds.phase_names, truck_loading_phases());
  EXPECT_EQ(ds.object_names, (std::vector<std::string>{"pile", "truck"}));
  EXPECT_EQ(ds.phase_objects, (std::vector<std::size_t>{0, 0, 0, 0, 0, 1, 1, 1, 1}));
  EXPECT_EQ(ds.robot.name, "excavator-1-14");
  ASSERT_EQ(ds.demos.size(), 6u);
  for (std::size_t i = 0; i < ds.demos.size(); ++i) {
    EXPECT_EQ(ds.demos[i].demo.name, "demo_00" + std::to_string(i));
  }
}

TEST(SimTruckLoading, Invariants) {
  const RobotModel robot = default_excavator();
  test::expect_dataset_invariants(robot, default_dataset(), 5, 0.002);
  SimOptions o;
  o.demos = 2;
  o.cycles = 2;
  o.seed = 99;
  test::expect_dataset_invariants(robot, simulate_truck_loading(robot, o), 2, 0.002);
}

TEST(SimTruckLoading, PlacementsFollowTheTaskRanges) {
  SimOptions o;
  o.demos = 40;
  o.cycles = 1;
  const SimulatedDataset ds = simulate_truck_loading(default_excavator(), o);
  std::set<double> distinct;
  for (const SimulatedDemo& sd : ds.demos) {
    const Eigen::Vector3d pile = sd.demo.objects[0].position;
    const Eigen::Vector3d truck = sd.demo.objects[1].position;
    const double pile_bearing = std::atan2(pile.y(), pile.x());
    const double truck_bearing = std::atan2(truck.y(), truck.x());
    EXPECT_GE(pile_bearing, -25 * kDeg);
    EXPECT_LE(pile_bearing, 25 * kDeg);
    EXPECT_GE(pile.head<2>().norm(), 0.42);
    EXPECT_LE(pile.head<2>().norm(), 0.56);
    EXPECT_EQ(pile.z(), 0.0);
    EXPECT_GE(truck_bearing, 60 * kDeg);
    EXPECT_LE(truck_bearing, 115 * kDeg);
    EXPECT_GE(truck.head<2>().norm(), 0.38);
    EXPECT_LE(truck.head<2>().norm(), 0.52);
    EXPECT_EQ(truck.z(), 0.12);
    distinct.insert(pile.x());
    EXPECT_GE(sd.speed_factor, 0.85);
    EXPECT_LE(sd.speed_factor, 1.15);
  }
  EXPECT_EQ(distinct.size(), ds.demos.size());  // a novel configuration per demo
}

TEST(SimTruckLoading, Deterministic) {
  const RobotModel robot = default_excavator();
  SimOptions o;
  o.demos = 3;
  o.cycles = 3;
  const SimulatedDataset a = simulate_truck_loading(robot, o);
  const SimulatedDataset b = simulate_truck_loading(robot, o);
  for (std::size_t i = 0; i < 3; ++i) expect_same_demo(a.demos[i], b.demos[i]);

  // Demo i does not depend on how many demos are simulated.
  o.demos = 6;
  const SimulatedDataset six = simulate_truck_loading(robot, o);
  for (std::size_t i = 0; i < 3; ++i) expect_same_demo(a.demos[i], six.demos[i]);

  // Another seed gives other data.
  o.demos = 3;
  o.seed = 2;
  const SimulatedDataset c = simulate_truck_loading(robot, o);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NE(a.demos[i].demo.objects[0].position, c.demos[i].demo.objects[0].position);
    EXPECT_NE(a.demos[i].demo.size(), 0u);
  }
  EXPECT_NE(a.demos[0].demo.position.rows() == c.demos[0].demo.position.rows() &&
                a.demos[0].demo.position == c.demos[0].demo.position,
            true);
}

TEST(SimTruckLoading, NoiseOnlyChangesTheRecording) {
  const RobotModel robot = default_excavator();
  SimOptions o;
  o.demos = 2;
  o.cycles = 2;
  const SimulatedDataset noisy = simulate_truck_loading(robot, o);
  o.position_noise = 0.0;
  o.velocity_noise = 0.0;
  const SimulatedDataset clean = simulate_truck_loading(robot, o);
  for (std::size_t i = 0; i < 2; ++i) {
    const SimulatedDemo& n = noisy.demos[i];
    const SimulatedDemo& c = clean.demos[i];
    EXPECT_EQ(n.true_position, c.true_position);
    EXPECT_EQ(n.true_primitive, c.true_primitive);
    EXPECT_EQ(c.demo.position, c.true_position);
    EXPECT_EQ(c.demo.velocity, c.true_velocity);
    // White noise with the requested standard deviations.
    const Eigen::ArrayXXd dq = (n.demo.position - n.true_position).array();
    const Eigen::ArrayXXd dv = (n.demo.velocity - n.true_velocity).array();
    const double count = static_cast<double>(dq.size());
    EXPECT_NEAR(std::sqrt(dq.square().sum() / count), 0.002, 0.0002);
    EXPECT_NEAR(std::sqrt(dv.square().sum() / count), 0.02, 0.002);
    EXPECT_NEAR(dq.sum() / count, 0.0, 0.0002);
  }
}

// The same primitive at both objects, followed by different primitives: the premise of a
// context-aware policy.
TEST(SimTruckLoading, SharedPrimitivesAtPileAndTruck) {
  const SimulatedDataset& ds = default_dataset();
  const PrimitiveCode boom_down = primitive_from_string("2322", 4);
  const PrimitiveCode boom_up = primitive_from_string("2122", 4);
  const PrimitiveCode still = stationary_primitive(4);
  std::map<std::string, std::size_t> boom_down_in, boom_up_in;
  std::map<std::string, std::map<PrimitiveCode, int>> successor;  // after a boom-down run
  for (const SimulatedDemo& sd : ds.demos) {
    for (std::size_t i = 0; i < sd.demo.size(); ++i) {
      const std::string& phase = ds.phase_names[static_cast<std::size_t>(sd.phase[i])];
      if (sd.true_primitive[i] == boom_down) ++boom_down_in[phase];
      if (sd.true_primitive[i] == boom_up) ++boom_up_in[phase];
    }
    for (const PhaseStart& ps : sd.phase_starts) {
      const std::string& phase = ds.phase_names[static_cast<std::size_t>(ps.phase)];
      if (phase != "lower_pile" && phase != "lower_truck") continue;
      std::size_t i = ps.sample;
      while (i < sd.demo.size() && sd.true_primitive[i] != boom_down) ++i;
      while (i < sd.demo.size() && sd.true_primitive[i] == boom_down) ++i;
      while (i < sd.demo.size() && sd.true_primitive[i] == still) ++i;
      ASSERT_LT(i, sd.demo.size());
      ++successor[phase][sd.true_primitive[i]];
    }
  }
  EXPECT_GT(boom_down_in["lower_pile"], 0u);
  EXPECT_GT(boom_down_in["lower_truck"], 0u);
  EXPECT_GT(boom_up_in["lift"], 0u);
  EXPECT_GT(boom_up_in["raise"], 0u);

  auto most_frequent = [](const std::map<PrimitiveCode, int>& m) {
    PrimitiveCode best = 0;
    int n = -1;
    for (const auto& [code, count] : m) {
      if (count > n) {
        n = count;
        best = code;
      }
    }
    return best;
  };
  // At the pile the arm reaches out (2212); at the truck the bucket dumps (22x1).
  EXPECT_EQ(primitive_to_string(most_frequent(successor["lower_pile"]), 4), "2212");
  const std::string at_truck = primitive_to_string(most_frequent(successor["lower_truck"]), 4);
  EXPECT_TRUE(at_truck == "2221" || at_truck == "2211") << at_truck;
}

// Each phase shows the primitives it is scripted to produce: after the first 0.2 s (when the
// previous phase may still be finishing) only the phase's own joints move, in its direction.
TEST(SimTruckLoading, PhasesMoveTheirScriptedJoints) {
  const SimulatedDataset& ds = default_dataset();
  // Per phase: the class each joint may show (2 = must hold still).
  const std::map<std::string, std::string> allowed = {
      {"lower_pile", "2322"}, {"reach", "2212"},          {"dig", "2233"},
      {"lift", "2122"},       {"swing_to_truck", "1122"}, {"lower_truck", "2322"},
      {"dump", "2211"},       {"raise", "2122"},          {"swing_to_pile", "3322"}};
  std::map<std::string, std::map<std::string, int>> overall;  // occurrences showing a primitive
  for (const SimulatedDemo& sd : ds.demos) {
    for (std::size_t k = 0; k < sd.phase_starts.size(); ++k) {
      const PhaseStart& ps = sd.phase_starts[k];
      const std::string& name = ds.phase_names[static_cast<std::size_t>(ps.phase)];
      const std::string& mask = allowed.at(name);
      const std::size_t end =
          k + 1 < sd.phase_starts.size() ? sd.phase_starts[k + 1].sample : sd.demo.size();
      std::set<std::string> seen;
      for (std::size_t i = ps.sample + 5; i < end; ++i) {
        const std::string p = primitive_to_string(sd.true_primitive[i], 4);
        for (std::size_t j = 0; j < 4; ++j) {
          ASSERT_TRUE(p[j] == '2' || p[j] == mask[j])
              << sd.demo.name << " " << name << " cycle " << ps.cycle << ": " << p;
        }
        seen.insert(p);
      }
      // The phase's main primitive shows up in every occurrence.
      const std::map<std::string, std::vector<std::string>> main = {
          {"dig", {"2233", "2232", "2223"}},
          {"dump", {"2221", "2211"}},
          {"swing_to_truck", {"1222", "1122"}},
          {"swing_to_pile", {"3222", "3322"}}};
      const auto it = main.find(name);
      const std::vector<std::string> expected = it == main.end() ? std::vector{mask} : it->second;
      bool found = false;
      for (const std::string& e : expected) found = found || seen.count(e) > 0;
      EXPECT_TRUE(found) << sd.demo.name << " " << name << " cycle " << ps.cycle;
      for (const std::string& p : seen) ++overall[name][p];
    }
  }
  // Overlapping joints: the scripted combinations occur.
  EXPECT_GT(overall["dig"]["2233"], 0);
  EXPECT_GT(overall["dump"]["2211"], 0);
  EXPECT_GT(overall["swing_to_truck"]["1122"], 20);  // boom still rising as the swing starts
  EXPECT_GT(overall["swing_to_truck"]["1222"], 25);
  EXPECT_GT(overall["swing_to_pile"]["3222"], 25);
  EXPECT_GT(overall["swing_to_pile"]["3322"], 20);  // boom lowering as the swing ends
}

TEST(SimTruckLoading, WaypointsAreReachedInTheObjectFrames) {
  const SimulatedDataset& ds = default_dataset();
  const int dig = phase_index(ds, "dig");
  const int lower_truck = phase_index(ds, "lower_truck");
  const int dump = phase_index(ds, "dump");
  // Over the bed: inside its half length along the truck's radial axis (0.09 m).
  const double bed = PlantParams{}.bed_half_length;
  for (const SimulatedDemo& sd : ds.demos) {
    for (const PhaseStart& ps : sd.phase_starts) {
      if (ps.phase == dig) {
        // Lowering and reaching compose exactly to the IK solution of the dig entry.
        EXPECT_NEAR(ps.start_waypoint.x(), 0.10, 0.045);
        EXPECT_NEAR(ps.start_waypoint.y(), 0.0, 0.045);
        EXPECT_NEAR(ps.start_waypoint.z(), 0.04, 0.045);
        EXPECT_NEAR(ps.start_waypoint[3], -1.1, 0.2);
        // The fill point: closer to the robot, bucket curled.
        EXPECT_NEAR(ps.end_waypoint.x(), -0.06, 0.045);
        EXPECT_NEAR(ps.end_waypoint.z(), 0.02, 0.045);
        EXPECT_LT(ps.end_waypoint[3], ps.start_waypoint[3] - 0.5);
      }
      if (ps.phase == lower_truck) {  // above the truck bed
        EXPECT_LT(std::abs(ps.start_waypoint.x()), bed);
        EXPECT_NEAR(ps.start_waypoint.z(), 0.12, 0.05);
      }
      if (ps.phase == dump) {
        EXPECT_LT(std::abs(ps.start_waypoint.x()), bed);
        EXPECT_NEAR(ps.start_waypoint.z(), 0.05, 0.05);
        EXPECT_GT(ps.end_waypoint[3], ps.start_waypoint[3] + 0.15);  // bucket opened, arm out
      }
    }
  }
}

// The expert loads the truck: every cycle of every demo, replayed through the world's task rules
// (TruckMonitor), picks a load up and dumps it on the bed. Open loop, its timing can carry a
// release past the bed's end; such a demo is drawn again. Seed 7 is one where, drawn once, 9 of
// its 29 loads went off the bed.
TEST(SimTruckLoading, TheExpertDumpsEveryLoadOnTheBed) {
  const RobotModel robot = default_excavator();
  for (const std::uint64_t seed : {1u, 7u}) {
    SCOPED_TRACE(seed);
    SimOptions o;
    o.seed = seed;
    const SimulatedDataset ds = simulate_truck_loading(robot, o);
    std::size_t pickups = 0, dumps = 0, spills = 0;
    for (const SimulatedDemo& sd : ds.demos) {
      TruckMonitor monitor(robot, PlantParams{});
      TruckTask task;
      task.pile = sd.demo.objects.at(0).position;
      task.truck = sd.demo.objects.at(1).position;
      task.start = sd.true_position.row(0).transpose();
      monitor.reset(task);
      for (Eigen::Index i = 1; i < sd.true_position.rows(); ++i) {
        const Eigen::VectorXd q = sd.true_position.row(i).transpose();
        const Eigen::VectorXd v = sd.true_velocity.row(i).transpose();
        switch (monitor.update(q.data(), v.data(), 1.0 / robot.sample_rate)) {
          case PlantEvent::kPickup: ++pickups; break;
          case PlantEvent::kDump: ++dumps; break;
          case PlantEvent::kSpill: ++spills; break;
          case PlantEvent::kNone: break;
        }
      }
    }
    EXPECT_EQ(pickups, o.demos * o.cycles);
    EXPECT_EQ(dumps, o.demos * o.cycles);
    EXPECT_EQ(spills, 0u);
  }
}

TEST(SimTruckLoading, GroundTruthSubgoals) {
  const SimulatedDataset& ds = default_dataset();
  const auto gt = ground_truth_subgoals(ds);
  ASSERT_EQ(gt.size(), ds.phase_names.size());
  for (std::size_t p = 0; p < gt.size(); ++p) {
    EXPECT_EQ(gt[p].phase, ds.phase_names[p]);
    EXPECT_EQ(gt[p].phase_index, static_cast<int>(p));
    EXPECT_EQ(gt[p].object, p < 5 ? "pile" : "truck");
    EXPECT_EQ(gt[p].count, 6u * 5u);
    // The true pose at a phase start stays close to the planned one (the previous phase may
    // still be finishing), so the mean matches the mean planned start waypoint.
    ObjectState planned = ObjectState::Zero();
    for (const SimulatedDemo& sd : ds.demos) {
      for (const PhaseStart& ps : sd.phase_starts) {
        if (ps.phase == static_cast<int>(p)) planned += ps.start_waypoint;
      }
    }
    planned /= static_cast<double>(gt[p].count);
    EXPECT_LT((gt[p].mean.head<3>() - planned.head<3>()).norm(), 0.03) << gt[p].phase;
    EXPECT_NEAR(gt[p].mean[3], planned[3], 0.15) << gt[p].phase;
    EXPECT_LT(gt[p].stddev.head<3>().maxCoeff(), 0.05) << gt[p].phase;
  }
  // Subgoals are near their object: the nearest-object rule of DPMIRL agrees with the script.
  for (const SimulatedDemo& sd : ds.demos) {
    for (const PhaseStart& ps : sd.phase_starts) {
      const Pose pose = sd.true_pose.row(static_cast<Eigen::Index>(ps.sample)).transpose();
      EXPECT_EQ(nearest_object(pose, sd.demo.objects), ps.object)
          << sd.demo.name << " " << ds.phase_names[static_cast<std::size_t>(ps.phase)];
    }
  }
}

TEST(SimTruckLoading, TimingIsHumanLike) {
  const SimulatedDataset& ds = default_dataset();
  const PrimitiveCode still = stationary_primitive(4);
  for (const SimulatedDemo& sd : ds.demos) {
    const double duration = sd.demo.time.back();
    EXPECT_GT(duration / 5.0, 8.0);  // [s] per cycle
    EXPECT_LT(duration / 5.0, 25.0);
    std::size_t stationary = 0;
    for (PrimitiveCode p : sd.true_primitive) stationary += p == still;
    const double fraction = static_cast<double>(stationary) / static_cast<double>(sd.demo.size());
    EXPECT_GT(fraction, 0.03);
    EXPECT_LT(fraction, 0.3);
  }
}

TEST(SimTruckLoading, ScaledExcavatorMakesTheSameMotions) {
  RobotModel big = default_excavator();
  for (JointSpec& j : big.joints) j.origin *= 10.0;
  big.tool *= 10.0;
  SimOptions o;
  o.demos = 2;
  o.cycles = 2;
  const SimulatedDataset a = simulate_truck_loading(default_excavator(), o);
  const SimulatedDataset b = simulate_truck_loading(big, o);
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(a.demos[i].demo.size(), b.demos[i].demo.size());
    EXPECT_LT((a.demos[i].true_position - b.demos[i].true_position).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT(
        (10.0 * a.demos[i].demo.objects[1].position - b.demos[i].demo.objects[1].position).norm(),
        1e-9);
  }
}

TEST(SimTruckLoading, RejectsOtherRobotsAndBadOptions) {
  EXPECT_THROW(simulate_truck_loading(test::two_joint_robot(), SimOptions{}),
               std::invalid_argument);
  EXPECT_THROW(simulate_truck_loading(test::six_joint_robot(), SimOptions{}),
               std::invalid_argument);
  SimOptions o;
  o.cycles = 0;
  EXPECT_THROW(simulate_truck_loading(default_excavator(), o), std::invalid_argument);
  o = SimOptions{};
  o.position_noise = -1.0;
  EXPECT_THROW(simulate_truck_loading(default_excavator(), o), std::invalid_argument);
  o = SimOptions{};
  o.demos = 0;
  EXPECT_TRUE(simulate_truck_loading(default_excavator(), o).demos.empty());
}

TEST(SimTruckLoading, TruePrimitiveThreshold) {
  const RobotModel r = default_excavator();
  const double v[4] = {0.041, 0.029, -0.041, -0.059};  // thresholds 0.04, 0.03, 0.04, 0.06
  EXPECT_EQ(primitive_to_string(true_primitive(r, v), 4), "1232");
}

}  // namespace
}  // namespace coteach::sim
