// Bench tests: the real service binaries (coteach-policy-server, -sim, -trainer, -display,
// -ingest, -segmenter) as processes on a unique loopback domain per test; this process listens
// (and, for hot swap, publishes policies and commands).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "bench_fixture.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/core/segmentation.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/SegmentsPubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/wire/serving.hpp"
#include "policy_fixtures.hpp"
#include "policy_switch.hpp"
#include "sim_node.hpp"
#include "test_dds_util.hpp"

namespace coteach::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::Clock;

/// The demo the sim node replays: same robot, options and code as its configuration below.
Demonstration expected_demo(const RobotModel& robot, std::uint64_t seed) {
  sim::SimOptions opts;
  opts.demos = 1;
  opts.cycles = 1;
  opts.seed = seed;
  return sim::simulate_truck_loading(robot, opts).demos.front().demo;
}

/// Field-by-field comparison of a served instruction with the offline Instructor's.
void expect_same(const msg::Instruction& got, const Instruction& want, const RobotModel& robot,
                 const ControlPattern& pattern, const std::vector<std::string>& object_names) {
  const std::size_t dof = robot.dof();
  EXPECT_EQ(got.subgoal(), want.subgoal);
  EXPECT_EQ(got.in_region(), want.in_region);
  EXPECT_EQ(got.current_primitive(), primitive_to_string(want.current, dof));
  EXPECT_EQ(got.instructed_primitive(), primitive_to_string(want.instructed, dof));
  ASSERT_EQ(got.ranked().size(), want.ranked.size());
  for (std::size_t i = 0; i < want.ranked.size(); ++i) {
    EXPECT_EQ(got.ranked()[i], primitive_to_string(want.ranked[i], dof));
  }
  ASSERT_EQ(got.joints().size(), dof);
  for (std::size_t j = 0; j < dof; ++j) {
    const double v = want.desired_velocity[static_cast<Eigen::Index>(j)];
    EXPECT_EQ(got.joints()[j].joint(), robot.joints[j].name);
    EXPECT_EQ(got.joints()[j].direction(), v > 0 ? 1 : v < 0 ? -1 : 0);
    // Same code on the same bits: exact equality, not a tolerance.
    EXPECT_EQ(got.joints()[j].magnitude(), std::abs(v));
  }
  ASSERT_EQ(got.sticks().size(), pattern.axes.size());
  for (std::size_t a = 0; a < pattern.axes.size(); ++a) {
    EXPECT_EQ(got.sticks()[a].stick(), pattern.axes[a].stick);
    EXPECT_EQ(got.sticks()[a].axis(), pattern.axes[a].axis);
    EXPECT_EQ(got.sticks()[a].deflection(), want.joystick[a]);
  }
  EXPECT_EQ(got.confidence(), want.confidence);
  EXPECT_EQ(got.operator_matches(), want.operator_matches);
  EXPECT_EQ(got.erroneous(), want.erroneous);
  EXPECT_EQ(got.changed(), want.changed);
  // Where it leads, bit for bit as well.
  const InstructionTarget& t = want.target;
  EXPECT_EQ(got.target().subgoal(), t.subgoal);
  EXPECT_EQ(got.target().object(), t.subgoal >= 0 ? object_names.at(t.object) : "");
  EXPECT_EQ(got.target().pose().x(), t.pose[0]);
  EXPECT_EQ(got.target().pose().y(), t.pose[1]);
  EXPECT_EQ(got.target().pose().z(), t.pose[2]);
  EXPECT_EQ(got.target().pose().pitch(), t.pose[3]);
  EXPECT_EQ(got.target().offset().x(), t.offset[0]);
  EXPECT_EQ(got.target().offset().y(), t.offset[1]);
  EXPECT_EQ(got.target().offset().z(), t.offset[2]);
  EXPECT_EQ(got.target().offset().pitch(), t.offset[3]);
  EXPECT_EQ(got.target().distance(), t.distance);
  EXPECT_EQ(got.target().pitch_error(), t.pitch_error);
  EXPECT_EQ(got.target().progress(), t.progress);
  EXPECT_EQ(got.target().timed(), t.timed);
  EXPECT_EQ(got.target().time_remaining(), t.time_remaining);
  EXPECT_EQ(got.next_primitive(),
            want.next_ranked.empty() ? "" : primitive_to_string(want.next_ranked.front(), dof));
  EXPECT_EQ(got.plan_event(), plan_event_name(want.event));
}

