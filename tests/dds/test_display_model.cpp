// The display's model (services/display/display_model.*): what it logs and how much of what
// anyone on the domain publishes it keeps. No DDS traffic.
#include <gtest/gtest.h>

#include "display_model.hpp"

namespace coteach {
namespace {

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

}  // namespace
}  // namespace coteach
