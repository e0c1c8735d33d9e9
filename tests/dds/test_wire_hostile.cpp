// Hostile wire input: the policy server, ingest and the display as real processes on loopback,
// fed malformed samples on the topics they subscribe to (sequences at and past their bounds,
// 10^5-element sequences, 1 MiB strings, invalid UTF-8, NaN / Inf / huge values, wrong joint
// counts, unknown and empty ids, stamps out of order or repeated). Each service must stay alive,
// count what it rejects, and still answer a well-formed request correctly afterwards; a process
// fed 10^5-element sequences must not keep the memory (docs/topics.md, "Malformed samples").
// Every wait is bounded and waits for evidence: an answer, a status counter, an HTTP reply.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bench_fixture.hpp"
#include "coteach/wire/demo_stream.hpp"
#include "coteach/app/policy_store.hpp"
#include "coteach/wire/training.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "policy_fixtures.hpp"
// Last: <resolv.h>, which httplib includes, defines a macro `_res` that breaks Eigen's headers.
#include <httplib.h>

namespace coteach::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::Clock;

constexpr std::size_t kHuge = 100000;         // elements of an unbounded-looking sequence
// Elements of a huge sequence on a best-effort topic (the live state): 32 KB, one datagram and
// well inside a shared-memory segment. A 10^5-element state (800 KB) is fragmented over UDP and
// often lost on the way, which is best effort working as specified, not the server's doing.
constexpr std::size_t kHugeBestEffort = 4000;
constexpr std::size_t kMiB = 1024 * 1024;     // bytes of a long string
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

/// A /proc/<pid>/status field in kB (VmRSS: resident now, VmHWM: peak resident).
long proc_kb(pid_t pid, const std::string& key) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

std::string long_string(char c) { return std::string(kMiB, c); }
// Key fields (@key ids) are at most 255 bytes from a Fast DDS 2.9 writer: the generated getKey
// serializes the key into a buffer of that size and throws for a longer one (docs/topics.md).
constexpr std::size_t kMaxKey = 255;
std::string long_key(char c) { return std::string(kMaxKey, c); }
const std::string kBadUtf8 = "robot\xff\xfe\xc3";  // not UTF-8: a lone continuation, a cut pair

class WireHostileTest : public BenchTest {
 protected:
  /// Waits (bounded) for a status of `name` whose counters satisfy pred; the last one seen is
  /// kept in last_ for the failure message.
  bool wait_counters(dds::Reader<msg::ServiceStatusPubSubType>& r, const std::string& name,
                     const std::function<bool(const msg::ServiceStatus&)>& pred,
                     std::chrono::milliseconds timeout = 10s) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      auto s = r.take(100ms);
      if (!s || s->name() != name) continue;
      last_ = *s;
      if (pred(*s)) return true;
    }
    return false;
  }
  std::string last_counters() const {
    std::string out = "last status of " + last_.name() + ":";
    for (const auto& c : last_.counters()) out += " " + c.name() + "=" + std::to_string(c.value());
    return out + " last_error: " + last_.last_error().substr(0, 300);
  }
  msg::ServiceStatus last_;
};

// ---------------------------------------------------------------------------------------------
// Policy server: rt/coteach/state/live, rt/coteach/task_config, rt/coteach/policy/model,
// rt/coteach/policy/command.

