// Study metrics on hand-made trajectories: known cycle times, dump heights and error counts.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "coteach/core/inference.hpp"
#include "coteach/core/policy.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/novice.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/study/metrics.hpp"
#include "coteach/study/study.hpp"

using namespace coteach;
using namespace coteach::study;

namespace {

constexpr double kDt = 0.04;

PrimitiveCode code(const char* s) { return primitive_from_string(s, 4); }

// A session of n samples at 25 Hz, all holding `still`.
std::vector<SampleRecord> session(std::size_t n) {
  std::vector<SampleRecord> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i].time = static_cast<double>(i + 1) * kDt;
    out[i].current = code("2222");
  }
  return out;
}

void set_primitive(std::vector<SampleRecord>& s, std::size_t from, std::size_t to, const char* p) {
  for (std::size_t i = from; i < to; ++i) s[i].current = code(p);
}

}  // namespace

TEST(StudyMetrics, CyclesSplitAtDumps) {
  // 25 s of samples; dumps at sample 249 (t = 10.00 s) and 549 (t = 22.00 s).
  std::vector<SampleRecord> s = session(625);
  set_primitive(s, 10, 50, "2322");                             // change in, change out: 2 changes
  set_primitive(s, 100, 200, "1122");                           // 2 more -> cycle 1: 4
  set_primitive(s, 300, 400, "2221");                           // cycle 2: 2
  for (std::size_t i = 20; i < 30; ++i) s[i].erroneous = true;  // one action, many samples
  for (std::size_t i = 120; i < 121; ++i) s[i].erroneous = true;
  for (std::size_t i = 310; i < 350; ++i) s[i].erroneous = true;
  s[249].event = sim::PlantEvent::kDump;
  s[249].release_height = 0.05;
  s[150].event = sim::PlantEvent::kSpill;
  s[549].event = sim::PlantEvent::kDump;
  s[549].release_height = 0.08;
  const std::vector<CycleMetrics> c = cycle_metrics(s, 120.0);
  ASSERT_EQ(c.size(), 2u);  // the 3 s after the last dump are not a cycle
  EXPECT_NEAR(c[0].start, 0.0, 1e-12);
  EXPECT_NEAR(c[0].cycle_time, 10.0, 1e-9);
  EXPECT_NEAR(c[1].cycle_time, 12.0, 1e-9);
  EXPECT_EQ(c[0].primitives, 4u);
  EXPECT_EQ(c[1].primitives, 2u);
  EXPECT_EQ(c[0].erroneous, 2u);
  EXPECT_EQ(c[1].erroneous, 1u);
  EXPECT_EQ(c[0].spills, 1u);
  EXPECT_DOUBLE_EQ(c[0].dump_height, 0.05);
  EXPECT_DOUBLE_EQ(c[1].dump_height, 0.08);
  EXPECT_TRUE(c[0].completed && c[1].completed);

  const SessionMetrics m = session_metrics(c);
  EXPECT_NEAR(m.cycle_time, 11.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.primitives, 3.0);
  EXPECT_DOUBLE_EQ(m.erroneous, 1.5);
  EXPECT_NEAR(m.dump_height, 0.065, 1e-12);
  EXPECT_EQ(m.completed, 2u);
}

TEST(StudyMetrics, TimedOutCycleIsCappedAndHasNoDumpHeight) {
  std::vector<SampleRecord> s = session(250 + 3000);  // a dump at 10 s, then 120 s without
  s[249].event = sim::PlantEvent::kDump;
  s[249].release_height = 0.1;
  const std::vector<CycleMetrics> c = cycle_metrics(s, 120.0);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FALSE(c[1].completed);
  EXPECT_NEAR(c[1].cycle_time, 120.0, 1e-9);
  EXPECT_TRUE(std::isnan(c[1].dump_height));
  const SessionMetrics m = session_metrics(c);
  EXPECT_NEAR(m.cycle_time, 65.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.dump_height, 0.1);  // over completed cycles only
}

