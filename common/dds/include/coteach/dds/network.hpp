#pragma once
// Network settings of a participant. The default is loopback only: opening a participant to a
// site network is always an explicit configuration choice.
#include <cstddef>
#include <string>
#include <vector>

namespace coteach::dds {

enum class NetworkMode {
  kLoopback,  ///< UDP on 127.0.0.1 + shared memory, unicast discovery to 127.0.0.1 only
  kSite,      ///< the interfaces, peers and/or discovery server given below
};

/// DDS Security of a participant (docs/deployment.md, "Security").
enum class SecurityMode {
  kUnset,  ///< not configured: fine on loopback, refused in site mode
  kOn,     ///< PKI-DH authentication, signed governance and permissions, AES-GCM
  kOff,    ///< explicitly off (`security: off`): logged and reported in the status
};

/// Where a participant's security files are: the layout `coteach security init` and `issue`
/// write (docs/deployment.md).
struct SecurityConfig {
  SecurityMode mode = SecurityMode::kUnset;
  std::string dir;       ///< the site's security directory (CAs, governance)
  std::string identity;  ///< subdirectory of dir with cert.pem, key.pem, permissions.p7s
};

/// The files of one identity, as `file://` URIs take them (absolute paths).
struct SecurityFiles {
  std::string identity_ca;           ///< dir/identity_ca.pem
  std::string permissions_ca;        ///< dir/permissions_ca.pem
  std::string governance;            ///< dir/governance.p7s
  std::string identity_certificate;  ///< dir/identity/cert.pem
  std::string private_key;           ///< dir/identity/key.pem
  std::string permissions;           ///< dir/identity/permissions.p7s
};
SecurityFiles security_files(const SecurityConfig& config);
/// The first file of `files` that is not a readable regular file, with why; "" when all are.
std::string missing_security_file(const SecurityFiles& files);

/// Most discovery servers a participant registers with (Fast DDS 2.9 server ids 0..255).
inline constexpr std::size_t kMaxDiscoveryServers = 16;

struct NetworkConfig {
  int domain = 0;                          ///< DDS domain id, 0..232
  NetworkMode mode = NetworkMode::kLoopback;
  /// Site mode: IPv4 addresses of the interfaces to use (empty = every interface).
  std::vector<std::string> interfaces;
  /// Site mode: unicast discovery peers, IPv4 addresses (empty = the RTPS default multicast).
  std::vector<std::string> initial_peers;
  /// Site mode: "IP:PORT" of each Fast DDS discovery server, for redundancy (empty = none). The
  /// k-th entry is the server started with id k (`fast-discovery-server -i k`): its GUID prefix
  /// is the standard one of id k. A participant registers with all of them and stays
  /// discoverable while any one runs.
  std::vector<std::string> discovery_servers;
  /// Also use the shared-memory transport between processes of one host. Off by default: a
  /// process killed with kill -9 leaves its shared-memory port behind, and the others keep
  /// writing into it when a restarted process takes the same participant id, so the restarted
  /// one is not heard (docs/deployment.md, "Shared memory").
  bool shm = false;
  /// Required in site mode (on, or explicitly off); optional on loopback.
  SecurityConfig security;
};

/// Throws std::invalid_argument naming the field when the settings are inconsistent (a bad
/// address, site settings in loopback mode, domain out of range, more than kMaxDiscoveryServers,
/// site mode without a security setting, security on without a directory or identity).
void validate_network_config(const NetworkConfig& config);

const char* to_string(NetworkMode mode);
/// "on", "off" or "unset".
const char* to_string(SecurityMode mode);
/// "loopback" or "site"; throws std::invalid_argument otherwise.
NetworkMode network_mode_from_string(const std::string& text);

}  // namespace coteach::dds