TEST_F(WireHostileTest, PolicyServerKeepsServing) {
  open_participant(kDomainWirePolicyServer);
  const TrainedPolicy trained = train_test_policy(robot_, 21);
  io::write_file_new(dir_ / "store" / app::store_file_name(1), trained.text);
  const Demonstration& demo = trained.data.demos.front().demo;
  const std::size_t dof = robot_.dof();

  dds::Reader<msg::InstructionPubSubType> instructions(
      *participant_, dds::topics::kInstruction, 4096);
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  // A long deadline on both ends: this test sends single samples, not a 25 Hz stream.
  dds::Writer<msg::RobotStatePubSubType> states(*participant_, dds::topics::kLiveState,
      dds::qos::Tuning{10s});
  dds::Writer<msg::TaskConfigPubSubType> tasks(*participant_, dds::topics::kTaskConfig);
  dds::Writer<msg::PolicyModelPubSubType> policies(*participant_, dds::topics::kPolicyModel);
  dds::Writer<msg::PolicyCommandPubSubType> commands(*participant_, dds::topics::kPolicyCommand);

  auto& server = launch(kPolicyServerExe,
                        write_config("ps", "robot: " + kRobotFile.string() +
                                               "\nmodel_store: store\nstate_deadline_ms: 10000\n"
                                               "status_period_ms: 100\n"),
                        "ps");
  ASSERT_TRUE(wait_counters(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                            20s))
      << log_of("ps");
  ASSERT_TRUE(states.wait_for_matched(1, 10s));
  ASSERT_TRUE(instructions.wait_for_matched(1, 10s));

  std::uint64_t tasks_seen = 0;
  auto publish_task = [&](const std::string& robot_id, std::vector<msg::TaskObject> objects) {
    msg::TaskConfig t;
    t.robot_id(robot_id);
    t.stamp(0.0);
    t.revision(1);
    t.objects(std::move(objects));
    ASSERT_TRUE(tasks.write_reliably(t, 5s));
    ++tasks_seen;
    // Evidence that the server took it: its task_configs counter.
    ASSERT_TRUE(wait_counters(status, "ps", [&](const auto& s) {
      return counter(s, "task_configs") >= tasks_seen;
    })) << last_counters();
  };
  const std::vector<msg::TaskObject> objects = wire::objects_message(demo.objects);

  std::uint64_t sequence = 0;
  std::size_t sample = 0;  // next demo sample to send for sim1: stamps increase
  auto valid_state = [&](const std::string& robot_id) {
    return wire::state_message(robot_id, demo, std::min(sample++, demo.size() - 1), 0.0,
                              sequence++);
  };
  // Sends one state and waits (bounded) for the instruction answering it. The live state is
  // best effort: a sample lost on the way is sent again, at most three times.
  auto answer = [&](const msg::RobotState& s) -> std::optional<msg::Instruction> {
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (states.write(s) != ReturnCode_t::RETCODE_OK) continue;
      const auto until = Clock::now() + 2s;
      while (Clock::now() < until) {
        auto m = instructions.take(100ms);
        if (m && m->status() != msg::INSTRUCTION_STALE_STATE &&
            m->source_sequence() == s.sequence_number() && m->robot_id() == s.robot_id()) {
          return m;
        }
      }
    }
    return std::nullopt;
  };
  auto all_finite = [](const msg::Instruction& m) {
    bool ok = std::isfinite(m.confidence()) && std::isfinite(m.target().distance()) &&
              std::isfinite(m.target().progress()) && std::isfinite(m.target().pitch_error()) &&
              std::isfinite(m.target().time_remaining());
    for (const auto& j : m.joints()) ok = ok && std::isfinite(j.magnitude());
    for (const auto& s : m.sticks()) ok = ok && std::isfinite(s.deflection());
    return ok;
  };

  publish_task("sim1", objects);
  {
    const auto first = answer(valid_state("sim1"));
    ASSERT_TRUE(first.has_value()) << log_of("ps");
    ASSERT_EQ(first->status(), msg::INSTRUCTION_OK) << log_of("ps");
  }

  // Live states: each answered with the status the sample deserves.
  struct Case {
    std::string name;
    std::function<void(msg::RobotState&)> mutate;
    msg::InstructionStatus expected;
  };
  auto resize = [](std::size_t n) {
    return [n](msg::RobotState& s) {
      s.position(std::vector<double>(n, 0.1));
      s.velocity(std::vector<double>(n, 0.0));
    };
  };
  const std::vector<Case> cases = {
      {"32 joints (the IDL bound)", resize(32), msg::INSTRUCTION_BAD_STATE},
      {"33 joints (past the bound)", resize(33), msg::INSTRUCTION_BAD_STATE},
      {"4000 joints", resize(kHugeBestEffort), msg::INSTRUCTION_BAD_STATE},
      {"one joint short", resize(dof - 1), msg::INSTRUCTION_BAD_STATE},
      {"no joints", resize(0), msg::INSTRUCTION_BAD_STATE},
      {"one velocity more than positions",
       [](msg::RobotState& s) { s.velocity().push_back(0.0); }, msg::INSTRUCTION_BAD_STATE},
      {"NaN velocity", [](msg::RobotState& s) { s.velocity()[1] = kNaN; },
       msg::INSTRUCTION_BAD_STATE},
      {"Inf position", [](msg::RobotState& s) { s.position()[0] = kInf; },
       msg::INSTRUCTION_BAD_STATE},
      {"-Inf velocity", [](msg::RobotState& s) { s.velocity()[3] = -kInf; },
       msg::INSTRUCTION_BAD_STATE},
      {"NaN pose", [](msg::RobotState& s) { s.pose().z(kNaN); }, msg::INSTRUCTION_BAD_STATE},
      {"NaN stamp", [](msg::RobotState& s) { s.stamp(kNaN); }, msg::INSTRUCTION_BAD_STATE},
      {"Inf stamp", [](msg::RobotState& s) { s.stamp(kInf); }, msg::INSTRUCTION_BAD_STATE},
      {"velocity 1e300 rad/s", [](msg::RobotState& s) { s.velocity()[0] = 1e300; },
       msg::INSTRUCTION_BAD_STATE},
      {"position -1e300 rad", [](msg::RobotState& s) { s.position()[2] = -1e300; },
       msg::INSTRUCTION_BAD_STATE},
      {"stamp 1e300 s", [](msg::RobotState& s) { s.stamp(1e300); }, msg::INSTRUCTION_BAD_STATE},
      {"4000 joystick deflections",
       [](msg::RobotState& s) { s.joystick(std::vector<double>(kHugeBestEffort, kNaN)); },
       msg::INSTRUCTION_OK},
      {"stamp earlier than the previous sample", [](msg::RobotState& s) { s.stamp(s.stamp() - 5); },
       msg::INSTRUCTION_OK},
      {"stamp of an earlier sample again",
       [&](msg::RobotState& s) { s.stamp(demo.time[sample - 2]); }, msg::INSTRUCTION_OK},
      {"unknown robot", [](msg::RobotState& s) { s.robot_id("ghost"); }, msg::INSTRUCTION_NO_TASK},
      {"empty robot id", [](msg::RobotState& s) { s.robot_id(""); }, msg::INSTRUCTION_NO_TASK},
      {"255-byte robot id", [](msg::RobotState& s) { s.robot_id(long_key('r')); },
       msg::INSTRUCTION_NO_TASK},
      {"robot id not UTF-8", [](msg::RobotState& s) { s.robot_id(kBadUtf8); },
       msg::INSTRUCTION_NO_TASK},
  };
  std::uint64_t bad = 0;
  const long rss_before = proc_kb(server.pid(), "VmRSS");
  for (const Case& c : cases) {
    msg::RobotState s = valid_state("sim1");
    c.mutate(s);
    const auto got = answer(s);
    if (!got) wait_counters(status, "ps", [](const auto&) { return false; }, 1500ms);
    ASSERT_TRUE(got.has_value()) << c.name << ": no answer; " << last_counters() << "\n"
                                 << log_of("ps");
    EXPECT_EQ(got->status(), c.expected) << c.name;
    if (got->status() == msg::INSTRUCTION_OK) {
      EXPECT_TRUE(all_finite(*got)) << c.name;
      EXPECT_EQ(got->joints().size(), dof) << c.name;
    }
    if (c.expected == msg::INSTRUCTION_BAD_STATE) ++bad;
  }
  // Memory: twenty more 4000-joint samples leave the resident size where it was.
  for (int i = 0; i < 20; ++i) {
    msg::RobotState s = valid_state("sim1");
    resize(kHugeBestEffort)(s);
    const auto got = answer(s);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->status(), msg::INSTRUCTION_BAD_STATE);
    ++bad;
  }
  const long rss_after = proc_kb(server.pid(), "VmRSS");
  std::printf("policy server RSS %ld kB before the battery, %ld kB after (+%ld kB)\n", rss_before,
              rss_after, rss_after - rss_before);
  EXPECT_LT(rss_after - rss_before, 32 * 1024);
  ASSERT_TRUE(wait_counters(status, "ps", [&](const auto& s) {
    return counter(s, "states_malformed") == bad;
  })) << last_counters();

  // Task configurations of other robots: unusable ones are reported, never served from.
  auto object = [](const std::string& name, double x) {
    msg::TaskObject o;
    o.name(name);
    o.position({x, 1.0, 0.0});
    return o;
  };
  std::vector<msg::TaskObject> nan_objects = objects;
  nan_objects[0].position()[1] = kNaN;
  std::vector<msg::TaskObject> huge_objects = objects;
  huge_objects[1].position()[0] = 1e300;
  std::vector<msg::TaskObject> many_objects;
  for (std::size_t k = 0; k < kHuge; ++k) many_objects.push_back(object("o" + std::to_string(k), 1));
  for (const auto& o : objects) many_objects.push_back(o);
  std::vector<msg::TaskObject> long_names = {object(long_string('o'), 1.0), object("", 2.0)};
  const std::vector<std::pair<std::string, std::vector<msg::TaskObject>>> task_cases = {
      {"task_nan", nan_objects},
      {"task_huge", huge_objects},
      {"task_missing", long_names},
      {"task_empty", {}},
  };
  for (const auto& [robot_id, objs] : task_cases) {
    publish_task(robot_id, objs);
    msg::RobotState s = wire::state_message(robot_id, demo, 0, 0.0, sequence++);
    const auto got = answer(s);
    ASSERT_TRUE(got.has_value()) << robot_id << log_of("ps");
    EXPECT_EQ(got->status(), msg::INSTRUCTION_NO_TASK) << robot_id;
  }
  ASSERT_TRUE(wait_counters(status, "ps", [&](const auto& s) {
    return counter(s, "tasks_unusable") == task_cases.size();
  })) << last_counters();
  // 10^5 extra objects besides the ones the policy needs: served.
  publish_task("task_many", many_objects);
  {
    const auto got = answer(wire::state_message("task_many", demo, 0, 0.0, sequence++));
    ASSERT_TRUE(got.has_value()) << log_of("ps");
    EXPECT_EQ(got->status(), msg::INSTRUCTION_OK);
  }

  // Policy models that must not be installed, and commands that cannot apply.
  std::uint64_t offered = 0;
  auto offer = [&](const std::string& robot_name, std::uint64_t version, const std::string& text,
                   const std::string& hash) {
    msg::PolicyModel m;
    m.robot_name(robot_name);
    m.version(version);
    m.text(text);
    m.content_hash(hash);
    m.producer("hostile");
    ASSERT_TRUE(policies.write_reliably(m, 5s));
    ++offered;
    ASSERT_TRUE(wait_counters(status, "ps", [&](const auto& s) {
      return counter(s, "policies_received") >= offered;
    })) << last_counters();
  };
  const std::string hash(64, 'c');
  std::uint64_t rejected = 0;
  offer(robot_.name, 2, long_string('x'), std::string(64, 'a'));
  offer(robot_.name, 3, trained.text, std::string(64, 'b'));  // announced hash is not the text's
  offer(robot_.name, 4, trained.text.substr(0, trained.text.size() / 2), hash);
  offer(robot_.name, 5, std::string(5 * kMiB, '#'), hash);  // past the policy file limit
  offer(robot_.name, 6, "\xff\xfe" + trained.text, hash);
  rejected = 5;
  ASSERT_TRUE(wait_counters(status, "ps", [&](const auto& s) {
    return counter(s, "policies_rejected") == rejected;
  })) << last_counters();
  offer(long_key('n'), 7, trained.text, hash);  // another robot's: ignored
  offer("", 8, trained.text, hash);
  {
    msg::PolicyCommand c;
    c.kind(msg::POLICY_PIN);
    c.target(long_string('t'));  // another server's: ignored
    c.command_number(1);
    ASSERT_TRUE(commands.write_reliably(c, 5s));
    c.target("");
    c.version(std::numeric_limits<std::uint64_t>::max());  // no such version
    c.command_number(2);
    ASSERT_TRUE(commands.write_reliably(c, 5s));
    c.kind(msg::POLICY_ROLLBACK);  // there is no earlier version
    c.command_number(3);
    ASSERT_TRUE(commands.write_reliably(c, 5s));
    c.kind(static_cast<msg::PolicyCommandKind>(77));  // no such command
    c.command_number(4);
    ASSERT_TRUE(commands.write_reliably(c, 5s));
  }
  ASSERT_TRUE(wait_counters(status, "ps", [&](const auto& s) {
    return counter(s, "commands") == 3 && s.policy_version() == 1 &&
           counter(s, "policies_rejected") == rejected;
  })) << last_counters();

  // Still alive, still serving version 1, and still right: a fresh robot's instructions equal
  // the offline Instructor's on the same samples, field by field.
  ASSERT_TRUE(server.running()) << log_of("ps");
  {
    const auto got = answer(valid_state("sim1"));
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->status(), msg::INSTRUCTION_OK);
    EXPECT_EQ(got->policy_version(), 1u);
    EXPECT_TRUE(all_finite(*got));
  }
  publish_task("probe", objects);
  const InstructionPolicy policy = io::parse_policy(trained.text, "offline", &robot_);
  Instructor offline(policy, robot_, "iso");
  const auto ordered = objects_in_policy_order(policy, demo.objects);
  ASSERT_TRUE(ordered.has_value());
  offline.reset(*ordered);
  for (std::size_t i = 0; i < 30; ++i) {
    const auto got = answer(wire::state_message("probe", demo, i, 0.0, sequence++));
    ASSERT_TRUE(got.has_value()) << "probe sample " << i;
    ASSERT_EQ(got->status(), msg::INSTRUCTION_OK) << "probe sample " << i;
    const Instruction& want = offline.step(
        demo.time[i], demo.position.row(static_cast<Eigen::Index>(i)).eval().data(),
        demo.velocity.row(static_cast<Eigen::Index>(i)).eval().data());
    EXPECT_EQ(got->instructed_primitive(), primitive_to_string(want.instructed, dof)) << i;
    EXPECT_EQ(got->current_primitive(), primitive_to_string(want.current, dof)) << i;
    EXPECT_EQ(got->confidence(), want.confidence) << i;
    ASSERT_EQ(got->joints().size(), dof);
    for (std::size_t j = 0; j < dof; ++j) {
      EXPECT_EQ(got->joints()[j].magnitude(),
                std::abs(want.desired_velocity[static_cast<Eigen::Index>(j)]))
          << i;
    }
    EXPECT_EQ(got->target().distance(), want.target.distance) << i;
  }
  EXPECT_EQ(server.stop(SIGTERM, 5s), std::optional<int>(0)) << log_of("ps");
  // Messages stay bounded: no whole 255-byte id in a log line.
  EXPECT_EQ(log_of("ps").find(long_key('r')), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Ingest: rt/coteach/state/demo (recordings) and rt/coteach/dataset/request.

TEST_F(WireHostileTest, IngestKeepsRecording) {
  open_participant(kDomainWireIngest);
  sim::SimOptions opts;
  opts.demos = 2;
  opts.cycles = 1;
  opts.seed = 17;
  const auto simulated = sim::simulate_truck_loading(robot_, opts);
  const Demonstration& demo = simulated.demos[0].demo;
  const Demonstration& demo2 = simulated.demos[1].demo;
  const std::size_t dof = robot_.dof();

  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  dds::Writer<msg::DemoEventPubSubType> recordings(*participant_, dds::topics::kDemoState,
      dds::qos::Tuning{.max_blocking = 2000ms});
  dds::Writer<msg::DatasetRequestPubSubType> requests(*participant_, dds::topics::kDatasetRequest);
  auto& ingest = launch(kIngestExe,
                        write_config("ingest", "dataset_dir: data\nrobot: " + kRobotFile.string() +
                                                   "\nrobot_ids: [sim1]\nwatch_period_ms: 0\n"
                                                   "status_period_ms: 100\n"),
                        "ingest");
  ASSERT_TRUE(recordings.wait_for_matched(1, 20s)) << log_of("ingest");
  ASSERT_TRUE(requests.wait_for_matched(1, 10s)) << log_of("ingest");

  auto send = [&](const std::vector<msg::DemoEvent>& events) {
    for (const auto& e : events) ASSERT_TRUE(recordings.write_reliably(e, 10s));
  };
  std::uint64_t stored = 0, rejected = 0;
  auto settled = [&](const char* what) {
    ASSERT_TRUE(wait_counters(status, "ingest", [&](const auto& s) {
      return counter(s, "recordings_stored") == stored &&
             counter(s, "recordings_rejected") == rejected;
    })) << what << ": expected stored=" << stored << " rejected=" << rejected << "; "
        << last_counters() << "\n"
        << log_of("ingest");
  };
  auto events = [&](const std::string& robot_id, const std::string& demo_id,
                    const Demonstration& d = Demonstration{}) {
    return wire::demo_events("", robot_id, demo_id, d.size() ? d : demo);
  };
  // The first `samples` samples only (each event carries the demo id: a 1 MiB id makes every
  // event 1 MiB).
  auto cut_to = [](std::vector<msg::DemoEvent> ev, std::size_t samples) {
    ev.erase(ev.begin() + 1 + static_cast<std::ptrdiff_t>(samples), ev.end() - 1);
    ev.back().sample_count(samples);
    return ev;
  };
  // A first recording makes the dataset (and fixes its task objects).
  send(events("sim1", "valid1"));
  ++stored;
  settled("valid1");

  // Recordings that must be rejected, each framed BEGIN ... END.
  struct Case {
    std::string name;
    std::function<void(std::vector<msg::DemoEvent>&)> mutate;
  };
  auto joints = [](std::size_t n) {
    return [n](std::vector<msg::DemoEvent>& ev) {
      for (auto& e : ev) {
        if (e.kind() != msg::DEMO_SAMPLE) continue;
        e.state().position(std::vector<double>(n, 0.1));
        e.state().velocity(std::vector<double>(n, 0.0));
      }
    };
  };
  auto at_sample = [](std::size_t i, std::function<void(msg::RobotState&)> f) {
    return [i, f](std::vector<msg::DemoEvent>& ev) { f(ev[1 + i].state()); };
  };
  auto objects = [](std::function<void(std::vector<msg::TaskObject>&)> f) {
    return [f](std::vector<msg::DemoEvent>& ev) { f(ev.front().objects()); };
  };
  const std::vector<Case> cases = {
      {"32 joints", joints(32)},
      {"33 joints", joints(33)},
      {"one joint short", joints(dof - 1)},
      {"NaN velocity", at_sample(5, [](auto& s) { s.velocity()[2] = kNaN; })},
      {"Inf position", at_sample(7, [](auto& s) { s.position()[0] = kInf; })},
      {"NaN pose", at_sample(3, [](auto& s) { s.pose().x(kNaN); })},
      {"velocity 1e300 rad/s", at_sample(4, [](auto& s) { s.velocity()[1] = 1e300; })},
      {"NaN first stamp", at_sample(0, [](auto& s) { s.stamp(kNaN); })},
      {"-Inf first stamp", at_sample(0, [](auto& s) { s.stamp(-kInf); })},
      {"stamp out of order", at_sample(9, [](auto& s) { s.stamp(s.stamp() - 1.0); })},
      {"stamp repeated", at_sample(9, [&](auto& s) { s.stamp(demo.time[8]); })},
      {"END count wrong", [](auto& ev) { ev.back().sample_count(ev.back().sample_count() + 1); }},
      {"no task objects", objects([](auto& o) { o.clear(); })},
      {"NaN object position", objects([](auto& o) { o[0].position()[2] = kNaN; })},
      {"empty object name", objects([](auto& o) { o[0].name(""); })},
      {"other object names than the dataset's", objects([](auto& o) { o[0].name("elsewhere"); })},
      {"10^5 task objects",
       objects([](auto& o) {
         for (std::size_t k = 0; k < kHuge; ++k) {
           msg::TaskObject x;
           x.name("o" + std::to_string(k));
           o.push_back(x);
         }
       })},
      {"interrupted by the next BEGIN", [](auto& ev) { ev.pop_back(); }},
  };
  for (const Case& c : cases) {
    auto ev = events("sim1", "bad_" + std::to_string(rejected));
    c.mutate(ev);
    send(ev);
    ++rejected;
    if (c.name == "interrupted by the next BEGIN") {
      // The interruption shows once the next BEGIN comes: a recording that is itself rejected.
      auto next = events("sim1", "bad_end");
      next.back().sample_count(0);
      send(next);
      ++rejected;
    }
    settled(c.name.c_str());
  }
  // Events of robots this ingest does not record, and events without a BEGIN: ignored. The
  // rejected recording after them (same writer, in order) shows they have been taken.
  send(events("ghost", "ghost_demo"));
  send(events("", ""));
  {
    auto orphan = events("sim1", "orphan");
    orphan.erase(orphan.begin());  // SAMPLEs and an END without a BEGIN
    send(orphan);
    auto ev = events("sim1", "after_ignored");
    joints(0)(ev);
    send(ev);
    ++rejected;
    settled("ignored events");
  }
  // Ids at the limits: recorded, under a file name that fits the file system.
  send(cut_to(events("sim1", long_string('d')), 5));
  ++stored;
  settled("1 MiB demo id");
  send(events("sim1", ""));
  ++stored;
  settled("empty demo id");
  send(events("sim1", kBadUtf8));
  ++stored;
  settled("demo id not UTF-8");

  // Memory: recordings of 10^5-joint samples (1.6 MB each) are not kept. Resident size after
  // a first recording of 40 such samples and after a second one: no growth between them.
  auto huge_recording = [&](std::size_t samples, const std::string& id) {
    auto ev = cut_to(events("sim1", id), samples);
    joints(kHuge)(ev);
    send(ev);
    ++rejected;
    settled(id.c_str());
  };
  const long rss_start = proc_kb(ingest.pid(), "VmRSS");
  huge_recording(40, "huge_1");
  const long rss_first = proc_kb(ingest.pid(), "VmRSS");
  huge_recording(40, "huge_2");
  const long rss_second = proc_kb(ingest.pid(), "VmRSS");
  std::printf("ingest RSS %ld kB; after 40 samples of 10^5 joints %ld kB; after 40 more %ld kB "
              "(peak %ld kB)\n",
              rss_start, rss_first, rss_second, proc_kb(ingest.pid(), "VmHWM"));
  EXPECT_LT(rss_second - rss_first, 24 * 1024);

  // Requests with hostile fields: answered or ignored, and never written into the journal whole.
  {
    msg::DatasetRequest r;
    r.dataset("data");
    r.revision(1);
    r.requester(long_string('q'));
    r.request_number(1);
    ASSERT_TRUE(requests.write_reliably(r, 5s));
    r.requester(kBadUtf8);
    r.request_number(2);
    std::vector<std::string> ids(kHuge, "nope");
    r.demo_ids(ids);
    ASSERT_TRUE(requests.write_reliably(r, 5s));
    r.dataset(long_string('s'));
    ASSERT_TRUE(requests.write_reliably(r, 5s));
    r.dataset("data");
    r.demo_ids({});
    r.requester("");
    ASSERT_TRUE(requests.write_reliably(r, 5s));
    ASSERT_TRUE(wait_counters(status, "ingest", [&](const auto& s) {
      return counter(s, "requests") == 3 && counter(s, "queued_demos") == 0;
    })) << last_counters() << log_of("ingest");
  }

  // Still alive and still recording: a well-formed recording is stored, and the dataset on
  // disk loads with the project's own reader and holds exactly the recordings stored.
  ASSERT_TRUE(ingest.running()) << log_of("ingest");
  send(events("sim1", "valid2", demo2));
  ++stored;
  settled("valid2");
  const io::Dataset ds = io::load_dataset(dir_ / "data" / "manifest.yaml");
  ASSERT_EQ(ds.demos.size(), stored);
  EXPECT_EQ(ds.demos.back().size(), demo2.size());
  EXPECT_EQ(ds.demos.back().time.back(), demo2.time.back());
  EXPECT_NEAR(ds.demos.back().velocity(3, 1), demo2.velocity(3, 1), 1e-12);
  for (const auto& entry : fs::directory_iterator(dir_ / "data")) {
    EXPECT_LT(entry.path().filename().string().size(), 256u);
  }
  // The journal stays one JSON document per line.
  std::ifstream journal(dir_ / "data" / "journal.jsonl");
  std::string line;
  std::size_t lines = 0;
  while (std::getline(journal, line)) {
    EXPECT_TRUE(nlohmann::json::accept(line)) << line.substr(0, 200);
    EXPECT_LT(line.size(), 64u * 1024u);
    ++lines;
  }
  EXPECT_GT(lines, stored);
  EXPECT_EQ(ingest.stop(SIGTERM, 5s), std::optional<int>(0)) << log_of("ingest");
  EXPECT_EQ(log_of("ingest").find(std::string(1000, 'd')), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Display: rt/coteach/instruction, rt/coteach/joystick, rt/coteach/status.

TEST_F(WireHostileTest, DisplayKeepsServing) {
  open_participant(kDomainWireDisplay);
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 256);
  dds::Writer<msg::InstructionPubSubType> instructions(*participant_, dds::topics::kInstruction);
  dds::Writer<msg::JoystickInputPubSubType> joysticks(*participant_, dds::topics::kJoystick);
  dds::Writer<msg::ServiceStatusPubSubType> statuses(*participant_, dds::topics::kStatus);
  auto& display = launch(kDisplayExe,
                         write_config("display", "robot: " + kRobotFile.string() +
                                                     "\nrobot_id: sim1\nhttp_port: 0\n"
                                                     "status_period_ms: 100\n"
                                                     "snapshot_file: snapshot.json\n"
                                                     "snapshot_period_ms: 50\n"
                                                     "record_file: record.jsonl\n"),
                         "display");
  ASSERT_TRUE(instructions.wait_for_matched(1, 20s)) << log_of("display");
  ASSERT_TRUE(joysticks.wait_for_matched(1, 10s));
  ASSERT_TRUE(wait_counters(status, "display", [](const auto&) { return true; }, 10s));
  // The page's port, from the display's log line (written before its first status).
  int port = 0;
  {
    const std::string log = log_of("display");
    const std::string key = "operator page on http://127.0.0.1:";
    const auto at = log.find(key);
    ASSERT_NE(at, std::string::npos) << log;
    port = std::stoi(log.substr(at + key.size()));
  }
  httplib::Client http("127.0.0.1", port);
  http.set_connection_timeout(2, 0);
  http.set_read_timeout(5, 0);

  const ControlPattern& pattern = *robot_.find_pattern("iso");
  auto valid_instruction = [&](const std::string& robot_id, const std::string& instructed) {
    msg::Instruction m;
    m.robot_id(robot_id);
    m.status(msg::INSTRUCTION_OK);
    m.policy_version(1);
    m.subgoal(0);
    m.instructed_primitive(instructed);
    m.current_primitive(instructed);
    m.confidence(0.75);
    std::vector<msg::JointCommand> js(robot_.dof());
    for (std::size_t j = 0; j < js.size(); ++j) {
      js[j].joint(robot_.joints[j].name);
      js[j].direction(1);
      js[j].magnitude(0.1);
    }
    m.joints(js);
    std::vector<msg::StickCommand> ss(pattern.axes.size());
    for (std::size_t a = 0; a < ss.size(); ++a) {
      ss[a].stick(pattern.axes[a].stick);
      ss[a].axis(pattern.axes[a].axis);
      ss[a].deflection(0.5);
    }
    m.sticks(ss);
    m.plan_event("start");
    return m;
  };
  // Each sample is written and then waited for: the display's instruction counter, and a frame
  // after it (the page rendered it).
  std::uint64_t sent = 0, sent_sim1 = 0;
  auto deliver = [&](const msg::Instruction& m, const std::string& name) {
    ASSERT_TRUE(instructions.write_reliably(m, 5s)) << name;
    ++sent;
    if (m.robot_id() == "sim1") ++sent_sim1;
    std::uint64_t frames = 0;
    ASSERT_TRUE(wait_counters(status, "display", [&](const auto& s) {
      if (counter(s, "instructions") < sent) return false;
      if (frames == 0) frames = counter(s, "frames") + 1;
      return counter(s, "frames") > frames;
    })) << name << ": " << last_counters() << "\n" << log_of("display").substr(0, 4000);
  };
  struct Case {
    std::string name;
    std::function<void(msg::Instruction&)> mutate;
  };
  auto joints = [&](std::size_t n) {
    return [n, this](msg::Instruction& m) {
      std::vector<msg::JointCommand> js(n);
      for (std::size_t j = 0; j < n; ++j) {
        js[j].joint(robot_.joints[j % robot_.dof()].name);
        js[j].direction(static_cast<short>(j % 3) - 1);
        js[j].magnitude(1e300);
      }
      m.joints(js);
    };
  };
  const std::vector<Case> cases = {
      {"32 joint commands", joints(32)},
      {"33 joint commands", joints(33)},
      {"10^5 joint commands", joints(kHuge)},
      {"10^5 stick commands",
       [](auto& m) { m.sticks(std::vector<msg::StickCommand>(kHuge, m.sticks()[0])); }},
      {"10^5 ranked", [](auto& m) { m.ranked(std::vector<std::string>(kHuge, "2222")); }},
      {"no joints", [](auto& m) { m.joints({}); }},
      {"NaN everywhere",
       [](auto& m) {
         m.confidence(kNaN);
         for (auto& j : m.joints()) j.magnitude(kNaN);
         for (auto& s : m.sticks()) s.deflection(kNaN);
         m.target().distance(kNaN);
         m.target().progress(-kInf);
         m.target().pose().x(kInf);
         m.target().time_remaining(kNaN);
         m.target().timed(true);
       }},
      {"Inf magnitude", [](auto& m) { m.joints()[0].magnitude(kInf); }},
      {"direction 32767", [](auto& m) { m.joints()[1].direction(32767); }},
      {"unknown joint names", [](auto& m) { for (auto& j : m.joints()) j.joint("nope"); }},
      {"1 MiB primitive and plan event",
       [](auto& m) {
         m.instructed_primitive(long_string('2'));
         m.next_primitive(long_string('3'));
         m.plan_event(long_string('e'));
         m.target().object(long_string('o'));
         m.target().subgoal(3);
       }},
      {"strings not UTF-8",
       [](auto& m) {
         m.instructed_primitive(kBadUtf8);
         m.plan_event(kBadUtf8);
         m.joints()[0].joint(kBadUtf8);
         m.target().object(kBadUtf8);
         m.target().subgoal(1);
       }},
      {"unknown status", [](auto& m) { m.status(static_cast<msg::InstructionStatus>(77)); }},
      {"unknown robot", [](auto& m) { m.robot_id("ghost"); }},
      {"empty robot id", [](auto& m) { m.robot_id(""); }},
      {"255-byte robot id", [](auto& m) { m.robot_id(long_key('r')); }},
      {"robot id not UTF-8", [](auto& m) { m.robot_id(kBadUtf8); }},
  };
  const long rss_before = proc_kb(display.pid(), "VmRSS");
  for (const Case& c : cases) {
    msg::Instruction m = valid_instruction("sim1", "2322");
    c.mutate(m);
    deliver(m, c.name);
    ASSERT_TRUE(display.running()) << c.name << "\n" << log_of("display");
  }
  // The receive path keeps a few of the 2.4 MB samples in its history and the allocator keeps
  // what it freed, so the first huge samples raise the resident size once; what must not happen
  // is growth per sample: ten more of them add (almost) nothing.
  const long rss_primed = proc_kb(display.pid(), "VmRSS");
  for (int i = 0; i < 10; ++i) {
    msg::Instruction m = valid_instruction("sim1", "2322");
    joints(kHuge)(m);
    deliver(m, "10^5 joint commands again");
  }
  const long rss_after = proc_kb(display.pid(), "VmRSS");
  EXPECT_LT(rss_after - rss_primed, 16 * 1024) << "kB for ten more 10^5-joint instructions";

  // Joystick input and service status with hostile fields.
  std::vector<msg::JoystickInput> joystick_cases;
  {
    msg::JoystickInput j;
    j.robot_id("sim1");
    j.pattern("iso");
    j.axes(std::vector<msg::StickCommand>(kHuge, valid_instruction("sim1", "2").sticks()[0]));
    joystick_cases.push_back(j);
    for (auto& a : j.axes()) a.deflection(kNaN);
    joystick_cases.push_back(j);
    j.axes(valid_instruction("sim1", "2").sticks());
    j.pattern(long_string('p'));
    j.axes()[0].stick(kBadUtf8);
    joystick_cases.push_back(j);
    j.robot_id(kBadUtf8);
    joystick_cases.push_back(j);
  }
  for (const auto& j : joystick_cases) ASSERT_TRUE(joysticks.write_reliably(j, 5s));
  std::vector<msg::ServiceStatus> status_cases;
  {
    msg::ServiceStatus s;
    s.name("hostile_counters");
    s.state(msg::SERVICE_RUNNING);
    std::vector<msg::Counter> counters(kHuge);
    for (std::size_t k = 0; k < kHuge; ++k) counters[k].name("c" + std::to_string(k));
    s.counters(counters);
    status_cases.push_back(s);
    s.counters({});
    s.name(kBadUtf8);
    s.host(kBadUtf8);
    s.last_error(kBadUtf8);
    status_cases.push_back(s);
    s.name(long_key('n'));
    s.last_error(long_string('e'));
    s.state(static_cast<msg::ServiceState>(99));
    status_cases.push_back(s);
    s.name("");
    status_cases.push_back(s);
  }
  for (const auto& s : status_cases) ASSERT_TRUE(statuses.write_reliably(s, 5s));
  // Evidence that the display took them: its health report counts samples per topic.
  auto health = [&]() -> std::optional<nlohmann::json> {
    auto res = http.Get("/healthz");
    if (!res || res->status != 200) return std::nullopt;
    return nlohmann::json::parse(res->body);
  };
  {
    bool taken = false;
    nlohmann::json h;
    const auto until = Clock::now() + 10s;
    while (!taken && Clock::now() < until) {
      if (auto got = health()) {
        h = *got;
        // The status topic carries the display's own heartbeat too: at least ours.
        taken = h["topics"][dds::topics::kJoystick.name()]["samples"] == joystick_cases.size() &&
                h["topics"][dds::topics::kStatus.name()]["samples"].get<std::size_t>() >=
                    status_cases.size();
      }
      if (!taken) {
        // Wait for the next frame (25 Hz) by waiting for the next status heartbeat.
        wait_counters(status, "display", [](const auto&) { return true; }, 1s);
      }
    }
    ASSERT_TRUE(taken) << h.dump(2) << log_of("display").substr(0, 4000);
  }
  // One more frame after them.
  {
    std::uint64_t frames = 0;
    ASSERT_TRUE(wait_counters(status, "display", [&](const auto& s) {
      if (frames == 0) frames = counter(s, "frames") + 1;
      return counter(s, "frames") > frames;
    })) << last_counters() << "\n" << log_of("display").substr(0, 4000);
  }
  ASSERT_TRUE(display.running()) << log_of("display");
  std::printf("display RSS %ld kB before the instruction battery, %ld kB after it, %ld kB after "
              "ten more 10^5-joint instructions\n", rss_before, rss_primed, rss_after);
  EXPECT_LT(rss_after - rss_before, 128 * 1024);

  // Still serving: the page, the layout, the health report, and the state of a well-formed
  // instruction in the snapshot and on the event stream.
  deliver(valid_instruction("sim1", "1202"), "valid");
  {
    auto page = http.Get("/");
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, 200);
    EXPECT_NE(page->body.find("<html"), std::string::npos);
    auto layout = http.Get("/api/layout");
    ASSERT_TRUE(layout);
    EXPECT_EQ(layout->status, 200);
    EXPECT_TRUE(nlohmann::json::accept(layout->body));
    const auto h = health();
    ASSERT_TRUE(h.has_value());
    EXPECT_EQ((*h)["robot_id"], "sim1");
  }
  {
    // The snapshot is rewritten every 50 ms; wait for one written after the valid instruction.
    std::uint64_t snapshots = 0;
    ASSERT_TRUE(wait_counters(status, "display", [&](const auto& s) {
      if (snapshots == 0) snapshots = counter(s, "snapshots") + 1;
      return counter(s, "snapshots") > snapshots;
    }));
    const auto snap = nlohmann::json::parse(read_file(dir_ / "snapshot.json"));
    EXPECT_EQ(snap["robots"]["sim1"]["instruction"]["instructed"], "1202");
    EXPECT_EQ(snap["robots"]["sim1"]["instruction"]["status"], "ok");
    EXPECT_EQ(snap["robots"]["sim1"]["instructions"], sent_sim1);
  }
  {
    // The event stream: its next frame shows the valid instruction for sim1.
    std::string stream;
    nlohmann::json frame;
    http.Get("/events", [&](const char* data, std::size_t n) {
      stream.append(data, n);
      const auto at = stream.find("data: ");
      if (at == std::string::npos) return true;
      const auto end = stream.find("\n\n", at);
      if (end == std::string::npos) return true;
      frame = nlohmann::json::parse(stream.substr(at + 6, end - at - 6));
      return false;  // one frame is enough
    });
    ASSERT_FALSE(frame.is_null()) << stream.substr(0, 500);
    EXPECT_EQ(frame["robot_id"], "sim1");
    EXPECT_EQ(frame["instructed"], "1202");
    EXPECT_EQ(frame["status"], "ok");
    // "guidance" is not asserted: with no instruction for longer than the stale threshold
    // (the waits above), the page rightly reports guidance offline.
  }
  EXPECT_EQ(display.stop(SIGTERM, 5s), std::optional<int>(0)) << log_of("display");
  // The record holds one JSON document per instruction, the hostile ones included.
  std::ifstream record(dir_ / "record.jsonl");
  std::string line;
  std::uint64_t lines = 0;
  while (std::getline(record, line)) {
    EXPECT_TRUE(nlohmann::json::accept(line));
    ++lines;
  }
  EXPECT_EQ(lines, sent);
  EXPECT_EQ(log_of("display").find(long_key('r')), std::string::npos);
}

}  // namespace
}  // namespace coteach::test