TEST(StudyMetrics, KnownDumpHeightFromAJointTrajectory) {
  // Dig at the pile, carry to 0.07 m above the bed, open the bucket: the monitor reports the
  // pickup, then the dump at the tool height of the sample where the bucket has opened by
  // dump_open from its most curled angle.
  const RobotModel robot = sim::default_excavator();
  sim::PlantParams params;
  sim::TruckTask task;
  task.pile = Eigen::Vector3d(0.45, 0.0, 0.0);
  task.truck = Eigen::Vector3d(0.0, 0.45, 0.12);
  const auto dig = sim::excavator_ik(robot, Eigen::Vector3d(0.47, 0.0, 0.02), -1.1);
  ASSERT_TRUE(dig);
  task.start = *dig;
  sim::TruckMonitor monitor(robot, params);
  monitor.reset(task);
  Eigen::VectorXd q = *dig;
  const double curl_rate = -0.5;  // [rad/s]
  int pickups = 0;
  for (int i = 0; i < 40 && !monitor.loaded(); ++i) {  // 0.3 rad of curl takes 15 samples
    q[3] += curl_rate * kDt;
    pickups += monitor.update(q.data(), curl_rate, kDt) == sim::PlantEvent::kPickup;
  }
  EXPECT_EQ(pickups, 1);
  ASSERT_TRUE(monitor.loaded());
  const double curled = q[3];
  // Over the truck with the same bucket angle relative to the arm.
  const auto carry = sim::excavator_ik(robot, Eigen::Vector3d(0.0, 0.45, 0.12 + 0.07), -2.0);
  ASSERT_TRUE(carry);
  Eigen::VectorXd qc = *carry;
  qc[3] = std::max(qc[3], robot.joints[3].min_position + 0.01);
  EXPECT_EQ(monitor.update(qc.data(), 0.0, kDt), sim::PlantEvent::kNone);
  // Open at 0.5 rad/s: released on the first sample with bucket - most curled >= dump_open.
  const double most_curled = std::min(curled, qc[3]);
  sim::PlantEvent event = sim::PlantEvent::kNone;
  Eigen::VectorXd q_release = qc;
  for (int i = 0; i < 40 && event == sim::PlantEvent::kNone; ++i) {
    qc[3] += 0.5 * kDt;
    event = monitor.update(qc.data(), 0.5, kDt);
    q_release = qc;
  }
  ASSERT_EQ(event, sim::PlantEvent::kDump);
  EXPECT_GE(q_release[3] - most_curled, params.dump_open - 1e-12);
  EXPECT_LT(q_release[3] - 0.5 * kDt - most_curled, params.dump_open);
  const double expected = robot.forward_kinematics(q_release).z() - 0.12;
  EXPECT_NEAR(monitor.last_dump_height(), expected, 1e-12);
  EXPECT_NEAR(monitor.last_dump_height(), 0.07, 0.03);  // opening the bucket moves the tip a bit
}

TEST(StudyMetrics, SpillWhenOpenedAwayFromTheTruck) {
  const RobotModel robot = sim::default_excavator();
  sim::PlantParams params;
  sim::TruckTask task;
  task.pile = Eigen::Vector3d(0.45, 0.0, 0.0);
  task.truck = Eigen::Vector3d(0.0, 0.45, 0.12);
  const auto dig = sim::excavator_ik(robot, Eigen::Vector3d(0.47, 0.0, 0.02), -1.1);
  ASSERT_TRUE(dig);
  task.start = *dig;
  sim::TruckMonitor monitor(robot, params);
  monitor.reset(task);
  Eigen::VectorXd q = *dig;
  while (!monitor.loaded()) {
    q[3] -= 0.02;
    monitor.update(q.data(), -0.5, kDt);
  }
  sim::PlantEvent e = sim::PlantEvent::kNone;
  while (e == sim::PlantEvent::kNone) {
    q[3] += 0.02;
    e = monitor.update(q.data(), 0.5, kDt);
  }
  EXPECT_EQ(e, sim::PlantEvent::kSpill);
}

