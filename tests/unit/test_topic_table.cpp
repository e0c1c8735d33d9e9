// The topic table (coteach/dds/topic_table.hpp): every topic's type, QoS and access rules live
// in one place, the typed constants bind the generated types to it, and docs/topics.md shows it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topic_table.hpp"
#include "coteach/dds/topics.hpp"

namespace {

using namespace coteach::dds;

template <class PubSubType>
std::string registered_type(Topic<PubSubType>) {
  PubSubType type;
  return type.getName();
}

TEST(TopicTable, RowsAreInIdOrderWithUniqueNames) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < topic_table().size(); ++i) {
    const TopicSpec& t = topic_table()[i];
    EXPECT_EQ(static_cast<std::size_t>(t.id), i) << t.name;
    EXPECT_TRUE(names.insert(t.name).second) << t.name << " twice";
    EXPECT_EQ(std::string(t.name).rfind("rt/coteach/", 0), 0u) << t.name;
    EXPECT_FALSE(t.publishers.empty()) << t.name << " has no publisher";
    EXPECT_FALSE(t.subscribers.empty()) << t.name << " has no subscriber";
  }
  EXPECT_EQ(topic_table().size(), 13u);
}

TEST(TopicTable, TypedConstantsRegisterTheTablesType) {
  // fastddsgen -typeros2 registers coteach::msg::X as coteach::msg::dds_::X_.
  auto expect = [](auto topic) {
    EXPECT_EQ(registered_type(topic), "coteach::msg::dds_::" + std::string(topic.spec().type) + "_")
        << topic.name();
  };
  expect(topics::kLiveState);
  expect(topics::kDemoState);
  expect(topics::kDataset);
  expect(topics::kDatasetDemo);
  expect(topics::kDatasetRequest);
  expect(topics::kTaskConfig);
  expect(topics::kSegmentationModel);
  expect(topics::kSegments);
  expect(topics::kPolicyModel);
  expect(topics::kPolicyCommand);
  expect(topics::kInstruction);
  expect(topics::kJoystick);
  expect(topics::kStatus);
}

TEST(TopicTable, BothSidesOfATopicGetCompatibleQos) {
  namespace fdds = eprosima::fastdds::dds;
  for (const TopicSpec& t : topic_table()) {
    const fdds::DataWriterQos w = qos::writer_qos(t, {});
    const fdds::DataReaderQos r = qos::reader_qos(t, {});
    EXPECT_EQ(w.reliability().kind, r.reliability().kind) << t.name;
    EXPECT_EQ(w.durability().kind, r.durability().kind) << t.name;
    EXPECT_EQ(w.history().kind, r.history().kind) << t.name;
    if (t.recipe == Recipe::kLatest) {
      // A late joiner must be able to hold every instance the writer keeps.
      EXPECT_EQ(w.resource_limits().max_instances, r.resource_limits().max_instances) << t.name;
    }
    if (t.recipe == Recipe::kEvent) {
      EXPECT_GE(t.reader_depth, t.writer_depth) << t.name;
    }
  }
}

TEST(TopicTable, ControlTopicsAreEncryptedAndHaveOnePublishingRole) {
  // What a novice is told, and the policy it comes from, must not be writable by anyone else.
  for (TopicId id : {TopicId::kPolicyModel, TopicId::kPolicyCommand, TopicId::kInstruction}) {
    const TopicSpec& t = topic_spec(id);
    EXPECT_EQ(t.protection, Protection::kEncrypt) << t.name;
    EXPECT_EQ(t.publishers.size(), 1u) << t.name;
  }
  EXPECT_TRUE(role_publishes(Role::kTrainer, topic_spec(TopicId::kPolicyModel)));
  EXPECT_FALSE(role_publishes(Role::kDisplay, topic_spec(TopicId::kPolicyModel)));
  EXPECT_FALSE(role_publishes(Role::kDisplay, topic_spec(TopicId::kInstruction)));
  EXPECT_TRUE(role_subscribes(Role::kDisplay, topic_spec(TopicId::kInstruction)));
}

TEST(TopicTable, RoleNamesRoundTripAndUnknownNamesAreRefused) {
  for (Role r : all_roles()) EXPECT_EQ(role_from_name(role_name(r)), r);
  try {
    role_from_name("intruder");
    FAIL() << "accepted an unknown role";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("policy_server"), std::string::npos) << e.what();
  }
}

TEST(TopicTable, DocsShowTheTable) {
  // docs/topics.md carries `coteach topics` output verbatim between its two markers.
  std::ifstream in(std::filesystem::path(COTEACH_SOURCE_DIR) / "docs/topics.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::string begin = "<!-- topic table: begin -->\n";
  const auto b = doc.find(begin);
  const auto e = doc.find("<!-- topic table: end -->");
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(doc.substr(b + begin.size(), e - b - begin.size()), topic_table_markdown())
      << "regenerate with: coteach topics";
}

}  // namespace
