#include "coteach/dds/participant.hpp"

#include "coteach/dds/endpoints.hpp"

#include <arpa/inet.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <stdexcept>

namespace coteach::dds {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

rtps::Locator_t udp_locator(const std::string& ip, std::uint32_t port) {
  rtps::Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  rtps::IPLocator::setIPv4(loc, ip);
  loc.port = port;  // 0 = the well-known ports of the domain
  return loc;
}

// The built-in plugins of DDS Security 1.1: PKI-DH authentication, Access-Permissions (signed
// governance and permissions), AES-GCM-GMAC cryptography.
void add_security(fdds::DomainParticipantQos& qos, const SecurityConfig& config) {
  const SecurityFiles files = security_files(config);
  const std::string missing = missing_security_file(files);
  if (!missing.empty()) {
    throw std::runtime_error("DDS security file " + missing + " (identity '" + config.identity +
                             "': `coteach security issue " + config.identity + " --dir " +
                             config.dir + "` makes it)");
  }
  auto& p = qos.properties().properties();
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back(auth + "identity_ca", "file://" + files.identity_ca);
  p.emplace_back(auth + "identity_certificate", "file://" + files.identity_certificate);
  p.emplace_back(auth + "private_key", "file://" + files.private_key);
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back(access + "permissions_ca", "file://" + files.permissions_ca);
  p.emplace_back(access + "governance", "file://" + files.governance);
  p.emplace_back(access + "permissions", "file://" + files.permissions);
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace

fdds::DomainParticipantQos participant_qos(const NetworkConfig& config, const std::string& name) {
  validate_network_config(config);
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name(name);
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  // The default of 4 means the fifth participant on a host is never found by unicast discovery.
  udp->maxInitialPeersRange = 32;
  auto& builtin = qos.wire_protocol().builtin;
  // A participant that joins (a restarted service) announces itself 20 times 100 ms apart, and
  // every participant re-announces each second: one announcement missed under load then costs
  // at most 1 s instead of Fast DDS's default 3 s (a restarted policy server reached the
  // operator's page 3.2 s after its start on a loaded machine, 0.16 s on an idle one).
  using eprosima::fastrtps::Duration_t;
  builtin.discovery_config.initial_announcements.count = 20;
  builtin.discovery_config.initial_announcements.period = Duration_t(0, 100000000);
  builtin.discovery_config.leaseDuration_announcementperiod = Duration_t(1, 0);
  if (config.mode == NetworkMode::kLoopback) {
    udp->interfaceWhiteList = {"127.0.0.1"};
    // An explicit initial peer replaces the multicast discovery locator 239.255.0.1.
    builtin.initialPeersList.push_back(udp_locator("127.0.0.1", 0));
  } else {
    udp->interfaceWhiteList = config.interfaces;
    // Datagrams of at most 8 KiB (6 IP fragments) instead of Fast DDS's 64 KiB (45): a link of
    // 1 Mbit/s with a queue shorter than a 64 KiB datagram (tbf, 400 ms) drops its tail every
    // time, so a large sample (a policy model) is retransmitted forever and never arrives; and on
    // a lossy link one lost IP fragment loses the whole datagram. 8 KiB still carries a secured
    // participant's handshake (certificate and permissions, about 4 KB) in one datagram.
    udp->maxMessageSize = 8192;
    for (const auto& peer : config.initial_peers) {
      builtin.initialPeersList.push_back(udp_locator(peer, 0));
    }
    for (std::size_t k = 0; k < config.discovery_servers.size(); ++k) {
      const std::string& address = config.discovery_servers[k];
      const auto colon = address.rfind(':');
      rtps::RemoteServerAttributes server;
      rtps::get_server_client_default_guidPrefix(static_cast<int>(k), server.guidPrefix);
      const auto port = static_cast<std::uint32_t>(std::stoi(address.substr(colon + 1)));
      server.metatrafficUnicastLocatorList.push_back(udp_locator(address.substr(0, colon), port));
      builtin.discovery_config.m_DiscoveryServers.push_back(server);
    }
    if (!config.discovery_servers.empty()) {
      builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
      builtin.discovery_config.discoveryServer_client_syncperiod =
          eprosima::fastrtps::Duration_t(0, 100000000);
    }
  }
  if (config.security.mode == SecurityMode::kOn) add_security(qos, config.security);
  qos.transport().user_transports.push_back(udp);
  if (config.shm) {
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  }
  return qos;
}

Participant::Participant(const NetworkConfig& config, const std::string& name,
                         std::optional<Role> role)
    : config_(config), role_(role) {
  const fdds::DomainParticipantQos qos = participant_qos(config, name);
  participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<fdds::DomainId_t>(config.domain), qos, &listener_, fdds::StatusMask::none());
  if (participant_ == nullptr) {
    std::string why;
    if (config.security.mode == SecurityMode::kOn) {
      why = " with DDS security (identity '" + config.security.identity +
            "'): check that its certificate and permissions were issued by this site's CAs "
            "and are not expired (`coteach security check --dir " + config.security.dir +
            "`)";
    }
    throw std::runtime_error("cannot create DDS participant '" + name + "' on domain " +
                             std::to_string(config.domain) + why);
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    throw std::runtime_error("cannot create DDS publisher/subscriber for '" + name + "'");
  }
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::find_or_create_topic(const std::string& name, fdds::TypeSupport type) {
  if (auto it = topics_.find(name); it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name()) {
      throw std::invalid_argument("topic '" + name + "' already has type " +
                                  it->second->get_type_name());
    }
    return it->second;
  }
  if (participant_->find_type(type.get_type_name()).empty()) {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register DDS type " + type.get_type_name());
    }
  }
  fdds::Topic* topic =
      participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw std::runtime_error("cannot create DDS topic " + name);
  topics_[name] = topic;
  return topic;
}

void Participant::Listener::onParticipantAuthentication(
    fdds::DomainParticipant*, rtps::ParticipantAuthenticationInfo&& info) {
  if (info.status == rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
    ++authorized;
  } else {
    ++unauthorized;
  }
}

void check_role(const Participant& participant, const TopicSpec& spec, bool publish) {
  if (!participant.role()) return;
  const Role role = *participant.role();
  if (publish ? role_publishes(role, spec) : role_subscribes(role, spec)) return;
  throw std::logic_error(std::string("the topic table (topic_table.hpp) does not let ") +
                         role_name(role) + (publish ? " publish " : " subscribe to ") +
                         spec.name);
}

}  // namespace coteach::dds