TEST(StudyMetrics, ErroneousActionsCountedOncePerActionFromTheInstructor) {
  // A primitive no expert ever executed (all four joints moving positive) is erroneous by the
  // inference code's definition; two such actions separated by a pause count 2, however long
  // each lasts.
  const RobotModel robot = sim::default_excavator();
  StudyConfig config;
  const InstructionPolicy policy = train_study_policy(robot, config);
  ASSERT_FALSE(policy.primitive_index(code("1111")));
  Instructor instructor(policy, robot, "iso");
  const sim::TruckTask task = draw_task(robot, 7);
  const auto objects = task.objects();
  instructor.reset(objects);
  std::vector<SampleRecord> records;
  auto run = [&](double v, int samples) {
    const double vel[4] = {v * 0.8, v * 0.6, v * 0.8, v * 1.2};
    for (int i = 0; i < samples; ++i) {
      const double t = static_cast<double>(records.size() + 1) * kDt;
      const Instruction& ins = instructor.step(t, task.start.data(), vel);
      SampleRecord r;
      r.time = t;
      r.current = ins.current;
      r.erroneous = ins.erroneous;
      records.push_back(r);
    }
  };
  run(0.0, 25);
  run(0.5, 50);
  run(0.0, 25);
  run(0.5, 20);
  run(0.0, 25);
  records.back().event = sim::PlantEvent::kDump;
  const std::vector<CycleMetrics> c = cycle_metrics(records, 120.0);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].erroneous, 2u);
  EXPECT_EQ(c[0].primitives, 4u);  // 2222 -> 1111 -> 2222 -> 1111 -> 2222
}

TEST(StudyPlant, JoystickDrivesThePatternAndStopsAtLimits) {
  const RobotModel robot = sim::default_excavator();
  sim::PlantParams params;
  params.hydraulic_lag = 0.0;
  sim::ExcavatorPlant plant(robot, "iso", params);
  sim::TruckTask task = draw_task(robot, 3);
  plant.reset(task);
  // iso: axis 2 is the right stick y, boom with sign -1: pulling back (-1) raises the boom.
  const double pull[4] = {0.0, 0.0, -1.0, 0.0};
  plant.step(pull);
  EXPECT_NEAR(plant.velocity()[1], robot.joints[1].max_velocity, 1e-12);
  EXPECT_NEAR(plant.position()[1], task.start[1] + robot.joints[1].max_velocity * kDt, 1e-12);
  for (int i = 0; i < 200; ++i) plant.step(pull);
  EXPECT_DOUBLE_EQ(plant.position()[1], robot.joints[1].max_position);
}

TEST(StudyScreen, CirclesGreenOnlyWhenEveryAxisOfTheStickIsRight) {
  const RobotModel robot = sim::default_excavator();
  const ControlPattern& iso = *robot.find_pattern("iso");
  ASSERT_EQ(sim::stick_names(iso), (std::vector<std::string>{"left", "right"}));
  // Instructed: left x (swing) at 0.5, everything else still.
  const std::vector<double> instructed = {0.5, 0.0, 0.0, 0.0};
  const double right[4] = {0.3, 0.0, 0.0, 0.0};
  const double wrong_way[4] = {-0.3, 0.0, 0.0, 0.0};
  const double extra_axis[4] = {0.3, 0.4, 0.0, 0.0};
  const double idle[4] = {0.0, 0.0, 0.0, 0.02};
  EXPECT_EQ(sim::circle_states(iso, instructed, right, 0.05), (std::vector<bool>{true, true}));
  EXPECT_EQ(sim::circle_states(iso, instructed, wrong_way, 0.05), (std::vector<bool>{false, true}));
  EXPECT_EQ(sim::circle_states(iso, instructed, extra_axis, 0.05),
            (std::vector<bool>{false, true}));
  EXPECT_EQ(sim::circle_states(iso, instructed, idle, 0.05), (std::vector<bool>{false, true}));
}
