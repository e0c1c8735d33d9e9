// The governance and permissions documents written from the topic table
// (coteach/dds/security_documents.hpp): what a secured site enforces, read as text.
#include <gtest/gtest.h>

#include <string>

#include "coteach/dds/security_documents.hpp"

namespace {

using namespace coteach::dds;

// The text between <tag> and </tag> after `from`, or "" when absent.
std::string element(const std::string& xml, const std::string& tag, std::size_t from = 0) {
  const auto b = xml.find("<" + tag + ">", from);
  if (b == std::string::npos) return "";
  const auto e = xml.find("</" + tag + ">", b);
  return xml.substr(b + tag.size() + 2, e - b - tag.size() - 2);
}

// The topic_rule whose expression is `name`.
std::string rule_of(const std::string& governance, const std::string& name) {
  const auto at = governance.find("<topic_expression>" + name + "</topic_expression>");
  if (at == std::string::npos) return "";
  const auto end = governance.find("</topic_rule>", at);
  return governance.substr(at, end - at);
}

TEST(SecurityDocuments, GovernanceRefusesStrangersAndEncryptsWhatANoviceIsTold) {
  const std::string g = governance_xml();
  EXPECT_EQ(element(g, "allow_unauthenticated_participants"), "false");
  EXPECT_EQ(element(g, "enable_join_access_control"), "true");
  EXPECT_EQ(element(g, "discovery_protection_kind"), "ENCRYPT");
  for (const TopicSpec& t : topic_table()) {
    const std::string rule = rule_of(g, t.name);
    ASSERT_FALSE(rule.empty()) << t.name;
    EXPECT_EQ(element(rule, "enable_read_access_control"), "true") << t.name;
    EXPECT_EQ(element(rule, "enable_write_access_control"), "true") << t.name;
    const std::string kind = t.protection == Protection::kEncrypt ? "ENCRYPT" : "NONE";
    EXPECT_EQ(element(rule, "data_protection_kind"), kind) << t.name;
    EXPECT_EQ(element(rule, "metadata_protection_kind"), kind) << t.name;
  }
  for (const char* encrypted : {"rt/coteach/policy/model", "rt/coteach/policy/command",
                                "rt/coteach/instruction"}) {
    EXPECT_EQ(element(rule_of(g, encrypted), "data_protection_kind"), "ENCRYPT") << encrypted;
  }
  // Any other topic name is access-controlled, so default-DENY permissions refuse it.
  EXPECT_EQ(element(rule_of(g, "*"), "enable_write_access_control"), "true");
}

TEST(SecurityDocuments, PermissionsGrantExactlyTheRolesTopics) {
  const std::string p = permissions_xml("display", subject_name("display", "Site A"),
                                        Role::kDisplay, "2026-01-01T00:00:00",
                                        "2027-01-01T00:00:00");
  EXPECT_EQ(element(p, "subject_name"), "CN=display,O=Site A");
  EXPECT_EQ(element(p, "not_before"), "2026-01-01T00:00:00");
  EXPECT_EQ(element(p, "not_after"), "2027-01-01T00:00:00");
  EXPECT_EQ(element(p, "default"), "DENY");
  const std::string publish = element(p, "publish");
  const std::string subscribe = element(p, "subscribe");
  EXPECT_NE(publish.find("<topic>rt/coteach/joystick</topic>"), std::string::npos);
  EXPECT_NE(publish.find("<topic>rt/coteach/status</topic>"), std::string::npos);
  EXPECT_EQ(publish.find("policy"), std::string::npos) << publish;
  EXPECT_EQ(publish.find("instruction"), std::string::npos) << publish;
  EXPECT_NE(subscribe.find("<topic>rt/coteach/instruction</topic>"), std::string::npos);
  EXPECT_EQ(subscribe.find("policy/model"), std::string::npos) << subscribe;
  // Every topic the table lets the trainer publish, and nothing else.
  const std::string t = permissions_xml("trainer", subject_name("trainer", "Site A"),
                                        Role::kTrainer, "a", "b");
  const std::string t_publish = element(t, "publish");
  int topics = 0;
  for (const TopicSpec& spec : topic_table()) {
    const bool listed = t_publish.find("<topic>" + std::string(spec.name) + "</topic>") !=
                        std::string::npos;
    EXPECT_EQ(listed, role_publishes(Role::kTrainer, spec)) << spec.name;
    topics += listed;
  }
  EXPECT_EQ(topics, 2);  // policy model, status
}

TEST(SecurityDocuments, DiscoveryServerJoinsButGetsNoTopic) {
  const std::string p =
      permissions_xml("ds0", subject_name("ds0", "Site A"), std::nullopt, "a", "b");
  EXPECT_NE(element(p, "allow_rule").find("<domains>"), std::string::npos);
  EXPECT_EQ(p.find("<topic>"), std::string::npos);
  EXPECT_EQ(element(p, "default"), "DENY");
}

TEST(SecurityDocuments, SubjectNamesThatCertificatesWouldEscapeAreRefused) {
  EXPECT_EQ(subject_name("policy_server", "coteach site"), "CN=policy_server,O=coteach site");
  EXPECT_THROW(subject_name("a,b", "x"), std::invalid_argument);
  EXPECT_THROW(subject_name("a", "O=evil"), std::invalid_argument);
  EXPECT_THROW(subject_name("", "x"), std::invalid_argument);
  EXPECT_THROW(subject_name("a", " padded"), std::invalid_argument);
}

}  // namespace
