// The second world: backhoe kinematics and conventions, the DragJudge rules on hand-made joint
// trajectories, the closed-loop expert (every cycle loads the truck), determinism, the World
// entry point, and the offline pipeline trained on backhoe demonstrations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "coteach/core/evaluation.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/backhoe.hpp"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/numeric_ik.hpp"
#include "coteach/sim/random.hpp"
#include "coteach/sim/world.hpp"
#include "temp_dir.hpp"

namespace coteach::sim {
namespace {

namespace fs = std::filesystem;
constexpr std::size_t kSwing = 0, kBoom = 1, kArm = 2, kBucket = 3;

const RobotModel& robot() {
  static const RobotModel r = backhoe();
  return r;
}

// A few backhoe demos shared by the expert tests (5 cycles each, default options).
const SimulatedDataset& demos() {
  static const SimulatedDataset ds = [] {
    SimOptions o;
    o.demos = 4;
    o.seed = 3;
    return simulate_backhoe(o);
  }();
  return ds;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---------------------------------------------------------------------------------------------
// Robot

TEST(BackhoeRobot, MatchesTheConfigFile) {
  const fs::path file = fs::path(COTEACH_SOURCE_DIR) / "config" / "robots" / "backhoe.yaml";
  EXPECT_EQ(io::robot_to_yaml(io::load_robot(file)), io::robot_to_yaml(backhoe()));
}

TEST(BackhoeRobot, DiffersFromTheReferenceRobot) {
  const RobotModel ref = default_excavator();
  const RobotModel& b = robot();
  EXPECT_EQ(b.sample_rate, 30.0);
  ASSERT_EQ(b.dof(), 4u);
  EXPECT_NE(b.joints[0].origin, ref.joints[0].origin);  // base offset of the swing ring
  EXPECT_NE(b.joints[0].origin.x(), 0.0);
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_NE(b.joints[j].min_position, ref.joints[j].min_position) << j;
    EXPECT_NE(b.joints[j].max_velocity, ref.joints[j].max_velocity) << j;
  }
  EXPECT_NE(b.joints[kArm].origin, ref.joints[kArm].origin);
  // Boom / arm proportions differ, not just the scale.
  const double ratio_b = b.joints[kArm].origin.norm() / b.joints[kBucket].origin.norm();
  const double ratio_r = ref.joints[kArm].origin.norm() / ref.joints[kBucket].origin.norm();
  EXPECT_GT(std::abs(ratio_b - ratio_r), 0.1);
  // The analytic IK only accepts the reference sign convention.
  EXPECT_FALSE(excavator_geometry(b).has_value());
  EXPECT_THROW(excavator_ik(b, Eigen::Vector3d(0.4, 0, 0), -1.0), std::invalid_argument);
}

TEST(BackhoeRobot, BucketPositiveCurls) {
  const RobotModel& b = robot();
  EXPECT_EQ(b.joints[kBucket].positive_action, "bucket curl");
  EXPECT_EQ(b.joints[kBucket].negative_action, "bucket dump");
  Eigen::VectorXd q(4);
  q << 0.3, 0.2, -1.3, 0.4;
  // pitch = boom + arm - bucket: curling (+) turns the tip down and back.
  EXPECT_NEAR(b.forward_kinematics(q)[3], 0.2 - 1.3 - 0.4, 1e-12);
  Eigen::VectorXd curled = q;
  curled[kBucket] += 0.2;
  EXPECT_LT(b.forward_kinematics(curled)[3], b.forward_kinematics(q)[3]);
  // On the reference robot the same joint motion opens the bucket.
  const RobotModel ref = default_excavator();
  EXPECT_GT(ref.forward_kinematics(curled)[3], ref.forward_kinematics(q)[3]);
}

TEST(BackhoeRobot, SwingTurnsAboutTheOffsetSwingAxis) {
  const RobotModel& b = robot();
  Eigen::VectorXd q(4);
  q << 0.0, 0.2, -1.3, 0.4;
  const Eigen::Vector2d axis = b.joints[kSwing].origin.head<2>();
  const Pose p0 = b.forward_kinematics(q);
  q[kSwing] = 1.0;
  const Pose p1 = b.forward_kinematics(q);
  EXPECT_NEAR((p0.head<2>() - axis).norm(), (p1.head<2>() - axis).norm(), 1e-12);
  EXPECT_GT(std::abs(p0.head<2>().norm() - p1.head<2>().norm()), 1e-3);  // not about the origin
  EXPECT_NEAR(p0.z(), p1.z(), 1e-12);
}

// Stick right on the bucket axis dumps on both robots, although the joint signs differ.
TEST(BackhoeRobot, PatternsDumpWithTheRightStickToTheRight) {
  for (const char* name : {"iso", "sae"}) {
    for (const RobotModel& r : {robot(), default_excavator()}) {
      const ControlPattern* p = r.find_pattern(name);
      ASSERT_NE(p, nullptr) << name;
      bool found = false;
      for (const StickAxis& a : p->axes) {
        if (a.joint != kBucket) continue;
        found = true;
        EXPECT_EQ(a.stick, "right");
        EXPECT_EQ(a.axis, "x");
        const double velocity = a.sign * 1.0;  // deflection +1 = right
        const std::string& action = velocity > 0 ? r.joints[kBucket].positive_action
                                                 : r.joints[kBucket].negative_action;
        EXPECT_EQ(action, "bucket dump") << r.name << " " << name;
      }
      EXPECT_TRUE(found);
    }
  }
  // And through the plant: full right deflection drives the backhoe's bucket negative.
  auto plant = make_backhoe_plant(robot(), "iso");
  TruckTask task = draw_backhoe_task(1);
  plant->reset(task);
  const double right_x[4] = {0.0, 0.0, 0.0, 1.0};  // iso axes: swing, arm, boom, bucket
  for (int i = 0; i < 10; ++i) plant->step(right_x);
  EXPECT_LT(plant->velocity()[kBucket], -0.5 * robot().joints[kBucket].max_velocity);
  EXPECT_NEAR(plant->sample_period(), 1.0 / 30.0, 1e-15);
}

TEST(BackhoeRobot, NumericIkRoundTrips) {
  const RobotModel& b = robot();
  Rng rng(5);
  int solved = 0;
  for (int k = 0; k < 50; ++k) {
    Eigen::VectorXd q(4);
    q << rng.uniform(-2.0, 2.0), rng.uniform(-0.5, 0.9), rng.uniform(-2.2, -0.7),
        rng.uniform(-0.6, 1.8);
    const Pose target = b.forward_kinematics(q);
    Eigen::VectorXd seed = q;
    for (Eigen::Index j = 0; j < 4; ++j) seed[j] += rng.uniform(-0.15, 0.15);
    const auto sol = pose_ik(b, target, seed);
    ASSERT_TRUE(sol) << "from " << q.transpose();
    ++solved;
    const Pose p = b.forward_kinematics(*sol);
    EXPECT_LT((p.head<3>() - target.head<3>()).norm(), 1e-5);
    EXPECT_NEAR(p[3], target[3], 1e-4);
  }
  EXPECT_EQ(solved, 50);
  // Out of reach: no solution.
  Eigen::VectorXd seed(4);
  seed << 0.0, 0.3, -1.4, 0.6;
  EXPECT_FALSE(pose_ik(b, Pose(2.0, 0.0, 0.0, -1.0), seed));
}

// ---------------------------------------------------------------------------------------------
// DragJudge on hand-made trajectories: tool paths through pose_ik, fed sample by sample.

class DragRules : public ::testing::Test {
 protected:
  void SetUp() override {
    task_.pile = Eigen::Vector3d(0.37, 0.0, 0.0);
    task_.truck = Eigen::Vector3d(-0.05, -0.36, 0.09);
    q_ = ik(task_.pile + Eigen::Vector3d(0.065, 0.0, 0.0), -1.55, seed(0.0));
    task_.start = q_;
    judge_.reset(task_);
  }

