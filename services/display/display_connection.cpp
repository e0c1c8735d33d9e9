// The page's one connection state (display_view.hpp, docs/display.md "Connection state").
#include "display_view.hpp"

namespace coteach::display {
namespace {

std::string seconds_text(double s) { return fixed(s, 1) + " s"; }

constexpr const char* kOfflineAdvice =
    "Guidance offline: continue on your own, the machine is yours.";
constexpr const char* kPausedAdvice =
    "Guidance paused: keep working as you would without it; it comes back by itself.";
constexpr const char* kJoystickAdvice =
    "Your joystick readings are not arriving: the advice cannot check your moves.";
constexpr const char* kNoPolicyAdvice =
    "No guidance is loaded for this task yet: operate as usual.";

ConnectionView make(Connection state, const char* label, const char* advice, std::string why) {
  return ConnectionView{state, label, advice, std::move(why)};
}

std::string joystick_why(const Frame& f) {
  return f.joystick_age ? "no joystick input for " + seconds_text(*f.joystick_age)
                        : "no joystick input received";
}

}  // namespace

const char* offline_advice() { return kOfflineAdvice; }

const char* to_string(Connection c) {
  switch (c) {
    case Connection::kLive: return "live";
    case Connection::kStale: return "stale";
    case Connection::kOffline: return "offline";
    case Connection::kNoPolicy: return "no_policy";
  }
  return "offline";
}

bool service_gone(const ServiceSeen& s, const Frame& f, const ViewOptions& o) {
  if (s.state == "stopping") return true;
  if (s.age <= o.service_timeout) return false;
  return s.name != o.policy_service || f.instruction_stale;
}

ConnectionView connection_view(const Frame& f, const std::vector<ServiceSeen>& services,
                               const ViewOptions& o) {
  for (const ServiceSeen& s : services) {
    if (s.name != o.policy_service || !service_gone(s, f, o)) continue;
    return make(Connection::kOffline, "GUIDANCE OFFLINE", kOfflineAdvice,
                s.state == "stopping" ? "the policy server has stopped"
                                      : "no word from the policy server for " +
                                            seconds_text(s.age));
  }
  if (!f.instruction_age) {
    return make(Connection::kOffline, "GUIDANCE OFFLINE", kOfflineAdvice,
                f.robot_id.empty() ? "no robot seen yet" : "no instruction received yet");
  }
  if (!(*f.instruction_age <= o.offline_after)) {
    return make(Connection::kOffline, "GUIDANCE OFFLINE", kOfflineAdvice,
                "no instruction for " + seconds_text(*f.instruction_age));
  }
  if (f.instruction_stale) {
    return make(Connection::kStale, "GUIDANCE PAUSED", kPausedAdvice,
                "no instruction for " + seconds_text(*f.instruction_age) +
                    (f.joystick_stale ? ", " + joystick_why(f) : ""));
  }
  if (f.status == "no-policy" || f.status == "no-task") {
    return make(Connection::kNoPolicy, "NO GUIDANCE LOADED", kNoPolicyAdvice, f.status_text);
  }
  if (f.status != "ok") {
    return make(Connection::kStale, "GUIDANCE PAUSED", kPausedAdvice, f.status_text);
  }
  if (f.joystick_stale) {
    return make(Connection::kStale, "JOYSTICK NOT READ", kJoystickAdvice, joystick_why(f));
  }
  return make(Connection::kLive, "GUIDANCE LIVE", "", "");
}

nlohmann::ordered_json connection_json(const ConnectionView& c) {
  return {{"state", to_string(c.state)}, {"label", c.label}, {"advice", c.advice},
          {"why", c.why}};
}

}  // namespace coteach::display
