// Typed configuration: defaults, types, unknown keys, network settings.
#include <gtest/gtest.h>

#include "coteach/app/config.hpp"

namespace coteach::app {
namespace {

TEST(AppConfig, EmptyMeansLoopbackDefaults) {
  ConfigMap c = ConfigMap::from_text("", "x.yaml");
  CommonConfig common;
  read_common(c, common, "svc");
  c.finish();
  EXPECT_EQ(common.name, "svc");
  EXPECT_EQ(common.network.mode, dds::NetworkMode::kLoopback);
  EXPECT_EQ(common.network.domain, 0);
  EXPECT_FALSE(common.network.shm);  // UDP on 127.0.0.1 only: survives kill -9 of a peer
}

TEST(AppConfig, ReadsTypedValuesAndNetwork) {
  ConfigMap c = ConfigMap::from_text(
      "name: ps1\nrate: 12.5\nnetwork:\n  domain: 7\n  mode: site\n"
      "  interfaces: [10.1.2.3]\n  discovery_server: 10.1.2.1:11811\n",
      "/etc/coteach/x.yaml");
  CommonConfig common;
  read_common(c, common, "svc");
  double rate = 0;
  c.required("rate", rate);
  c.finish();
  EXPECT_EQ(common.name, "ps1");
  EXPECT_DOUBLE_EQ(rate, 12.5);
  EXPECT_EQ(common.network.domain, 7);
  EXPECT_EQ(common.network.mode, dds::NetworkMode::kSite);
  EXPECT_EQ(common.network.interfaces, std::vector<std::string>{"10.1.2.3"});
  EXPECT_EQ(common.network.discovery_servers, std::vector<std::string>{"10.1.2.1:11811"});
}

TEST(AppConfig, RedundantDiscoveryServersAndNotBothForms) {
  ConfigMap c = ConfigMap::from_text(
      "network:\n  mode: site\n  discovery_servers: [10.1.2.1:11811, 10.1.2.2:11812]\n",
      "/etc/coteach/x.yaml");
  CommonConfig common;
  read_common(c, common, "svc");
  EXPECT_EQ(common.network.discovery_servers,
            (std::vector<std::string>{"10.1.2.1:11811", "10.1.2.2:11812"}));
  ConfigMap both = ConfigMap::from_text(
      "network:\n  mode: site\n  discovery_server: 10.1.2.1:11811\n"
      "  discovery_servers: [10.1.2.2:11812]\n",
      "/etc/coteach/y.yaml");
  try {
    read_common(both, common, "svc");
    FAIL() << "both forms accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("y.yaml:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("discovery_server"), std::string::npos) << e.what();
  }
}

TEST(AppConfig, UnknownKeyNamesFileLineAndField) {
  ConfigMap c = ConfigMap::from_text("name: a\nnetwork:\n  domian: 3\n", "svc.yaml");
  CommonConfig common;
  read_common(c, common, "svc");
  try {
    c.finish();
    FAIL() << "unknown key accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.file(), "svc.yaml");
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.field(), "network.domian");
  }
}

TEST(AppConfig, WrongTypeIsRejected) {
  ConfigMap c = ConfigMap::from_text("rate: fast\n", "svc.yaml");
  double rate = 0;
  try {
    c.optional("rate", rate);
    FAIL() << "string accepted as number";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.field(), "rate");
  }
}

TEST(AppConfig, SiteSettingsInLoopbackModeAreRejected) {
  ConfigMap c = ConfigMap::from_text("network:\n  initial_peers: [10.0.0.2]\n", "svc.yaml");
  CommonConfig common;
  EXPECT_THROW(read_common(c, common, "svc"), io::InputError);
}

TEST(AppConfig, RelativePathsResolveAgainstTheFile) {
  ConfigMap c = ConfigMap::from_text("robot: robots/excavator.yaml\n", "/etc/coteach/svc.yaml");
  std::filesystem::path p;
  c.optional_path("robot", p);
  EXPECT_EQ(p, std::filesystem::path("/etc/coteach/robots/excavator.yaml"));
}

}  // namespace
}  // namespace coteach::app
