#pragma once
// Network settings of a participant. The default is loopback only: opening a participant to a
// site network is always an explicit configuration choice.
#include <string>
#include <vector>

namespace coteach::dds {

enum class NetworkMode {
  kLoopback,  ///< UDP on 127.0.0.1 + shared memory, unicast discovery to 127.0.0.1 only
  kSite,      ///< the interfaces, peers and/or discovery server given below
};

struct NetworkConfig {
  int domain = 0;                          ///< DDS domain id, 0..232
  NetworkMode mode = NetworkMode::kLoopback;
  /// Site mode: IPv4 addresses of the interfaces to use (empty = every interface).
  std::vector<std::string> interfaces;
  /// Site mode: unicast discovery peers, IPv4 addresses (empty = the RTPS default multicast).
  std::vector<std::string> initial_peers;
  /// Site mode: "IP:PORT" of a Fast DDS discovery server (empty = no server).
  std::string discovery_server;
  /// Also use the shared-memory transport between processes of one host. Off by default: a
  /// process killed with kill -9 leaves its shared-memory port behind, and the others keep
  /// writing into it when a restarted process takes the same participant id, so the restarted
  /// one is not heard (docs/deployment.md, "Shared memory").
  bool shm = false;
};

/// Throws std::invalid_argument naming the field when the settings are inconsistent (a bad
/// address, site settings in loopback mode, domain out of range).
void validate_network_config(const NetworkConfig& config);

const char* to_string(NetworkMode mode);
/// "loopback" or "site"; throws std::invalid_argument otherwise.
NetworkMode network_mode_from_string(const std::string& text);

}  // namespace coteach::dds
