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
      "  interfaces: [10.1.2.3]\n  discovery_server: 10.1.2.1:11811\n  security: off\n",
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
  EXPECT_EQ(common.network.security.mode, dds::SecurityMode::kOff);
}

TEST(AppConfig, SiteModeRequiresSecurityOnOrExplicitlyOff) {
  auto error = [](const std::string& text) {
    ConfigMap c = ConfigMap::from_text(text, "/etc/coteach/s.yaml");
    CommonConfig common;
    try {
      read_common(c, common, "svc");
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string missing = error("network:\n  mode: site\n");
  EXPECT_NE(missing.find("s.yaml:2"), std::string::npos) << missing;
  EXPECT_NE(missing.find("site mode requires DDS security"), std::string::npos) << missing;
  const std::string bad = error("network:\n  mode: site\n  security: maybe\n");
  EXPECT_NE(bad.find("s.yaml:3"), std::string::npos) << bad;
  EXPECT_NE(bad.find("network.security"), std::string::npos) << bad;
  const std::string no_dir =
      error("network:\n  mode: site\n  security:\n    dir: /nonexistent/coteach-security\n");
  EXPECT_NE(no_dir.find("s.yaml:4"), std::string::npos) << no_dir;
  EXPECT_NE(no_dir.find("network.security.dir"), std::string::npos) << no_dir;
  EXPECT_NE(no_dir.find("does not exist"), std::string::npos) << no_dir;
  // A directory without this identity's files names the first missing one.
  const auto dir = std::filesystem::temp_directory_path() / "coteach_empty_security_dir";
  std::filesystem::create_directories(dir);
  const std::string no_files = error("network:\n  mode: site\n  security:\n    dir: " +
                                     dir.string() + "\n    identity: cab1\n");
  EXPECT_NE(no_files.find("identity_ca.pem' does not exist"), std::string::npos) << no_files;
  EXPECT_NE(no_files.find("coteach security issue cab1"), std::string::npos) << no_files;
  std::filesystem::remove_all(dir);
}

TEST(AppConfig, RedundantDiscoveryServersAndNotBothForms) {
  ConfigMap c = ConfigMap::from_text(
      "network:\n  mode: site\n  discovery_servers: [10.1.2.1:11811, 10.1.2.2:11812]\n"
      "  security: off\n",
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