  static Eigen::VectorXd seed(double swing) {
    Eigen::VectorXd s(4);
    s << swing, 0.3, -1.4, 0.6;
    return s;
  }
  static Eigen::VectorXd ik(const Eigen::Vector3d& tip, double pitch, const Eigen::VectorXd& s) {
    const auto q = pose_ik(robot(), Pose(tip.x(), tip.y(), tip.z(), pitch), s);
    EXPECT_TRUE(q) << tip.transpose() << " pitch " << pitch;
    return q ? *q : s;
  }
  // Moves the tool in a straight line to tip (pitch interpolated) in `steps` samples; returns the
  // events in order (kNone left out).
  std::vector<PlantEvent> move_tool(const Eigen::Vector3d& tip, double pitch, int steps) {
    const Pose from = robot().forward_kinematics(q_);
    std::vector<PlantEvent> events;
    for (int i = 1; i <= steps; ++i) {
      const double s = static_cast<double>(i) / steps;
      const Eigen::Vector3d p = from.head<3>() + s * (tip - from.head<3>());
      q_ = ik(p, from[3] + s * (pitch - from[3]), q_);
      feed(events);
    }
    return events;
  }
  // Turns one joint by delta [rad] in `steps` samples.
  std::vector<PlantEvent> turn(std::size_t joint, double delta, int steps) {
    std::vector<PlantEvent> events;
    for (int i = 0; i < steps; ++i) {
      q_[static_cast<Eigen::Index>(joint)] += delta / steps;
      feed(events);
    }
    return events;
  }
  void feed(std::vector<PlantEvent>& events) {
    const Eigen::VectorXd qdot = Eigen::VectorXd::Zero(4);  // the rules read positions only
    const PlantEvent e = judge_.update(q_.data(), qdot.data(), kDt);
    if (e != PlantEvent::kNone) events.push_back(e);
  }
  // Drags the tool toward the machine by `length` [m] along the pile's radial axis, at depth z.
  std::vector<PlantEvent> drag(double length, double z = 0.0) {
    const Eigen::Vector3d start = robot().forward_kinematics(q_).head<3>();
    const Eigen::Vector3d dir = -task_.pile.normalized();
    const Eigen::Vector3d end(start.x() + length * dir.x(), start.y() + length * dir.y(), z);
    return move_tool(end, -1.9, 30);
  }
  // Leaves the dig zone upward.
  std::vector<PlantEvent> lift() { return turn(kBoom, 0.45, 15); }