TEST_F(BenchTest, InstructionsEqualOfflineInstructor) {
  open_participant(kDomainBenchInstructions);
  const TrainedPolicy trained = train_test_policy(robot_, 21);
  io::write_file_new(dir_ / "store" / policy_server::store_file_name(1), trained.text);
  constexpr std::uint64_t kSimSeed = 5;
  const Demonstration demo = expected_demo(robot_, kSimSeed);

  dds::Reader<msg::InstructionPubSubType> instructions(
      *participant_, dds::topics::kInstruction, 100000);
  dds::Reader<msg::RobotStatePubSubType> states(
      *participant_, dds::topics::kLiveState, 100000, dds::qos::Tuning{200ms});
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  dds::Reader<msg::TaskConfigPubSubType> tasks(*participant_, dds::topics::kTaskConfig, 16);

  const auto t_start = Clock::now();
  auto& server = launch(kPolicyServerExe,
                        write_config("ps", "robot: " + kRobotFile.string() +
                                               "\nmodel_store: store\n"),
                        "ps");
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                          20s))
      << log_of("ps");
  std::printf("policy server up with store policy after %.0f ms\n", ms_since(t_start));

  const auto t_sim = Clock::now();
  auto& sim = launch(kSimExe,
                     write_config("sim", "robot: " + kRobotFile.string() + "\nseed: " +
                                             std::to_string(kSimSeed) +
                                             "\ncycles: 1\ndemos: 1\nspeed: 4\n"
                                             "start_delay_ms: 100\nwait_for_readers: 2\n"),
                     "sim");
  // Collect until the instruction for the demo's last sample, bounded.
  std::vector<msg::Instruction> got;
  double first_ms = -1;
  const auto until = Clock::now() + 60s;
  auto last_arrival = Clock::now();
  while (Clock::now() < until) {
    auto m = instructions.take(200ms);
    // The stream has ended when nothing came for 2 s (the last best-effort sample may be lost).
    if (!m && !got.empty() && Clock::now() - last_arrival > 2s) break;
    if (!m) continue;
    last_arrival = Clock::now();
    if (first_ms < 0) first_ms = ms_since(t_sim);
    got.push_back(*m);
    if (m->status() == msg::INSTRUCTION_OK && m->source_sequence() + 1 == demo.size()) break;
  }
  std::printf("first instruction %.0f ms after sim start; %zu instructions for %zu samples\n",
              first_ms, got.size(), demo.size());

  // The live state on the wire is the demo the test expects (same simulator, same seed).
  std::size_t checked_states = 0;
  while (auto s = states.try_take()) {
    ASSERT_LT(s->sequence_number(), demo.size());
    const auto i = static_cast<Eigen::Index>(s->sequence_number());
    EXPECT_EQ(s->stamp(), demo.time[s->sequence_number()]);
    EXPECT_EQ(s->pose().x(), demo.pose(i, 0));
    EXPECT_EQ(s->velocity()[3], demo.velocity(i, 3));
    ++checked_states;
  }
  EXPECT_GT(checked_states, demo.size() / 2);

  const auto task = tasks.take(1s);
  ASSERT_TRUE(task.has_value());
  ASSERT_EQ(task->objects().size(), demo.objects.size());
  for (std::size_t k = 0; k < demo.objects.size(); ++k) {
    EXPECT_EQ(task->objects()[k].name(), demo.objects[k].name);
    EXPECT_EQ(task->objects()[k].position()[0], demo.objects[k].position.x());
  }

  // Offline: the same policy text through the parser, the same samples through the Instructor.
  const InstructionPolicy policy = io::parse_policy(trained.text, "offline", &robot_);
  Instructor offline(policy, robot_, "iso");
  const ControlPattern& pattern = *robot_.find_pattern("iso");
  bool started = false;
  std::size_t ok = 0, other = 0;
  std::uint64_t last_sequence = 0;
  for (const auto& m : got) {
    ASSERT_EQ(m.robot_id(), "sim1");
    if (m.status() != msg::INSTRUCTION_OK) {
      ++other;
      continue;
    }
    ASSERT_EQ(m.policy_version(), 1u);
    ASSERT_LT(m.source_sequence(), demo.size());
    if (!started) {
      offline.reset(objects_in_policy_order(policy, demo.objects).value());
      started = true;
    } else {
      ASSERT_GT(m.source_sequence(), last_sequence);  // one instruction per sample, in order
    }
    last_sequence = m.source_sequence();
    const std::size_t i = m.source_sequence();
    const Eigen::VectorXd v = demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
    const Eigen::VectorXd q = demo.position.row(static_cast<Eigen::Index>(i)).transpose();
    const Instruction& want = offline.step(demo.time[i], q.data(), v.data());
    EXPECT_EQ(m.source_stamp(), demo.time[i]);
    SCOPED_TRACE("sample " + std::to_string(i));
    expect_same(m, want, robot_, pattern, policy.object_names);
    if (HasFailure()) break;
    ++ok;
  }
  std::printf("%zu OK instructions equal the offline Instructor, %zu with other status\n", ok,
              other);
  // Best effort on loopback at 100 Hz: nearly every sample must be answered.
  EXPECT_GE(ok, demo.size() * 95 / 100);

  const auto t_stop = Clock::now();
  EXPECT_EQ(sim.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("sim");
  EXPECT_EQ(server.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("ps");
  std::printf("both stopped on SIGTERM in %.0f ms\n", ms_since(t_stop));
}

msg::PolicyModel policy_message(const RobotModel& robot, std::uint64_t version,
                                const std::string& text) {
  return wire::policy_message(robot.name, version, text, "bench", 0.0);
}

TEST_F(BenchTest, HotSwapRejectRollbackAndLateJoiner) {
  open_participant(kDomainBenchHotSwap);
  const TrainedPolicy v1 = train_test_policy(robot_, 31);
  const TrainedPolicy v3 = train_test_policy(robot_, 33);
  std::string corrupt = v3.text;
  corrupt[corrupt.size() / 3] = corrupt[corrupt.size() / 3] == '1' ? '2' : '1';

  dds::Reader<msg::InstructionPubSubType> instructions(
      *participant_, dds::topics::kInstruction, 100000);
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  dds::Writer<msg::PolicyModelPubSubType> models(*participant_, dds::topics::kPolicyModel);
  dds::Writer<msg::PolicyCommandPubSubType> commands(*participant_, dds::topics::kPolicyCommand);

  const std::string robot_line = "robot: " + kRobotFile.string() + "\n";
  auto& server = launch(kPolicyServerExe, write_config("ps", robot_line), "ps");
  auto& sim = launch(kSimExe,
                     write_config("sim", robot_line +
                                             "seed: 5\ncycles: 1\nspeed: 4\nloop: true\n"
                                             "wait_for_readers: 1\n"),
                     "sim");

  // Every instruction is checked on the way: one per sample, in order, from a known version.
  std::optional<std::uint64_t> last_sequence;
  std::set<std::uint64_t> versions_seen;
  auto next_instruction = [&]() -> std::optional<msg::Instruction> {
    auto m = instructions.take(200ms);
    if (m) {
      if (last_sequence) {
        EXPECT_GT(m->source_sequence(), *last_sequence);
      }
      last_sequence = m->source_sequence();
      versions_seen.insert(m->policy_version());
    }
    return m;
  };
  auto wait_instruction = [&](auto pred, std::chrono::milliseconds timeout) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      if (auto m = next_instruction(); m && pred(*m)) return true;
    }
    return false;
  };

  ASSERT_TRUE(wait_instruction(
      [](const auto& m) { return m.status() == msg::INSTRUCTION_NO_POLICY; }, 20s))
      << log_of("ps") << log_of("sim");

  ASSERT_TRUE(models.wait_for_matched(1, 10s));
  auto t = Clock::now();
  ASSERT_EQ(models.write(policy_message(robot_, 1, v1.text)), ReturnCode_t::RETCODE_OK);
  ASSERT_TRUE(wait_instruction(
      [](const auto& m) { return m.status() == msg::INSTRUCTION_OK && m.policy_version() == 1; },
      10s))
      << log_of("ps");
  std::printf("version 1 served %.0f ms after publication\n", ms_since(t));

  // A corrupt version is rejected with a status message; version 1 keeps serving.
  msg::PolicyModel bad = policy_message(robot_, 2, v3.text);
  bad.text(corrupt);
  ASSERT_EQ(models.write(bad), ReturnCode_t::RETCODE_OK);
  const auto rejected = wait_status(
      status, "ps",
      [](const auto& s) { return s.last_error().find("version 2") != std::string::npos; }, 10s);
  ASSERT_TRUE(rejected.has_value()) << log_of("ps");
  std::printf("rejection reported: %s\n", rejected->last_error().c_str());
  EXPECT_EQ(rejected->policy_version(), 1u);
  for (int i = 0; i < 20; ++i) {
    auto m = next_instruction();
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->policy_version(), 1u);
    EXPECT_EQ(m->status(), msg::INSTRUCTION_OK);
  }

  t = Clock::now();
  ASSERT_EQ(models.write(policy_message(robot_, 3, v3.text)), ReturnCode_t::RETCODE_OK);
  ASSERT_TRUE(wait_instruction([](const auto& m) { return m.policy_version() == 3; }, 10s))
      << log_of("ps");
  std::printf("hot swap to version 3 within %.0f ms\n", ms_since(t));
  EXPECT_EQ(versions_seen.count(2), 0u);

  // Rollback from 3 goes to 1: the rejected 2 was never kept.
  ASSERT_TRUE(commands.wait_for_matched(1, 10s));
  msg::PolicyCommand rollback;
  rollback.target("ps");
  rollback.kind(msg::POLICY_ROLLBACK);
  rollback.command_number(1);
  ASSERT_EQ(commands.write(rollback), ReturnCode_t::RETCODE_OK);
  ASSERT_TRUE(wait_instruction([](const auto& m) { return m.policy_version() == 1; }, 10s))
      << log_of("ps");
  for (int i = 0; i < 10; ++i) {
    auto m = next_instruction();
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->policy_version(), 1u);  // pinned: stays on 1
  }

  // A late-joining server gets the newest published model (durable) without any store.
  t = Clock::now();
  auto& late = launch(kPolicyServerExe, write_config("ps_late", robot_line), "ps_late");
  ASSERT_TRUE(wait_status(status, "ps_late",
                          [](const auto& s) { return s.policy_version() == 3; }, 20s))
      << log_of("ps_late");
  std::printf("late joiner serving version 3 after %.0f ms\n", ms_since(t));

  const auto t_stop = Clock::now();
  EXPECT_EQ(late.stop(SIGINT, 2s), std::optional<int>(0)) << log_of("ps_late");
  EXPECT_EQ(sim.stop(SIGINT, 2s), std::optional<int>(0)) << log_of("sim");
  EXPECT_EQ(server.stop(SIGINT, 2s), std::optional<int>(0)) << log_of("ps");
  std::printf("all stopped on SIGINT in %.0f ms\n", ms_since(t_stop));
}

