// The example service configurations in config/services parse with the services' own loaders.
#include <gtest/gtest.h>

#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>
#include <vector>

#include "display_node.hpp"
#include "ingest_node.hpp"
#include "policy_server_node.hpp"
#include "segmenter_node.hpp"
#include "sim_node.hpp"
#include "trainer_node.hpp"

namespace coteach {
namespace {

const std::filesystem::path kDir = std::filesystem::path(COTEACH_SOURCE_DIR) / "config/services";

app::LaunchOptions with(const std::string& file) {
  app::LaunchOptions o;
  o.config = kDir / file;
  return o;
}

// A site security directory made by the real command, with an identity per service name.
std::filesystem::path make_security(const std::filesystem::path& dir) {
  const std::string cli = COTEACH_CLI_EXE;
  std::string script = cli + " security init --out " + dir.string() + " > /dev/null 2>&1";
  for (const char* id : {"ingest", "segmenter", "trainer", "policy_server", "display", "sim"}) {
    script += " && " + cli + " security issue " + id + " --dir " + dir.string() + " > /dev/null";
  }
  EXPECT_EQ(std::system(script.c_str()), 0) << script;
  return dir;
}

// A copy of a configuration file with its absolute site paths replaced.
void copy_replacing(const std::filesystem::path& from, const std::filesystem::path& to,
                    const std::vector<std::pair<std::string, std::string>>& replacements) {
  std::ifstream in(from);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [old_text, new_text] : replacements) {
    for (std::size_t at = 0; (at = text.find(old_text, at)) != std::string::npos;
         at += new_text.size()) {
      text.replace(at, old_text.size(), new_text);
    }
  }
  std::ofstream(to) << text;
}

TEST(ServiceConfigs, ExamplesLoad) {
  const auto ps = policy_server::load_policy_server_config(with("policy_server.yaml"));
  EXPECT_EQ(ps.common.network.mode, dds::NetworkMode::kLoopback);
  EXPECT_TRUE(std::filesystem::exists(ps.robot)) << ps.robot;
  const auto sim = sim_node::load_sim_node_config(with("sim.yaml"));
  EXPECT_EQ(sim.common.network.mode, dds::NetworkMode::kLoopback);
  EXPECT_TRUE(std::filesystem::exists(sim.robot)) << sim.robot;
  const auto tr = trainer::load_trainer_config(with("trainer.yaml"));
  EXPECT_EQ(tr.common.network.mode, dds::NetworkMode::kLoopback);
  EXPECT_EQ(display::load_display_config(with("display.yaml")).common.name, "display");
  const auto in = ingest::load_ingest_config(with("ingest.yaml"));
  EXPECT_TRUE(std::filesystem::exists(in.robot)) << in.robot;
  EXPECT_EQ(in.dataset, "data");  // dataset_dir's last component
  EXPECT_EQ(in.journal, in.dataset_dir / "journal.jsonl");
  EXPECT_EQ(segmenter::load_segmenter_config(with("segmenter.yaml")).request_period_ms, 1000);
  EXPECT_TRUE(tr.retrain);
  EXPECT_TRUE(tr.publish_gate.enabled);
  EXPECT_EQ(tr.publish_gate.world, "excavator");
  EXPECT_EQ(tr.publish_gate.placements, 20);
}

TEST(ServiceConfigs, SiteExampleLoadsWithItsSecurity) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("coteach_site_example_" +
                                                     std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "services");
  const fs::path security = make_security(dir / "security");
  fs::copy(fs::path(COTEACH_SOURCE_DIR) / "config/robots", dir / "robots",
           fs::copy_options::recursive);
  copy_replacing(kDir / "site-example.yaml", dir / "services/site-example.yaml",
                 {{"/etc/coteach/security", security.string()},
                  {"/var/lib/coteach", (dir / "state").string()}});
  app::LaunchOptions o;
  o.config = dir / "services/site-example.yaml";
  const auto site = policy_server::load_policy_server_config(o);
  EXPECT_EQ(site.common.network.mode, dds::NetworkMode::kSite);
  EXPECT_EQ(site.common.network.initial_peers,
            (std::vector<std::string>{"10.20.0.2", "10.20.0.11", "10.20.0.15"}));
  EXPECT_EQ(site.common.network.security.mode, dds::SecurityMode::kOn);
  EXPECT_EQ(site.common.network.security.identity, "policy_server");
  // The same file without its security section is refused, naming the file and the field.
  std::ifstream in(kDir / "site-example.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto cut = text.find("  security:\n");
  ASSERT_NE(cut, std::string::npos);
  const auto robot = text.find("robot:");
  std::ofstream(dir / "services/no-security.yaml")
      << text.substr(0, cut) << text.substr(robot);
  o.config = dir / "services/no-security.yaml";
  try {
    (void)policy_server::load_policy_server_config(o);
    FAIL() << "a site configuration without security loaded";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no-security.yaml:"), std::string::npos) << what;
    EXPECT_NE(what.find("network"), std::string::npos) << what;
    EXPECT_NE(what.find("security: off"), std::string::npos) << what;
  }
  fs::remove_all(dir);
}

// deploy/site: the three hosts' configurations load with their services' loaders, each in site
// mode on its host's address with both discovery servers. Copied to a scratch directory (with
// the robot descriptions beside them, as when installed in /etc/coteach) and their state paths
// moved there, so that loading creates nothing under /var/lib.
TEST(ServiceConfigs, SiteHostsLoad) {
  namespace fs = std::filesystem;
  const fs::path src = fs::path(COTEACH_SOURCE_DIR) / "deploy/site";
  const fs::path dir = fs::temp_directory_path() / ("coteach_site_configs_" +
                                                     std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "robots");
  fs::copy(fs::path(COTEACH_SOURCE_DIR) / "config/robots", dir / "robots",
           fs::copy_options::recursive);
  const fs::path security = make_security(dir / "security");
  std::size_t copied = 0;
  for (const auto& e : fs::directory_iterator(src)) {
    if (e.path().extension() != ".yaml") continue;
    copy_replacing(e.path(), dir / e.path().filename(),
                   {{"/var/lib/coteach", (dir / "state").string()},
                    {"/etc/coteach/security", security.string()}});
    ++copied;
  }
  EXPECT_EQ(copied, 6u);
  auto at = [&](const std::string& file) {
    app::LaunchOptions o;
    o.config = dir / file;
    return o;
  };
  const std::vector<std::string> peers{"10.20.0.2", "10.20.0.30", "10.20.0.11"};
  auto expect_site = [&](const dds::NetworkConfig& n, const std::string& address) {
    EXPECT_EQ(n.mode, dds::NetworkMode::kSite);
    EXPECT_EQ(n.interfaces, std::vector<std::string>{address});
    EXPECT_EQ(n.initial_peers, peers);
    EXPECT_TRUE(n.discovery_servers.empty());
    EXPECT_EQ(n.security.mode, dds::SecurityMode::kOn);
  };
  expect_site(ingest::load_ingest_config(at("server-ingest.yaml")).common.network, "10.20.0.2");
  expect_site(segmenter::load_segmenter_config(at("server-segmenter.yaml")).common.network,
              "10.20.0.2");
  expect_site(trainer::load_trainer_config(at("server-trainer.yaml")).common.network,
              "10.20.0.2");
  const auto ps = policy_server::load_policy_server_config(at("cab-policy-server.yaml"));
  expect_site(ps.common.network, "10.20.0.30");
  EXPECT_TRUE(fs::exists(ps.robot)) << ps.robot;
  expect_site(display::load_display_config(at("cab-display.yaml")).common.network,
              "10.20.0.30");
  expect_site(sim_node::load_sim_node_config(at("robot-sim.yaml")).common.network,
              "10.20.0.11");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace coteach
