#include "coteach/dds/network.hpp"

#include <arpa/inet.h>

#include <stdexcept>

namespace coteach::dds {
namespace {

bool is_ipv4(const std::string& text) {
  in_addr addr{};
  return inet_pton(AF_INET, text.c_str(), &addr) == 1;
}

}  // namespace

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
