// The example service configurations in config/services parse with the services' own loaders.
#include <gtest/gtest.h>

#include <filesystem>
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
  const auto site = policy_server::load_policy_server_config(with("site-example.yaml"));
  EXPECT_EQ(site.common.network.mode, dds::NetworkMode::kSite);
  EXPECT_EQ(site.common.network.discovery_servers,
            (std::vector<std::string>{"10.20.0.2:11811", "10.20.0.3:11812"}));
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
  std::size_t copied = 0;
  for (const auto& e : fs::directory_iterator(src)) {
    if (e.path().extension() != ".yaml") continue;
    std::ifstream in(e.path());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t at; (at = text.find("/var/lib/coteach")) != std::string::npos;) {
      text.replace(at, 16, (dir / "state").string());
    }
    std::ofstream(dir / e.path().filename()) << text;
    ++copied;
  }
  EXPECT_EQ(copied, 6u);
  auto at = [&](const std::string& file) {
    app::LaunchOptions o;
    o.config = dir / file;
    return o;
  };
  const std::vector<std::string> servers{"10.20.0.2:11811", "10.20.0.2:11812"};
  auto expect_site = [&](const dds::NetworkConfig& n, const std::string& address) {
    EXPECT_EQ(n.mode, dds::NetworkMode::kSite);
    EXPECT_EQ(n.interfaces, std::vector<std::string>{address});
    EXPECT_EQ(n.discovery_servers, servers);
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
