// Pure parts of the services, without DDS: demo reassembly (ingest), display model, conversion of
// instructions for the wire (policy server), policy store.
#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "coteach/app/policy_store.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/app/demo_stream.hpp"
#include "coteach/io/error.hpp"
#include "display_model.hpp"
#include "journal.hpp"
#include "../unit/temp_dir.hpp"
#include "policy_server_node.hpp"

namespace coteach {
namespace {

msg::DemoEvent event(msg::DemoEventKind kind, const std::string& demo, std::uint64_t count = 0,
                     double stamp = 0.0) {
  msg::DemoEvent e;
  e.robot_id("r1");
  e.demo_id(demo);
  e.kind(kind);
  e.sample_count(count);
  if (kind == msg::DEMO_BEGIN) {
    msg::TaskObject pile;
    pile.name("pile");
    pile.position({0.5, 0.0, 0.0});
    e.objects({pile});
  }
  if (kind == msg::DEMO_SAMPLE) {
    e.state().robot_id("r1");
    e.state().stamp(stamp);
    e.state().position({0.0, 0.1, -1.0, 0.2});
    e.state().velocity({0.0, 0.3, 0.0, 0.0});
  }
  return e;
}

TEST(DemoAssembler, CompleteDemoWithTaskObjects) {
  const RobotModel robot = sim::default_excavator();
  app::DemoAssembler a(robot);
  EXPECT_TRUE(a.feed(event(msg::DEMO_BEGIN, "d1")).empty());
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(a.feed(event(msg::DEMO_SAMPLE, "d1", 0, 0.04 * i)).empty());
  }
  const auto done = a.feed(event(msg::DEMO_END, "d1", 5));
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0].complete) << done[0].problem;
  EXPECT_EQ(done[0].demo.size(), 5u);
  EXPECT_DOUBLE_EQ(done[0].demo.velocity(2, 1), 0.3);
  ASSERT_EQ(done[0].demo.objects.size(), 1u);
  EXPECT_EQ(done[0].demo.objects[0].name, "pile");
}

TEST(DemoAssembler, MissingSamplesAndInterruptionsAreIncomplete) {
  const RobotModel robot = sim::default_excavator();
  app::DemoAssembler a(robot);
  a.feed(event(msg::DEMO_BEGIN, "d1"));
  for (int i = 0; i < 4; ++i) a.feed(event(msg::DEMO_SAMPLE, "d1", 0, 0.04 * i));
  auto done = a.feed(event(msg::DEMO_END, "d1", 5));  // one lost
  ASSERT_EQ(done.size(), 1u);
  EXPECT_FALSE(done[0].complete);
  EXPECT_NE(done[0].problem.find("announced 5"), std::string::npos);
  a.feed(event(msg::DEMO_BEGIN, "d2"));
  a.feed(event(msg::DEMO_SAMPLE, "d2", 0, 0.0));
  done = a.feed(event(msg::DEMO_BEGIN, "d3"));
  ASSERT_EQ(done.size(), 1u);
  EXPECT_FALSE(done[0].complete);
  EXPECT_EQ(done[0].demo_id, "d2");
  EXPECT_EQ(a.feed(event(msg::DEMO_END, "d3", 0)).size(), 1u);
  EXPECT_EQ(app::safe_file_stem("../a b"), "_._a_b");  // no separator, not hidden
}

TEST(DisplayModel, LogsChangesNotEverySample) {
  display::DisplayModel m;
  msg::Instruction i;
  i.robot_id("r1");
  i.status(msg::INSTRUCTION_OK);
  i.policy_version(1);
  i.instructed_primitive("2322");
  EXPECT_EQ(m.update(i).size(), 2u);  // status + instruction
  EXPECT_TRUE(m.update(i).empty());
  i.instructed_primitive("2212");
  EXPECT_EQ(m.update(i).size(), 1u);
  i.erroneous(true);
  i.current_primitive("1222");
  EXPECT_EQ(m.update(i).size(), 1u);
  const auto j = m.to_json();
  EXPECT_EQ(j["robots"]["r1"]["instructions"], 4);
  EXPECT_EQ(j["robots"]["r1"]["erroneous_actions"], 1);
  EXPECT_EQ(j["robots"]["r1"]["instruction"]["instructed"], "2212");
}

