#include "coteach/dds/network.hpp"

#include <arpa/inet.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace coteach::dds {
namespace {

bool is_ipv4(const std::string& text) {
  in_addr addr{};
  return inet_pton(AF_INET, text.c_str(), &addr) == 1;
}

}  // namespace

const char* to_string(SecurityMode mode) {
  switch (mode) {
    case SecurityMode::kOn: return "on";
    case SecurityMode::kOff: return "off";
    case SecurityMode::kUnset: return "unset";
  }
  return "?";
}

SecurityFiles security_files(const SecurityConfig& config) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::absolute(config.dir);
  const fs::path id = dir / config.identity;
  return {(dir / "identity_ca.pem").string(),  (dir / "permissions_ca.pem").string(),
          (dir / "governance.p7s").string(),   (id / "cert.pem").string(),
          (id / "key.pem").string(),           (id / "permissions.p7s").string()};
}

std::string missing_security_file(const SecurityFiles& f) {
  namespace fs = std::filesystem;
  for (const std::string* path : {&f.identity_ca, &f.permissions_ca, &f.governance,
                                  &f.identity_certificate, &f.private_key, &f.permissions}) {
    std::error_code ec;
    if (!fs::is_regular_file(*path, ec)) return "'" + *path + "' does not exist";
    if (!std::ifstream(*path).good()) return "'" + *path + "' cannot be read";
  }
  return "";
}

const char* to_string(NetworkMode mode) {
  return mode == NetworkMode::kLoopback ? "loopback" : "site";
}

NetworkMode network_mode_from_string(const std::string& text) {
  if (text == "loopback") return NetworkMode::kLoopback;
  if (text == "site") return NetworkMode::kSite;
  throw std::invalid_argument("network mode must be 'loopback' or 'site', not '" + text + "'");
}

void validate_network_config(const NetworkConfig& c) {
  // RTPS port mapping: 7400 + 250 * domain + offsets must stay below 65536.
  if (c.domain < 0 || c.domain > 232) {
    throw std::invalid_argument("domain must be in 0..232, not " + std::to_string(c.domain));
  }
  if (c.security.mode == SecurityMode::kOn &&
      (c.security.dir.empty() || c.security.identity.empty())) {
    throw std::invalid_argument("security: a directory and an identity are required");
  }
  if (c.mode == NetworkMode::kSite && c.security.mode == SecurityMode::kUnset) {
    throw std::invalid_argument(
        "site mode requires DDS security: give security: {dir: DIR} (made by `coteach security "
        "init` and `issue`), or `security: off` to run the site unsecured");
  }
  if (c.security.mode == SecurityMode::kOn && !c.discovery_servers.empty()) {
    throw std::invalid_argument(
        "discovery_servers and security together are not possible with Fast DDS 2.9 (Debian "
        "12): a secured participant never authenticates through a discovery server (secure "
        "discovery servers need Fast DDS 2.10). List the site's hosts in initial_peers instead "
        "(docs/deployment.md, \"Security\")");
  }
  if (c.mode == NetworkMode::kLoopback) {
    if (!c.interfaces.empty() || !c.initial_peers.empty() || !c.discovery_servers.empty()) {
      throw std::invalid_argument(
          "interfaces, initial_peers and discovery_servers need mode 'site' (loopback mode never "
          "leaves 127.0.0.1)");
    }
    return;
  }
  for (const auto& a : c.interfaces) {
    if (!is_ipv4(a)) throw std::invalid_argument("interfaces: '" + a + "' is not an IPv4 address");
  }
  for (const auto& a : c.initial_peers) {
    if (!is_ipv4(a)) {
      throw std::invalid_argument("initial_peers: '" + a + "' is not an IPv4 address");
    }
  }
  if (c.discovery_servers.size() > kMaxDiscoveryServers) {
    throw std::invalid_argument("discovery_servers: " + std::to_string(c.discovery_servers.size()) +
                                " servers, at most " + std::to_string(kMaxDiscoveryServers));
  }
  for (const auto& server : c.discovery_servers) {
    const auto colon = server.rfind(':');
    const std::string ip = colon == std::string::npos ? server : server.substr(0, colon);
    bool ok = colon != std::string::npos && is_ipv4(ip);
    if (ok) {
      try {
        std::size_t used = 0;
        const std::string port = server.substr(colon + 1);
        const int p = std::stoi(port, &used);
        ok = used == port.size() && p > 0 && p < 65536;
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok) throw std::invalid_argument("discovery_servers: '" + server + "' is not IPv4:PORT");
  }
}

}  // namespace coteach::dds
