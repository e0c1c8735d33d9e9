// DDS Security on loopback: a site made by `coteach security init` / `issue`, participants
// from the project's factory. What the site's governance and the table-made permissions must
// do: authorised services talk, and neither a participant without credentials, nor one of
// another site, nor an identity without publish rights can put a policy in front of a novice.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <unistd.h>

#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/participant.hpp"
#include "coteach/dds/topics.hpp"
#include "test_dds_util.hpp"

namespace coteach::dds {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path g_root;

void run(const std::string& command) {
  ASSERT_EQ(std::system((command + " > /dev/null").c_str()), 0) << command;
}

class DdsSecurity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    g_root = fs::temp_directory_path() / ("coteach-security-test-" + std::to_string(getpid()));
    fs::remove_all(g_root);
    const std::string cli = COTEACH_CLI_EXE;
    for (const char* site : {"site", "other"}) {
      const fs::path dir = g_root / site;
      run(cli + " security init --out " + dir.string());
      for (const char* id : {"trainer", "policy_server", "display"}) {
        run(cli + " security issue " + id + " --dir " + dir.string());
      }
    }
    make_expired_identity(g_root / "site", "stale");
  }

  // An identity whose certificate, signed by the site's CA, expired in 2020 (`openssl ca`
  // takes explicit dates; `coteach security issue` never makes such a certificate).
  static void make_expired_identity(const fs::path& site, const std::string& name) {
    const fs::path work = g_root / "expired";
    fs::create_directories(work / "db");
    std::ofstream(work / "db/index.txt");
    std::ofstream(work / "db/serial") << "01\n";
    std::ofstream(work / "ca.cnf")
        << "[ca]\ndefault_ca = site\n[site]\ndir = .\ndatabase = db/index.txt\n"
           "serial = db/serial\nnew_certs_dir = db\ndefault_md = sha256\npolicy = any\n"
           "unique_subject = no\n[any]\norganizationName = optional\ncommonName = supplied\n";
    const std::string cli = COTEACH_CLI_EXE;
    run(cli + " security issue " + name + " --role trainer --dir " + site.string());
    const std::string ca = (site / "identity_ca").string();
    run("cd " + work.string() + " && openssl req -new -key " + (site / name / "key.pem").string() +
        " -subj '/O=coteach site/CN=" + name + "' -out t.csr 2>&1 && openssl ca -batch -config "
        "ca.cnf -cert " + ca + ".pem -keyfile " + ca + ".key -in t.csr -out " +
        (site / name / "cert.pem").string() +
        " -startdate 20200101000000Z -enddate 20200102000000Z -notext 2>&1");
  }
  static void TearDownTestSuite() { fs::remove_all(g_root); }
  void SetUp() override { test::clear_dds_environment(); }

  static NetworkConfig secured(int domain, const std::string& identity,
                               const std::string& site = "site") {
    NetworkConfig c;
    c.domain = domain;
    c.security.mode = SecurityMode::kOn;
    c.security.dir = (g_root / site).string();
    c.security.identity = identity;
    return c;
  }
  static NetworkConfig open_config(int domain) {
    NetworkConfig c;
    c.domain = domain;
    return c;
  }
};

msg::PolicyModel model(std::uint64_t version, const std::string& text) {
  msg::PolicyModel m;
  m.robot_name("excavator");
  m.version(version);
  m.producer("trainer");
  m.text(text);
  return m;
}

TEST_F(DdsSecurity, AuthorisedTrainerDeliversThePolicy) {
  Participant server(secured(test::kDomainSecurity, "policy_server"), "policy_server",
                     Role::kPolicyServer);
  Reader<msg::PolicyModelPubSubType> in(server, topics::kPolicyModel, 4);
  Participant trainer(secured(test::kDomainSecurity, "trainer"), "trainer", Role::kTrainer);
  Writer<msg::PolicyModelPubSubType> out(trainer, topics::kPolicyModel);
  ASSERT_TRUE(out.wait_for_matched(1, 10s)) << "authenticated pair never matched";
  ASSERT_EQ(out.write(model(1, "policy text")), ReturnCode_t::RETCODE_OK);
  const auto got = in.take(10s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->version(), 1u);
  EXPECT_EQ(got->text(), "policy text");
  EXPECT_GE(server.authorized_participants(), 1u);
  EXPECT_EQ(server.unauthorized_participants(), 0u);
}

