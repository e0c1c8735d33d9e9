#pragma once
// The one participant factory of the project. Every participant (services, tests, benches) is
// created here, so the transport and discovery settings cannot differ between processes.
#include <atomic>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include "coteach/dds/network.hpp"
#include "coteach/dds/topic_table.hpp"

namespace coteach::dds {

/// Participant QoS for the given network settings: built from PARTICIPANT_QOS_DEFAULT (never the
/// factory default, which XML profiles can alter), builtin transports off, our own UDPv4 (and
/// shared-memory) transports. Loopback: UDP whitelisted to 127.0.0.1, unicast initial peer
/// 127.0.0.1, no multicast. Throws std::invalid_argument for invalid settings.
eprosima::fastdds::dds::DomainParticipantQos participant_qos(const NetworkConfig& config,
                                                             const std::string& name);

/// Owns one DomainParticipant with one publisher and one subscriber. Writers and readers created
/// on it must be destroyed before it (declare them after the Participant member). Not copyable.
/// Thread-safe: topic() may be called from several threads.
class Participant {
 public:
  /// Throws std::runtime_error when Fast DDS refuses to create the participant. A participant
  /// with a role may only create the endpoints the topic table gives that role (a writer or
  /// reader outside it throws std::logic_error: on a secured site its permissions would refuse
  /// it). Tests and benches that play several roles leave it unset.
  Participant(const NetworkConfig& config, const std::string& name,
              std::optional<Role> role = std::nullopt);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// Registers PubSubType (once per participant) and returns the topic with that name, creating
  /// it on first use.
  template <class PubSubType>
  eprosima::fastdds::dds::Topic* topic(const std::string& name) {
    std::lock_guard lock(mutex_);
    eprosima::fastdds::dds::TypeSupport type(new PubSubType());
    return find_or_create_topic(name, type);
  }

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  const NetworkConfig& config() const { return config_; }
  const std::optional<Role>& role() const { return role_; }
  /// With DDS security: remote participants that failed authentication (no or a foreign
  /// certificate, a bad handshake), and those that passed, as the middleware reports them.
  std::uint64_t unauthorized_participants() const { return listener_.unauthorized.load(); }
  std::uint64_t authorized_participants() const { return listener_.authorized.load(); }

 private:
  eprosima::fastdds::dds::Topic* find_or_create_topic(const std::string& name,
                                                      eprosima::fastdds::dds::TypeSupport type);

  // Authentication events only (mask none): a listener with the default mask would swallow the
  // readers' callbacks.
  struct Listener : eprosima::fastdds::dds::DomainParticipantListener {
    void onParticipantAuthentication(
        eprosima::fastdds::dds::DomainParticipant* participant,
        eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override;
    std::atomic<std::uint64_t> unauthorized{0};
    std::atomic<std::uint64_t> authorized{0};
  };

  NetworkConfig config_;
  std::optional<Role> role_;
  Listener listener_;  // outlives participant_ (deleted in the destructor's body)
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;  // guards topics_ and type registration
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace coteach::dds
