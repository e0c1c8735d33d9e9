// The demo streams' reassembly (coteach/wire/demo_stream.hpp): what ingest and the segmenter
// rebuild from BEGIN, SAMPLE ... END events, and when a demo counts as incomplete. Pure
// conversions on the message types, no DDS traffic.
#include <gtest/gtest.h>

#include "coteach/sim/excavator_sim.hpp"
#include "coteach/wire/demo_stream.hpp"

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
  wire::DemoAssembler a(robot);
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
  wire::DemoAssembler a(robot);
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
  EXPECT_EQ(wire::safe_file_stem("../a b"), "_._a_b");  // no separator, not hidden
}

}  // namespace
}  // namespace coteach