  static constexpr double kDt = 1.0 / 30.0;
  DragParams params_ = backhoe_drag_params();
  DragJudge judge_{robot(), params_};
  TruckTask task_;
  Eigen::VectorXd q_;
};

using Events = std::vector<PlantEvent>;

TEST_F(DragRules, ADragThatFillsAndACurlThatRetains) {
  ASSERT_TRUE(judge_.in_dig_zone());
  EXPECT_EQ(drag(0.09), Events{});
  EXPECT_TRUE(judge_.full());
  EXPECT_FALSE(judge_.loaded());
  ASSERT_LT(q_[kBucket], params_.retain_curl);
  // Curl in steps: the pickup comes on the first sample past the absolute curl angle.
  Events events;
  while (events.empty() && q_[kBucket] < 2.0) {
    q_[kBucket] += 0.01;
    feed(events);
  }
  ASSERT_EQ(events, Events{PlantEvent::kPickup});
  EXPECT_GE(q_[kBucket], params_.retain_curl);
  EXPECT_LT(q_[kBucket] - 0.01, params_.retain_curl);
  EXPECT_TRUE(judge_.loaded());
  EXPECT_TRUE(judge_.in_dig_zone());
  EXPECT_EQ(lift(), Events{});  // a retained load stays in the bucket
  EXPECT_TRUE(judge_.loaded());
}

TEST_F(DragRules, TheFillNeedsTheFullDragLength) {
  // Just short of drag_length: not full.
  EXPECT_EQ(drag(params_.drag_length - 0.01), Events{});
  EXPECT_FALSE(judge_.full());
  EXPECT_NEAR(judge_.drag(), params_.drag_length - 0.01, 2e-3);
  // Curling about the tip (the tip stays put, so nothing more is dragged) past the retaining
  // angle keeps nothing.
  const Eigen::Vector3d tip = robot().forward_kinematics(q_).head<3>();
  EXPECT_EQ(move_tool(tip, -2.7, 20), Events{});
  EXPECT_GE(q_[kBucket], params_.retain_curl);
  EXPECT_FALSE(judge_.loaded());
  EXPECT_FALSE(judge_.full());
  // Leaving the zone loses the partial drag silently.
  EXPECT_EQ(lift(), Events{});
  EXPECT_FALSE(judge_.in_dig_zone());
  EXPECT_EQ(judge_.drag(), 0.0);
}

TEST_F(DragRules, DraggingAboveTheDragHeightDoesNotFill) {
  EXPECT_EQ(move_tool(robot().forward_kinematics(q_).head<3>() +
                          Eigen::Vector3d(0, 0, params_.drag_height + 0.015),
                      -1.55, 10),
            Events{});
  ASSERT_TRUE(judge_.in_dig_zone());
  EXPECT_EQ(drag(0.09, params_.drag_height + 0.015), Events{});
  EXPECT_FALSE(judge_.full());
  EXPECT_LT(judge_.drag(), 1e-6);  // what the straight lift's rounding left
}

TEST_F(DragRules, PushingAwayFromTheMachineDoesNotFill) {
  q_ = ik(task_.pile + Eigen::Vector3d(-0.05, 0.0, 0.0), -1.9, seed(0.0));
  task_.start = q_;
  judge_.reset(task_);
  EXPECT_EQ(move_tool(task_.pile + Eigen::Vector3d(0.07, 0.0, 0.0), -1.55, 30), Events{});
  EXPECT_FALSE(judge_.full());
}

TEST_F(DragRules, AFullBucketNotCurledSpillsWhenLeavingTheZone) {
  EXPECT_EQ(drag(0.09), Events{});
  ASSERT_TRUE(judge_.full());
  Events events;
  double exit_z = 0.0;  // [m] tool height on the sample the spill is reported
  while (events.empty() && q_[kBoom] < 1.0) {
    q_[kBoom] += 0.01;
    feed(events);
    exit_z = judge_.pose().z();
  }
  EXPECT_EQ(events, Events{PlantEvent::kSpill});
  EXPECT_FALSE(judge_.in_dig_zone());
  EXPECT_GT(exit_z - task_.pile.z(), params_.zone_height);
  EXPECT_LT(exit_z - task_.pile.z(), params_.zone_height + 0.01);
  EXPECT_FALSE(judge_.full());
  EXPECT_FALSE(judge_.loaded());
  EXPECT_NEAR(judge_.last_dump_height(), exit_z - task_.truck.z(), 1e-12);
  EXPECT_EQ(lift(), Events{});  // once
}

class DragRelease : public DragRules {
 protected:
  void SetUp() override {
    DragRules::SetUp();
    drag(0.09);
    Events e = turn(kBucket, params_.retain_curl + 0.2 - q_[kBucket], 15);
    ASSERT_EQ(e, Events{PlantEvent::kPickup});
    ASSERT_EQ(lift(), Events{});
  }
  // Carries the load to `where` (base frame) at carry pitch -2.5, then opens the bucket 0.02 rad
  // a sample until something happens; returns the events and the pitch before the release.
  Events carry_and_open(const Eigen::Vector3d& where, double* pitch_before) {
    q_ = ik(where, -2.5, seed(std::atan2(where.y(), where.x())));
    Events events;
    feed(events);
    EXPECT_EQ(events, Events{});
    while (events.empty() && q_[kBucket] > robot().joints[kBucket].min_position) {
      *pitch_before = judge_.pose()[3];
      q_[kBucket] -= 0.02;
      feed(events);
    }
    return events;
  }
};

TEST_F(DragRelease, OpeningOverTheBedDumps) {
  double before = 0.0;
  const Eigen::Vector3d above = task_.truck + Eigen::Vector3d(0.0, 0.0, 0.08);
  // The tip 0.06 m short of the centre at the carry pitch: opening swings it out over the bed.
  const Eigen::Vector3d aim = above - 0.06 * task_.truck.normalized();
  const Events e = carry_and_open(Eigen::Vector3d(aim.x(), aim.y(), aim.z()), &before);
  ASSERT_EQ(e, Events{PlantEvent::kDump});
  EXPECT_LT(before, params_.release_pitch);
  EXPECT_GE(judge_.pose()[3], params_.release_pitch);  // absolute pitch, not a relative opening
  EXPECT_TRUE(judge_.over_bed());
  EXPECT_NEAR(judge_.last_dump_height(), judge_.pose().z() - task_.truck.z(), 1e-12);
  EXPECT_GT(judge_.last_dump_height(), 0.0);
  EXPECT_FALSE(judge_.loaded());
}

TEST_F(DragRelease, OpeningOffTheBedSpills) {
  double before = 0.0;
  // Beside the truck, beyond the bed's half width.
  const Eigen::Vector3d off = task_.truck + Eigen::Vector3d(0.15, 0.0, 0.08);
  const Events e = carry_and_open(off, &before);
  ASSERT_EQ(e, Events{PlantEvent::kSpill});
  EXPECT_FALSE(judge_.over_bed());
  EXPECT_FALSE(judge_.loaded());
}

TEST_F(DragRelease, OpeningBelowTheBedSpills) {
  double before = 0.0;
  const Eigen::Vector3d low = task_.truck + Eigen::Vector3d(0.0, 0.0, -0.05) -
                              0.06 * task_.truck.normalized();
  const Events e = carry_and_open(low, &before);
  ASSERT_EQ(e, Events{PlantEvent::kSpill});
  EXPECT_LT(judge_.last_dump_height(), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Plant and judge interface

TEST(TaskJudge, TruckMonitorAnswersThroughTheInterfaceAsBefore) {
  const RobotModel ref = default_excavator();
  TruckTask task = draw_truck_task(ref, 4);
  TruckMonitor direct(ref, PlantParams{});
  TruckMonitor via(ref, PlantParams{});
  TaskJudge& judge = via;
  direct.reset(task);
  judge.reset(task);
  Eigen::VectorXd q = task.start;
  Eigen::VectorXd qdot = Eigen::VectorXd::Zero(4);
  for (int i = 0; i < 200; ++i) {
    qdot[kBucket] = i < 100 ? -0.6 : 0.6;
    qdot[kBoom] = i < 40 ? -0.3 : 0.0;
    q += qdot * 0.04;
    EXPECT_EQ(judge.update(q.data(), qdot.data(), 0.04), direct.update(q.data(), qdot[3], 0.04));
    EXPECT_EQ(judge.loaded(), direct.loaded());
  }
}

TEST(TaskJudge, PlantsExposeTheirJudge) {
  const RobotModel ref = default_excavator();
  ExcavatorPlant classic(ref, "iso", PlantParams{});
  EXPECT_NO_THROW(classic.monitor());
  EXPECT_EQ(&classic.judge(), static_cast<const TaskJudge*>(&classic.monitor()));
  auto plant = make_backhoe_plant(robot(), "sae");
  EXPECT_NE(dynamic_cast<const DragJudge*>(&plant->judge()), nullptr);
  EXPECT_THROW(plant->monitor(), std::logic_error);
  EXPECT_THROW(make_backhoe_plant(robot(), "nope"), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Expert

TEST(BackhoeExpert, EveryCycleLoadsTheTruck) {
  const SimulatedDataset& ds = demos();
  ASSERT_EQ(ds.demos.size(), 4u);
  const SimOptions defaults;
  for (const SimulatedDemo& d : ds.demos) {
    // Replay the true joint motion through a fresh judge: one pickup and one dump per cycle.
    DragJudge judge(robot(), backhoe_drag_params());
    TruckTask task;
    task.pile = d.demo.objects.at(0).position;
    task.truck = d.demo.objects.at(1).position;
    task.start = d.true_position.row(0).transpose();
    judge.reset(task);
    std::size_t pickups = 0, dumps = 0, spills = 0;
    for (Eigen::Index i = 1; i < d.true_position.rows(); ++i) {
      const Eigen::VectorXd q = d.true_position.row(i).transpose();
      const Eigen::VectorXd v = d.true_velocity.row(i).transpose();
      const PlantEvent e = judge.update(q.data(), v.data(), 1.0 / 30.0);
      pickups += e == PlantEvent::kPickup;
      dumps += e == PlantEvent::kDump;
      spills += e == PlantEvent::kSpill;
    }
    EXPECT_EQ(dumps, defaults.cycles) << d.demo.name;
    EXPECT_EQ(pickups, defaults.cycles) << d.demo.name;
    EXPECT_EQ(spills, 0u) << d.demo.name;
  }
}

TEST(BackhoeExpert, GroundTruthIsConsistent) {
  const SimulatedDataset& ds = demos();
  EXPECT_EQ(ds.phase_names, backhoe_phases());
  EXPECT_EQ(ds.object_names, (std::vector<std::string>{"pile", "truck"}));
  EXPECT_EQ(io::robot_to_yaml(ds.robot), io::robot_to_yaml(robot()));
  for (const SimulatedDemo& d : ds.demos) {
    const std::size_t n = d.demo.size();
    ASSERT_GT(n, 100u);
    for (std::size_t i = 1; i < n; ++i) {
      ASSERT_NEAR(d.demo.time[i] - d.demo.time[i - 1], 1.0 / 30.0, 1e-12);
    }
    ASSERT_EQ(d.true_primitive.size(), n);
    ASSERT_EQ(d.phase.size(), n);
    ASSERT_EQ(d.phase_starts.size(), SimOptions{}.cycles * backhoe_phases().size());
    EXPECT_EQ(d.phase_starts.front().sample, 0u);
    for (std::size_t k = 0; k < d.phase_starts.size(); ++k) {
      const PhaseStart& ps = d.phase_starts[k];
      EXPECT_EQ(ps.phase, static_cast<int>(k % 7));
      EXPECT_EQ(ps.cycle, k / 7);
      EXPECT_EQ(ps.object, ds.phase_objects[static_cast<std::size_t>(ps.phase)]);
      if (k > 0) {
        EXPECT_GT(ps.sample, d.phase_starts[k - 1].sample);
      }
      EXPECT_EQ(d.phase[ps.sample], ps.phase);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::VectorXd v = d.true_velocity.row(static_cast<Eigen::Index>(i)).transpose();
      ASSERT_EQ(d.true_primitive[i], true_primitive(robot(), v.data()));
      const Eigen::VectorXd q = d.demo.position.row(static_cast<Eigen::Index>(i)).transpose();
      const Pose p = robot().forward_kinematics(q);
      ASSERT_LT((p - d.demo.pose.row(static_cast<Eigen::Index>(i)).transpose()).norm(), 1e-12);
      // Far from the +-pi wrap of the pitch, so subgoal pitches stay in one cluster.
      ASSERT_GT(d.true_pose(static_cast<Eigen::Index>(i), 3), -2.9);
      ASSERT_LT(d.true_pose(static_cast<Eigen::Index>(i), 3), 0.5);
    }
    // Positions start and end at rest.
    EXPECT_EQ(d.true_primitive.front(), true_primitive(robot(), std::vector<double>(4, 0).data()));
    EXPECT_EQ(d.true_primitive.back(), d.true_primitive.front());
  }
  const auto gt = ground_truth_subgoals(ds);
  ASSERT_EQ(gt.size(), 7u);
  for (const auto& g : gt) EXPECT_EQ(g.count, ds.demos.size() * SimOptions{}.cycles) << g.phase;
}

// What makes the motion a human's: several joints moving at once, smooth velocities, varied
// timing between demos and cycles.
TEST(BackhoeExpert, MovesLikeASkilledOperator) {
  const SimulatedDataset& ds = demos();
  std::size_t moving = 0, concurrent = 0;
  double max_jump = 0.0;  // [fraction of vmax] largest velocity change between two samples
  std::vector<double> cycle_times;
  for (const SimulatedDemo& d : ds.demos) {
    for (Eigen::Index i = 0; i < d.true_velocity.rows(); ++i) {
      int joints = 0;
      for (Eigen::Index j = 0; j < 4; ++j) {
        const double vmax = robot().joints[static_cast<std::size_t>(j)].max_velocity;
        joints += std::abs(d.true_velocity(i, j)) > kMotionThresholdFraction * vmax;
        if (i > 0) {
          max_jump = std::max(
              max_jump, std::abs(d.true_velocity(i, j) - d.true_velocity(i - 1, j)) / vmax);
        }
      }
      moving += joints > 0;
      concurrent += joints > 1;
    }
    for (std::size_t k = 7; k < d.phase_starts.size(); k += 7) {
      cycle_times.push_back(d.demo.time[d.phase_starts[k].sample] -
                            d.demo.time[d.phase_starts[k - 7].sample]);
    }
  }
  std::printf("concurrent motion in %.0f %% of moving samples; largest velocity step %.2f vmax\n",
              100.0 * static_cast<double>(concurrent) / static_cast<double>(moving), max_jump);
  EXPECT_GT(static_cast<double>(concurrent), 0.4 * static_cast<double>(moving));
  EXPECT_LT(max_jump, 0.35);  // ramps and the hydraulic lag: no step changes
  const auto [lo, hi] = std::minmax_element(cycle_times.begin(), cycle_times.end());
  EXPECT_GT(*hi - *lo, 0.5);  // cycles are not all alike
  // Some phases overlap: a new phase starts while a joint of the previous one still moves.
  std::size_t overlaps = 0;
  for (const SimulatedDemo& d : ds.demos) {
    for (std::size_t k = 1; k < d.phase_starts.size(); ++k) {
      overlaps += d.true_primitive[d.phase_starts[k].sample] != d.true_primitive.front();
    }
  }
  EXPECT_GT(overlaps, ds.demos.size() * 10);
}

// Not the scripted expert's white noise: a drift that persists over seconds, and encoder steps.
TEST(BackhoeExpert, SensorNoiseDriftsAndIsQuantised) {
  const SimulatedDemo& d = demos().demos.front();
  const SimOptions o;
  const double quantum = 0.75 * o.position_noise;
  double worst_step = 0.0;
  for (Eigen::Index i = 0; i < d.demo.position.rows(); ++i) {
    for (Eigen::Index j = 0; j < 4; ++j) {
      const double k = d.demo.position(i, j) / quantum;
      worst_step = std::max(worst_step, std::abs(k - std::round(k)));
    }
  }
  EXPECT_LT(worst_step, 1e-6);
  // Autocorrelation of the position error at 0.5 s, pooled over demos and joints: high for a
  // drift with a 4 s time constant, about 0 for white noise.
  double cov = 0.0, var = 0.0;
  constexpr Eigen::Index kLag = 15;
  for (const SimulatedDemo& demo : demos().demos) {
    const Eigen::MatrixXd e = demo.demo.position - demo.true_position;
    for (Eigen::Index j = 0; j < 4; ++j) {
      const Eigen::VectorXd c = e.col(j).array() - e.col(j).mean();
      const Eigen::Index n = c.size() - kLag;
      cov += c.head(n).dot(c.tail(n));
      var += c.squaredNorm();
      EXPECT_LT(std::sqrt(c.squaredNorm() / static_cast<double>(c.size())),
                5.0 * o.position_noise);
    }
  }
  EXPECT_GT(cov / var, 0.4);
  SimOptions exact;
  exact.demos = 1;
  exact.cycles = 1;
  exact.position_noise = 0.0;
  exact.velocity_noise = 0.0;
  const SimulatedDemo clean = simulate_backhoe(exact).demos.front();
  EXPECT_EQ(clean.demo.position, clean.true_position);
  EXPECT_EQ(clean.demo.velocity, clean.true_velocity);
}

TEST(BackhoeExpert, IsDeterministic) {
  SimOptions o;
  o.demos = 2;
  o.cycles = 2;
  o.seed = 9;
  const SimulatedDataset a = simulate_backhoe(o);
  const SimulatedDataset b = simulate_backhoe(o);
  test::TempDir dir;
  write_dataset(dir.path() / "a", a, "robot.yaml");
  write_dataset(dir.path() / "b", b, "robot.yaml");
  for (const char* f : {"manifest.yaml", "ground_truth.yaml", "demo_000.csv", "demo_001.csv",
                        "demo_001.labels.csv"}) {
    const std::string x = read_text(dir.path() / "a" / f);
    EXPECT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, read_text(dir.path() / "b" / f)) << f;
  }
  // Demo i depends only on (seed, i).
  o.demos = 1;
  EXPECT_EQ(simulate_backhoe(o).demos[0].demo.position, a.demos[0].demo.position);
  o.seed = 10;
  const SimulatedDataset c = simulate_backhoe(o);
  EXPECT_NE(c.demos[0].demo.objects[0].position, a.demos[0].demo.objects[0].position);
  EXPECT_NE(c.demos[0].demo.size(), 0u);
}

TEST(BackhoeExpert, RejectsInvalidOptions) {
  SimOptions o;
  o.cycles = 0;
  EXPECT_THROW(simulate_backhoe(o), std::invalid_argument);
  o.cycles = 1;
  o.position_noise = -1.0;
  EXPECT_THROW(simulate_backhoe(o), std::invalid_argument);
  o.position_noise = 0.002;
  o.demos = 0;
  EXPECT_TRUE(simulate_backhoe(o).demos.empty());
}

// ---------------------------------------------------------------------------------------------
// Task placements

TEST(BackhoeTask, PlacementsFollowTheDocumentedDistribution) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const TruckTask t = draw_backhoe_task(seed);
    const double pile_bearing = std::atan2(t.pile.y(), t.pile.x());
    const double truck_bearing = std::atan2(t.truck.y(), t.truck.x());
    EXPECT_GE(pile_bearing, -35 * kDeg);
    EXPECT_LE(pile_bearing, 5 * kDeg);
    EXPECT_GE(truck_bearing, -120 * kDeg);  // on the right
    EXPECT_LE(truck_bearing, -70 * kDeg);
    EXPECT_GE(t.pile.head<2>().norm(), 0.33);
    EXPECT_LE(t.pile.head<2>().norm(), 0.41);
    EXPECT_NEAR(t.truck.z(), 0.09, 1e-12);
    EXPECT_EQ(t.pile.z(), 0.0);
    ASSERT_EQ(t.start.size(), 4);
    for (std::size_t j = 0; j < 4; ++j) {
      EXPECT_GE(t.start[static_cast<Eigen::Index>(j)], robot().joints[j].min_position);
      EXPECT_LE(t.start[static_cast<Eigen::Index>(j)], robot().joints[j].max_position);
    }
  }
  EXPECT_EQ(draw_backhoe_task(3).pile, draw_backhoe_task(3).pile);
  EXPECT_EQ(draw_backhoe_task(3).start, draw_backhoe_task(3).start);
  EXPECT_NE(draw_backhoe_task(3).truck, draw_backhoe_task(4).truck);
}

// ---------------------------------------------------------------------------------------------
// World entry point

TEST(World, NamesBothWorlds) {
  EXPECT_EQ(world_names(), (std::vector<std::string>{"excavator", "backhoe"}));
  for (const std::string& name : world_names()) {
    const World& w = world(name);
    EXPECT_EQ(w.name, name);
    EXPECT_FALSE(w.description.empty());
    ASSERT_TRUE(w.simulate && w.draw_task && w.make_plant);
    auto plant = w.make_plant("iso");
    EXPECT_EQ(&plant->robot(), &w.robot);
    plant->reset(w.draw_task(2));
    const std::vector<double> still(4, 0.0);
    plant->step(still.data());
    EXPECT_NEAR(plant->sample_period(), 1.0 / w.robot.sample_rate, 1e-15);
  }
}

TEST(World, ExcavatorIsTheReferenceWorld) {
  const World& w = world("excavator");
  EXPECT_EQ(io::robot_to_yaml(w.robot), io::robot_to_yaml(default_excavator()));
  SimOptions o;
  o.demos = 1;
  o.cycles = 1;
  EXPECT_EQ(w.simulate(o).demos[0].demo.position,
            simulate_truck_loading(default_excavator(), o).demos[0].demo.position);
  const TruckTask a = w.draw_task(11), b = draw_truck_task(default_excavator(), 11);
  EXPECT_EQ(a.pile, b.pile);
  EXPECT_EQ(a.truck, b.truck);
  EXPECT_EQ(a.start, b.start);
  EXPECT_NO_THROW(w.make_plant("sae")->monitor());
}

TEST(World, BackhoeIsTheSecondWorld) {
  const World& w = world("backhoe");
  EXPECT_EQ(io::robot_to_yaml(w.robot), io::robot_to_yaml(backhoe()));
  SimOptions o;
  o.demos = 1;
  o.cycles = 1;
  EXPECT_EQ(w.simulate(o).demos[0].demo.position, simulate_backhoe(o).demos[0].demo.position);
  EXPECT_EQ(w.draw_task(5).start, draw_backhoe_task(5).start);
  EXPECT_NE(dynamic_cast<const DragJudge*>(&w.make_plant("iso")->judge()), nullptr);
}

TEST(World, UnknownNamesAreRefusedWithTheKnownOnes) {
  try {
    world("bulldozer");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bulldozer"), std::string::npos) << what;
    EXPECT_NE(what.find("excavator, backhoe"), std::string::npos) << what;
  }
}

// ---------------------------------------------------------------------------------------------
// The offline pipeline on backhoe data

// Six backhoe demonstrations (5 cycles each) and the agreement of a model's segments with
// their ground truth, within 2 samples of a true change (docs/algorithms.md §5).
SimulatedDataset six_demos(std::uint64_t seed) {
  SimOptions o;
  o.demos = 6;
  o.seed = seed;
  return simulate_backhoe(o);
}

std::vector<Demonstration> demos_of(const SimulatedDataset& ds) {
  std::vector<Demonstration> demos;
  for (const auto& d : ds.demos) demos.push_back(d.demo);
  return demos;
}

LabelAgreement truth_agreement(const SegmentationModel& model, const SimulatedDataset& ds) {
  LabelAgreement total;
  for (const auto& d : ds.demos) {
    const auto segs = segment_demo(model, d.demo, 0);
    total += label_agreement(labels_from_segments(segs, d.demo.size()), d.true_primitive, 2);
  }
  return total;
}

TEST(BackhoePipeline, TrainsAPolicyWithSubgoals) {
  const SimulatedDataset ds = six_demos(1);
  const InstructionPolicy policy = train_policy(ds.robot, demos_of(ds), PolicyParams{});
  std::printf("backhoe policy: %zu subgoals, %zu primitives, %zu segments\n",
              policy.subgoal_count(), policy.primitive_count(), policy.summary.segments);
  EXPECT_GE(policy.subgoal_count(), 4u);
  EXPECT_EQ(policy.dof, 4u);
  EXPECT_EQ(policy.object_names, (std::vector<std::string>{"pile", "truck"}));
  bool pile = false, truck = false;
  for (const Subgoal& g : policy.subgoals) {
    pile = pile || g.object == 0;
    truck = truck || g.object == 1;
  }
  EXPECT_TRUE(pile && truck);
  // The default segmentation agrees with the backhoe's ground truth (target: >= 95 % of
  // samples within 2 samples of a true change; k-means classes gave 77.6 %): the experts' ramps
  // and feathered strokes widen k-means' stationary class, so the default fit (auto) is EM.
  EXPECT_EQ(policy.segmentation.params.class_fit, ClassFit::kEm);
  EXPECT_EQ(policy.params.segmentation.class_fit, ClassFit::kEm);
  EXPECT_GT(policy.segmentation.stationary_width_ratio, 2.0);
  const LabelAgreement total = truth_agreement(policy.segmentation, ds);
  std::printf("backhoe primitive agreement: exact %.4f, within 2 samples %.4f (%zu samples)\n",
              total.exact_rate(), total.tolerant_rate(), total.samples);
  EXPECT_GE(total.tolerant_rate(), 0.95);
}

// The same on demos no default was chosen on (seed 21), and the k-means classes for contrast.
TEST(BackhoePipeline, DefaultSegmentationAgreesWithTheTruthOnUntunedDemos) {
  const SimulatedDataset ds = six_demos(21);
  const std::vector<Demonstration> demos = demos_of(ds);
  const auto agreement = [&](const SegmentationParams& params) {
    return truth_agreement(fit_segmentation(ds.robot, demos, params), ds).tolerant_rate();
  };
  SegmentationParams kmeans = PolicyParams{}.segmentation;
  kmeans.class_fit = ClassFit::kKMeans;
  const double with_defaults = agreement(PolicyParams{}.segmentation);
  const double with_kmeans = agreement(kmeans);
  std::printf("backhoe seed 21 agreement within 2 samples: defaults %.4f, k-means %.4f\n",
              with_defaults, with_kmeans);
  EXPECT_GE(with_defaults, 0.95);
  EXPECT_LT(with_kmeans, 0.9);
}

}  // namespace
}  // namespace coteach::sim