// Anyone on the domain can publish statuses and instructions: what the display keeps is bounded.
TEST(DisplayModel, KeepsABoundedNumberOfServicesRobotsAndCounters) {
  display::DisplayModel m;
  msg::ServiceStatus s;
  s.name("flood");
  s.state(msg::SERVICE_RUNNING);
  std::vector<msg::Counter> counters(100000);
  for (std::size_t k = 0; k < counters.size(); ++k) counters[k].name("c" + std::to_string(k));
  s.counters(counters);
  s.last_error(std::string(1 << 20, 'e'));
  EXPECT_EQ(m.update(s).size(), 1u);
  EXPECT_EQ(m.services().at("flood").counters().size(), display::DisplayModel::kMaxCounters);
  EXPECT_LT(m.services().at("flood").last_error().size(), 1024u);
  EXPECT_EQ(m.to_json()["services"]["flood"]["counters"].size(),
            display::DisplayModel::kMaxCounters);
  for (int k = 0; k < 200; ++k) {
    s.name("s" + std::to_string(k));
    m.update(s);
    msg::Instruction i;
    i.robot_id("r" + std::to_string(k));
    m.update(i);
  }
  EXPECT_EQ(m.services().size(), display::DisplayModel::kMaxTracked);
  EXPECT_EQ(m.robots().size(), display::DisplayModel::kMaxTracked);
  EXPECT_EQ(m.ignored(), 2u * 200u - 2u * display::DisplayModel::kMaxTracked + 1u);
  s.name("flood");  // a known service is still updated
  s.state(msg::SERVICE_STOPPING);
  EXPECT_EQ(m.update(s).size(), 1u);
}

TEST(PolicyServerConvert, JointsAndSticksFollowThePattern) {
  const RobotModel robot = sim::default_excavator();
  Instruction in;
  in.instructed = primitive_from_string("2312", 4);
  in.current = primitive_from_string("2222", 4);
  in.ranked = {in.instructed};
  in.desired_velocity = Eigen::Vector4d(0.0, -0.3, 0.4, 0.0);
  in.joystick = {0.0, 0.5, 0.5, 0.0};
  in.confidence = 0.7;
  in.next_ranked = {primitive_from_string("2232", 4)};
  in.event = PlanEvent::kArrived;
  in.target.subgoal = 3;
  in.target.object = 1;
  in.target.pose = ObjectState(0.1, -0.02, 0.3, 0.5);
  in.target.offset = ObjectState(0.06, 0.0, -0.08, 0.2);
  in.target.distance = 0.1;
  in.target.pitch_error = 0.2;
  in.target.progress = 0.4;
  msg::Instruction out;
  policy_server::fill_instruction(in, robot, *robot.find_pattern("iso"), {"pile", "truck"}, out);
  EXPECT_EQ(out.instructed_primitive(), "2312");
  ASSERT_EQ(out.joints().size(), 4u);
  EXPECT_EQ(out.joints()[1].joint(), "boom");
  EXPECT_EQ(out.joints()[1].direction(), -1);
  EXPECT_DOUBLE_EQ(out.joints()[1].magnitude(), 0.3);
  EXPECT_EQ(out.joints()[2].direction(), 1);
  EXPECT_EQ(out.joints()[0].direction(), 0);
  ASSERT_EQ(out.sticks().size(), 4u);
  EXPECT_EQ(out.sticks()[1].stick(), "left");
  EXPECT_EQ(out.sticks()[1].axis(), "y");
  EXPECT_DOUBLE_EQ(out.sticks()[1].deflection(), 0.5);
  // The target: object by name from the policy's list, poses in that object's frame.
  EXPECT_EQ(out.target().subgoal(), 3);
  EXPECT_EQ(out.target().object(), "truck");
  EXPECT_EQ(out.target().pose().x(), 0.1);
  EXPECT_EQ(out.target().pose().pitch(), 0.5);
  EXPECT_EQ(out.target().offset().z(), -0.08);
  EXPECT_EQ(out.target().distance(), 0.1);
  EXPECT_EQ(out.target().pitch_error(), 0.2);
  EXPECT_EQ(out.target().progress(), 0.4);
  EXPECT_FALSE(out.target().timed());
  EXPECT_EQ(out.next_primitive(), "2232");
  EXPECT_EQ(out.plan_event(), "arrived");

  // No target yet, a timed instruction, nothing to follow: empty object and next primitive.
  in.target = InstructionTarget{};
  in.next_ranked.clear();
  in.event = PlanEvent::kStart;
  policy_server::fill_instruction(in, robot, *robot.find_pattern("iso"), {"pile", "truck"}, out);
  EXPECT_EQ(out.target().subgoal(), -1);
  EXPECT_EQ(out.target().object(), "");
  EXPECT_EQ(out.next_primitive(), "");
  EXPECT_EQ(out.plan_event(), "start");
  in.target.subgoal = 0;
  in.target.object = 5;  // not in the list: no name rather than a wrong one
  in.target.timed = true;
  in.target.time_remaining = 0.6;
  policy_server::fill_instruction(in, robot, *robot.find_pattern("iso"), {"pile", "truck"}, out);
  EXPECT_EQ(out.target().object(), "");
  EXPECT_TRUE(out.target().timed());
  EXPECT_EQ(out.target().time_remaining(), 0.6);
}