TEST_F(BenchTest, CommandLineAndBadConfiguration) {
  domain_ = kDomainBenchSignals;
  for (const char* exe : {kPolicyServerExe, kSimExe}) {
    ChildProcess help(exe, {"--help"}, (dir_ / "help.log").string());
    EXPECT_EQ(help.wait_exit(5s), std::optional<int>(0));
    ChildProcess version(exe, {"--version"}, (dir_ / "version.log").string());
    EXPECT_EQ(version.wait_exit(5s), std::optional<int>(0));
  }
  EXPECT_NE(log_of("version").find("0.1.0"), std::string::npos);
  // A real robot: the misspelt key is the configuration's one fault.
  const std::string bad =
      write_config("bad", "robot: " + kRobotFile.string() + "\nmodel_stor: store\n");
  ChildProcess ps(kPolicyServerExe, {"--config", bad}, (dir_ / "bad.log").string());
  EXPECT_EQ(ps.wait_exit(5s), std::optional<int>(2));
  EXPECT_NE(log_of("bad").find("bad.yaml:4: field 'model_stor': unknown key"), std::string::npos)
      << log_of("bad");
}

TEST_F(BenchTest, DisplayShowsInstructionsAndServices) {
  domain_ = kDomainBenchDisplay;  // no participant in this process: the display is the observer
  const TrainedPolicy trained = train_test_policy(robot_, 51);
  io::write_file_new(dir_ / "store" / policy_server::store_file_name(1), trained.text);
  const std::string robot_line = "robot: " + kRobotFile.string() + "\n";
  auto& display = launch(kDisplayExe,
                         write_config("display", robot_line + "snapshot_file: snapshot.json\n"
                                                 "snapshot_period_ms: 100\nhttp_port: 0\n"
                                                 "record_file: instructions.jsonl\n"),
                         "display");
  auto& server = launch(kPolicyServerExe, write_config("ps", robot_line + "model_store: store\n"),
                        "ps");
  auto& sim = launch(kSimExe,
                     write_config("sim", robot_line + "cycles: 1\nspeed: 4\nloop: true\n"
                                                      "wait_for_readers: 1\n"),
                     "sim");
  // Poll the snapshot (bounded) until it shows served instructions and all three services.
  nlohmann::json snap;
  bool seen = false;
  const auto until = Clock::now() + 30s;
  while (!seen && Clock::now() < until) {
    std::this_thread::sleep_for(100ms);
    const std::string text = read_file(dir_ / "snapshot.json");
    if (text.empty()) continue;
    snap = nlohmann::json::parse(text);
    seen = snap["robots"].contains("sim1") && snap["robots"]["sim1"].contains("instruction") &&
           snap["robots"]["sim1"]["instruction"]["status"] == "ok" &&
           snap["robots"]["sim1"]["instruction"]["policy_version"] == 1 &&
           snap["services"].contains("ps") && snap["services"].contains("sim") &&
           snap["services"]["ps"]["policy_version"] == 1;  // status and instructions race
  }
  ASSERT_TRUE(seen) << snap.dump(2) << log_of("display") << log_of("ps");
  EXPECT_EQ(snap["robots"]["sim1"]["instruction"]["joints"].size(), robot_.dof());
  const std::uint64_t received = snap["robots"]["sim1"]["instructions"].get<std::uint64_t>();
  std::this_thread::sleep_for(500ms);  // more instructions (100 per second at speed 4)
  EXPECT_EQ(sim.stop(SIGTERM, 2s), std::optional<int>(0));
  EXPECT_EQ(server.stop(SIGTERM, 2s), std::optional<int>(0));
  EXPECT_EQ(display.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("display");
  // The record holds one JSON line per instruction the display received.
  std::ifstream record(dir_ / "instructions.jsonl");
  std::string line;
  std::size_t lines = 0;
  while (std::getline(record, line)) {
    EXPECT_EQ(nlohmann::json::parse(line)["robot_id"], "sim1");
    ++lines;
  }
  EXPECT_GE(lines, received);  // every instruction counted in the snapshot is in the record
  EXPECT_GT(lines, 10u);
  EXPECT_NE(log_of("display").find("robot 'sim1': do "), std::string::npos);
}

// Closed loop: the simulated operator executes the instructed stick commands.
TEST_F(BenchTest, SimulatedOperatorFollowsInstructions) {
  open_participant(kDomainBenchFollow);
  const TrainedPolicy trained = train_test_policy(robot_, 71);
  io::write_file_new(dir_ / "store" / policy_server::store_file_name(1), trained.text);
  dds::Reader<msg::InstructionPubSubType> instructions(
      *participant_, dds::topics::kInstruction, 100000);
  dds::Reader<msg::RobotStatePubSubType> states(
      *participant_, dds::topics::kLiveState, 100000, dds::qos::Tuning{200ms});
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  const std::string robot_line = "robot: " + kRobotFile.string() + "\n";
  auto& server = launch(kPolicyServerExe, write_config("ps", robot_line + "model_store: store\n"),
                        "ps");
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                          20s));
  auto& sim = launch(kSimExe, write_config("sim", robot_line + "operator: follow\nspeed: 2\n"
                                                             "wait_for_readers: 2\n"),
                     "sim");
  // Run the loop until the operator has done as told at least once and 100 instructions came,
  // bounded (a loaded machine answers fewer samples per second).
  std::vector<msg::Instruction> got;
  std::vector<msg::RobotState> seen;
  bool matched = false;
  const auto until = Clock::now() + 30s;
  while (Clock::now() < until && !(matched && got.size() >= 100)) {
    if (auto m = instructions.take(50ms)) {
      matched = matched || m->operator_matches();
      got.push_back(*m);
    }
    while (auto s = states.try_take()) seen.push_back(*s);
  }
  ASSERT_GT(got.size(), 50u) << log_of("sim") << log_of("ps");
  // The operator moves the joints as instructed: its executed stick deflections are the
  // instructed ones of an instruction it received, and it ends up doing what it was told.
  const ControlPattern& pattern = *robot_.find_pattern("iso");
  std::size_t moving = 0, executed = 0;
  for (const auto& s : seen) {
    bool any = false;
    for (double v : s.velocity()) any = any || v != 0.0;
    moving += any ? 1 : 0;
  }
  for (const auto& ins : got) {
    if (ins.status() != msg::INSTRUCTION_OK) continue;
    const Eigen::VectorXd v =
        pattern.joint_velocities(robot_.joints, sim_node::axis_deflections(pattern, ins.sticks()));
    for (const auto& s : seen) {
      if (s.sequence_number() != ins.source_sequence() + 1) continue;  // the next sample
      bool same = true;
      for (std::size_t j = 0; j < robot_.dof(); ++j) {
        same = same && (s.velocity()[j] == v[static_cast<Eigen::Index>(j)] ||
                        s.velocity()[j] == 0.0);  // 0 where a joint limit stopped it
      }
      executed += same ? 1 : 0;
    }
  }
  const auto matches = std::count_if(got.begin(), got.end(),
                                     [](const auto& m) { return m.operator_matches(); });
  std::printf("%zu instructions, %zu of %zu states moving, %zu executed as instructed, "
              "%ld matching\n",
              got.size(), moving, seen.size(), executed, static_cast<long>(matches));
  EXPECT_GT(moving, seen.size() / 10);  // instructions also hold joints; limits stop others
  EXPECT_GT(executed, got.size() / 2);
  EXPECT_GT(matches, 0);
  EXPECT_EQ(sim.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("sim");
  EXPECT_EQ(server.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("ps");
}

// This process plays the robot: no-task, ok, stale-state and bad-state answers of a real policy
// server.
TEST_F(BenchTest, PolicyServerReportsNoTaskAndStaleState) {
  open_participant(kDomainBenchStatuses);
  const TrainedPolicy trained = train_test_policy(robot_, 81);
  io::write_file_new(dir_ / "store" / policy_server::store_file_name(1), trained.text);
  dds::Reader<msg::InstructionPubSubType> instructions(
      *participant_, dds::topics::kInstruction, 10000);
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  dds::Writer<msg::RobotStatePubSubType> states(*participant_, dds::topics::kLiveState,
      dds::qos::Tuning{200ms});
  dds::Writer<msg::TaskConfigPubSubType> tasks(*participant_, dds::topics::kTaskConfig);
  auto& server = launch(kPolicyServerExe,
                        write_config("ps", "robot: " + kRobotFile.string() +
                                               "\nmodel_store: store\nstate_deadline_ms: 200\n"),
                        "ps");
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                          20s));
  ASSERT_TRUE(states.wait_for_matched(1, 10s));
  ASSERT_TRUE(tasks.wait_for_matched(1, 10s));
  const Demonstration& demo = trained.data.demos.front().demo;
  std::uint64_t seq = 0;
  auto send = [&](std::size_t n) {
    for (std::size_t k = 0; k < n; ++k, ++seq) {
      const auto i = static_cast<Eigen::Index>(seq % demo.size());
      const msg::RobotState st = wire::state_message(
          "r7", 0.04 * static_cast<double>(seq), seq, demo.position.row(i).transpose(),
          demo.velocity.row(i).transpose(), demo.pose.row(i).transpose());
      ASSERT_EQ(states.write(st), ReturnCode_t::RETCODE_OK);
      std::this_thread::sleep_for(40ms);  // the robot's 25 Hz
    }
  };
  auto wait_for = [&](msg::InstructionStatus want, std::chrono::milliseconds timeout) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      auto m = instructions.take(100ms);
      if (m && m->robot_id() == "r7" && m->status() == want) return true;
    }
    return false;
  };
  auto task = [&](const std::vector<std::string>& names, std::uint64_t revision) {
    std::vector<TaskObject> objects;
    for (const auto& name : names) objects.push_back({name, Eigen::Vector3d(0.5, 0.1, 0.0)});
    const msg::TaskConfig t = wire::task_message("r7", revision, objects, 0.0);
    ASSERT_EQ(tasks.write(t), ReturnCode_t::RETCODE_OK);
    ASSERT_TRUE(tasks.wait_for_acknowledgments(2s));
  };

  send(5);  // no task configuration yet
  EXPECT_TRUE(wait_for(msg::INSTRUCTION_NO_TASK, 3s)) << log_of("ps");
  task({"pile", "lorry"}, 1);  // the policy needs a truck: still no usable task
  send(5);
  EXPECT_TRUE(wait_for(msg::INSTRUCTION_NO_TASK, 3s));
  task({"pile", "truck"}, 2);
  send(10);
  EXPECT_TRUE(wait_for(msg::INSTRUCTION_OK, 3s)) << log_of("ps");
  // Silence: the requested deadline (200 ms) expires and the server says so once.
  const auto t = Clock::now();
  EXPECT_TRUE(wait_for(msg::INSTRUCTION_STALE_STATE, 3s)) << log_of("ps");
  std::printf("stale-state reported %.0f ms after the last sample\n", ms_since(t));
  send(3);
  EXPECT_TRUE(wait_for(msg::INSTRUCTION_OK, 3s));
  EXPECT_NE(log_of("ps").find("no object 'truck'"), std::string::npos) << log_of("ps");
  // Bad input on the wire: NaN velocity, NaN pose, wrong joint count, NaN position, missing
  // positions. Each is answered as bad-state and the server goes on serving the next good sample.
  auto send_bad = [&](int kind) {
    msg::RobotState st;
    st.robot_id("r7");
    st.stamp(0.04 * static_cast<double>(seq));
    st.sequence_number(seq++);
    st.velocity(kind == 2 ? std::vector<double>{0.0, 0.0} : std::vector<double>{0.0, 0.0, 0.0, 0.0});
    // Valid positions unless the fault is in them, so each sample is rejected for its own fault.
    if (kind != 4) st.position(std::vector<double>{0.0, 0.5, -1.0, -1.0});
    if (kind == 3) st.position()[2] = std::nan("");
    if (kind == 0) st.velocity()[1] = std::nan("");
    st.pose().x(kind == 1 ? std::nan("") : 0.4);
    st.pose().z(0.1);
    ASSERT_EQ(states.write(st), ReturnCode_t::RETCODE_OK);
    std::this_thread::sleep_for(40ms);
  };
  for (int kind = 0; kind < 5; ++kind) {
    send_bad(kind);
    EXPECT_TRUE(wait_for(msg::INSTRUCTION_BAD_STATE, 3s)) << "kind " << kind << log_of("ps");
  }
  send(3);
  EXPECT_TRUE(wait_for(msg::INSTRUCTION_OK, 3s)) << log_of("ps");
  EXPECT_NE(log_of("ps").find("velocity 1 not finite"), std::string::npos) << log_of("ps");
  EXPECT_NE(log_of("ps").find("end-effector pose not finite"), std::string::npos);
  EXPECT_NE(log_of("ps").find("2 velocities, the robot has 4 joints"), std::string::npos);
  EXPECT_NE(log_of("ps").find("position 2 not finite"), std::string::npos);
  EXPECT_NE(log_of("ps").find("0 positions, the robot has 4 joints"), std::string::npos);
  EXPECT_EQ(server.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("ps");
}

}  // namespace
}  // namespace coteach::test
