#include "coteach/app/status.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"

namespace coteach::app {
namespace {

std::string host_name() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

}  // namespace

double wall_time() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

StatusReporter::StatusReporter(dds::Participant& participant, std::string service_name)
    : participant_(participant),
      name_(std::move(service_name)),
      host_(host_name()),
      writer_(participant, dds::topics::kStatus) {
  const auto& net = participant.config();
  switch (net.security.mode) {
    case dds::SecurityMode::kOn:
      spdlog::info("DDS security on: identity '{}' of {}", net.security.identity, net.security.dir);
      break;
    case dds::SecurityMode::kOff:
      spdlog::warn(
          "DDS security is OFF (network.security: off): any host on the {} network can read and "
          "publish every topic, policies and instructions included",
          dds::to_string(net.mode));
      break;
    case dds::SecurityMode::kUnset: break;
  }
}

void StatusReporter::publish(msg::ServiceState state, std::uint64_t policy_version,
                             const std::map<std::string, std::uint64_t>& counters,
                             const std::string& last_error) {
  msg::ServiceStatus st;
  st.name(name_);
  st.host(host_);
  st.pid(static_cast<std::uint32_t>(getpid()));
  st.stamp(wall_time());
  st.state(state);
  st.policy_version(policy_version);
  std::map<std::string, std::uint64_t> all = counters;
  const dds::SecurityMode security = participant_.config().security.mode;
  if (security == dds::SecurityMode::kOn) {
    all["authenticated_participants"] = participant_.authorized_participants();
    all["refused_participants"] = participant_.unauthorized_participants();
  }
  std::vector<msg::Counter> out;
  for (const auto& [name, value] : all) {
    msg::Counter c;
    c.name(name);
    c.value(value);
    out.push_back(std::move(c));
  }
  st.counters(std::move(out));
  st.last_error(last_error);
  st.security(dds::to_string(security));
  writer_.write(st);
}

}  // namespace coteach::app