TEST_F(DdsSecurity, ParticipantWithoutCredentialsIsRefusedAndCounted) {
  Participant server(secured(test::kDomainSecurity + 1, "policy_server"), "policy_server",
                     Role::kPolicyServer);
  Reader<msg::PolicyModelPubSubType> in(server, topics::kPolicyModel, 4);
  Participant intruder(open_config(test::kDomainSecurity + 1), "intruder");
  Writer<msg::PolicyModelPubSubType> out(intruder, topics::kPolicyModel);
  // Fast DDS reports a failed handshake within a few discovery rounds.
  for (int i = 0; i < 100 && server.unauthorized_participants() == 0; ++i) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_GE(server.unauthorized_participants(), 1u);
  for (std::uint64_t i = 0; i < 20; ++i) out.write(model(999, "intruder's policy"));
  EXPECT_FALSE(in.take(2s).has_value()) << "an unauthenticated policy was delivered";
  EXPECT_EQ(out.matched(), 0);
}

TEST_F(DdsSecurity, ParticipantOfAnotherSiteIsRefused) {
  Participant server(secured(test::kDomainSecurity + 2, "policy_server"), "policy_server",
                     Role::kPolicyServer);
  Reader<msg::PolicyModelPubSubType> in(server, topics::kPolicyModel, 4);
  // A valid trainer identity, of another site's CA.
  Participant foreign(secured(test::kDomainSecurity + 2, "trainer", "other"), "trainer",
                      Role::kTrainer);
  Writer<msg::PolicyModelPubSubType> out(foreign, topics::kPolicyModel);
  // Its certificate fails validation before a handshake, which Fast DDS 2.9 does not report
  // to the listener: the refusal shows as never matching (an authorised pair matches in
  // well under a second on an idle machine, AuthorisedTrainerDeliversThePolicy; a loaded one
  // has taken over 3 s, so both wait as long as every other matched pair in these tests).
  EXPECT_FALSE(out.wait_for_matched(1, 10s));
  for (std::uint64_t i = 0; i < 20; ++i) out.write(model(999, "foreign policy"));
  EXPECT_FALSE(in.take(2s).has_value()) << "another site's policy was delivered";
  EXPECT_EQ(server.authorized_participants(), 0u);
  // Control: this site's trainer, started now, matches and delivers within the same window.
  Participant ours(secured(test::kDomainSecurity + 2, "trainer"), "trainer", Role::kTrainer);
  Writer<msg::PolicyModelPubSubType> good(ours, topics::kPolicyModel);
  ASSERT_TRUE(good.wait_for_matched(1, 10s));
  ASSERT_EQ(good.write(model(1, "site policy")), ReturnCode_t::RETCODE_OK);
  const auto got = in.take(5s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->text(), "site policy");
}

TEST_F(DdsSecurity, DisplayIdentityMayNotPublishPoliciesOrInstructions) {
  // No role on the participant, so only the signed permissions stand in the way.
  Participant display(secured(test::kDomainSecurity + 3, "display"), "display");
  EXPECT_THROW(Writer<msg::PolicyModelPubSubType>(display, topics::kPolicyModel),
               std::runtime_error);
  EXPECT_THROW(Writer<msg::InstructionPubSubType>(display, topics::kInstruction),
               std::runtime_error);
  EXPECT_NO_THROW(Reader<msg::InstructionPubSubType>(display, topics::kInstruction, 4));
}

TEST_F(DdsSecurity, ExpiredCertificateStopsTheParticipantAndCheckSaysSo) {
  try {
    Participant p(secured(test::kDomainSecurity + 3, "stale"), "stale");
    FAIL() << "a participant with an expired certificate was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("coteach security check"), std::string::npos)
        << e.what();
  }
  const std::string out = (g_root / "check.txt").string();
  const int rc = std::system((std::string(COTEACH_CLI_EXE) + " security check --dir " +
                              (g_root / "site").string() + " > " + out).c_str());
  EXPECT_NE(rc, 0) << "check passed a site with an expired identity";
  std::ifstream in(out);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("stale: EXPIRED: renew with `coteach security issue stale --renew"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("trainer: ok"), std::string::npos) << text;
}

TEST_F(DdsSecurity, MissingIdentityFilesAreNamed) {
  try {
    Participant p(secured(test::kDomainSecurity + 3, "nobody"), "nobody");
    FAIL() << "a participant without its identity files was created";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nobody/cert.pem"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace coteach::dds