TEST(ModelStore, NewVersionsNeverOverwrite) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("coteach_store_new_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  EXPECT_EQ(app::store_new_version(dir, "a").version, 1u);
  EXPECT_EQ(app::store_new_version(dir, "b").version, 2u);
  EXPECT_EQ(app::store_new_version(dir, "c", 10).version, 10u);
  const auto entries = app::scan_store(dir);
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[0].path.filename(), "policy-v000001.yaml");
  std::filesystem::remove_all(dir);
}

TEST(IngestJournal, KeepsRevisionsAcrossRestartsAndSurvivesATornLine) {
  test::TempDir tmp;
  const auto path = tmp.path() / "journal.jsonl";
  const std::vector<ingest::JournalDemo> demos{{"a", "a.csv", 10, std::string(64, '1')},
                                               {"b", "b.csv", 12, std::string(64, '2')}};
  {
    ingest::Journal j(path);
    EXPECT_EQ(j.revision("data"), 0u);
    j.record_announcement("data", 1, demos, 1.0);
    j.record_publication("data", 1, "a", 10, "announce", 1.5);
    j.record_announcement("data", 2, {demos[0]}, 2.0);
  }
  {
    std::ofstream(path, std::ios::app) << R"({"event":"publish","dataset":"da)";  // killed here
  }
  ingest::Journal j(path);
  EXPECT_EQ(j.revision("data"), 2u);
  ASSERT_EQ(j.announced("data").size(), 1u);
  EXPECT_EQ(j.announced("data")[0], demos[0]);
  EXPECT_EQ(j.published_count(), 1u);
  // The torn line is cut off: the next entry starts on a line of its own and reads back.
  j.record_publication("data", 2, "a", 10, "request", 3.0);
  EXPECT_EQ(ingest::Journal(path).published_count(), 2u);
}

TEST(IngestJournal, ACorruptEntryNamesFileAndLine) {
  test::TempDir tmp;
  const auto path = tmp.write("journal.jsonl",
                              "{\"event\":\"announce\",\"dataset\":\"d\",\"revision\":1,"
                              "\"demos\":[]}\nnot json\n{\"event\":\"publish\"}\n");
  try {
    ingest::Journal j(path);
    FAIL() << "corrupt journal accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.file(), path.string());
  }
  tmp.write("journal.jsonl", "{\"event\":\"publish\",\"dataset\":\"d\"}\n");
  try {
    ingest::Journal j(path);
    FAIL() << "entry without revision accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.field(), "revision");
  }
}

}  // namespace
}  // namespace coteach
