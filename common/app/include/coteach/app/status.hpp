#pragma once
// The heartbeat every service publishes on rt/coteach/status (one instance per service name,
// durable, so a display that starts late sees every service's last state).
#include <chrono>
#include <cstdint>
#include <map>
#include <string>

#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/StatusPubSubTypes.h"

namespace coteach::app {

class StatusReporter {
 public:
  StatusReporter(dds::Participant& participant, std::string service_name);

  /// Counters and the last error are the service's; the host, pid, security mode and, with
  /// security on, the participant's authentication counters (`authenticated_participants`,
  /// `refused_participants`) are filled in here.
  void publish(msg::ServiceState state, std::uint64_t policy_version,
               const std::map<std::string, std::uint64_t>& counters,
               const std::string& last_error);
  /// Waits (bounded) until the last status reached every matched reader, before shutdown.
  void flush(std::chrono::milliseconds timeout) { writer_.wait_for_acknowledgments(timeout); }

 private:
  const dds::Participant& participant_;
  std::string name_;
  std::string host_;
  dds::Writer<msg::ServiceStatusPubSubType> writer_;
};

/// [s] since the Unix epoch.
double wall_time();

}  // namespace coteach::app
