// The example service configurations in config/services parse with the services' own loaders.
#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace coteach
