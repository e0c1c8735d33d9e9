// The display's configuration file (docs/config.md, "coteach-display"): read and cross-checked.
#include <spdlog/spdlog.h>

#include "coteach/io/robot_yaml.hpp"
#include "display_node.hpp"

namespace coteach::display {

DisplayConfig load_display_config(const app::LaunchOptions& options) {
  DisplayConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "display");
  m.optional_path("snapshot_file", c.snapshot_file);
  m.optional("snapshot_period_ms", c.snapshot_period_ms);
  if (c.snapshot_period_ms < 10) m.fail("snapshot_period_ms", "must be >= 10");
  m.optional_path("record_file", c.record_file);
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.optional("http_enabled", c.http_enabled);
  m.optional("http_bind", c.http.bind);
  if (c.http.bind.empty()) m.fail("http_bind", "must not be empty (127.0.0.1 = this machine only)");
  m.optional("http_port", c.http.port);
  if (c.http.port < 0 || c.http.port > 65535) m.fail("http_port", "must be in [0, 65535]");
  if (m.has("http_threads")) {  // one I/O thread now serves every connection; the key stays
    int unused = 0;              // readable so older configuration files still load
    m.optional("http_threads", unused);
    spdlog::warn("{}: http_threads is no longer used (docs/config.md)", m.source());
  }
  m.optional("http_streams", c.http.streams);
  if (c.http.streams < 1 || c.http.streams > 64) m.fail("http_streams", "must be in [1, 64]");
  m.optional("http_streams_per_client", c.http.streams_per_client);
  if (c.http.streams_per_client < 1) m.fail("http_streams_per_client", "must be >= 1");
  m.optional("http_connections", c.http.connections);
  if (c.http.connections < 8 || c.http.connections > 4096) {
    m.fail("http_connections", "must be in [8, 4096]");
  }
  m.optional("http_connections_per_client", c.http.connections_per_client);
  if (c.http.connections_per_client < 4) m.fail("http_connections_per_client", "must be >= 4");
  m.optional("http_header_timeout_ms", c.http.header_timeout_ms);
  if (c.http.header_timeout_ms < 100 || c.http.header_timeout_ms > 60000) {
    m.fail("http_header_timeout_ms", "must be in [100, 60000]");
  }
  m.optional("mode", c.mode);
  if (c.mode != "bars" && c.mode != "circles" && c.mode != "none") {
    m.fail("mode", "must be 'bars', 'circles' or 'none'");
  }
  m.required_path("robot", c.robot, "robot description file");
  m.optional("pattern", c.pattern);
  m.optional("robot_id", c.robot_id);
  m.optional("match_band", c.match_band);
  if (!(c.match_band > 0.0 && c.match_band <= 1.0)) m.fail("match_band", "must be in (0, 1]");
  m.optional("deadzone", c.deadzone);
  if (!(c.deadzone >= 0.0 && c.deadzone < 0.5)) m.fail("deadzone", "must be in [0, 0.5)");
  m.optional("stale_periods", c.stale_periods);
  if (c.stale_periods < 1) m.fail("stale_periods", "must be >= 1");
  m.optional("update_rate_hz", c.update_rate_hz);
  if (!(c.update_rate_hz >= 1.0 && c.update_rate_hz <= 100.0)) {
    m.fail("update_rate_hz", "must be in [1, 100]");
  }
  m.optional("accept_browser_joystick", c.accept_browser_joystick);
  m.optional("tool_name", c.tool_name);
  if (c.tool_name.empty()) m.fail("tool_name", "must not be empty (the default is 'tool')");
  m.optional("service_timeout_ms", c.service_timeout_ms);
  if (c.service_timeout_ms < 100) m.fail("service_timeout_ms", "must be >= 100");
  m.optional("offline_after_ms", c.offline_after_ms);
  if (c.offline_after_ms < 100) m.fail("offline_after_ms", "must be >= 100");
  m.optional("policy_service", c.policy_service);
  if (c.policy_service.empty()) m.fail("policy_service", "must not be empty");
  m.optional("text_px", c.text_px);
  if (!(c.text_px >= 12.0 && c.text_px <= 96.0)) m.fail("text_px", "must be in [12, 96]");
  m.optional("magnitude_steps", c.magnitude_steps);
  const auto& st = c.magnitude_steps;
  if (!st.empty() && !(st.size() == 2 && st[0] > 0.0 && st[0] < st[1] && st[1] <= 1.0)) {
    m.fail("magnitude_steps", "must be [] (per cent) or two steps 0 < a < b <= 1");
  }
  m.optional("low_confidence", c.low_confidence);
  if (!(c.low_confidence >= 0.0 && c.low_confidence <= 1.0)) {
    m.fail("low_confidence", "must be in [0, 1]");
  }
  m.optional("escalate_after_s", c.escalate_after_s);
  if (!(c.escalate_after_s >= 1.0)) m.fail("escalate_after_s", "must be >= 1");
  m.optional("audio_cue", c.audio_cue);
  m.check_file("robot", c.robot, "robot description");
  const RobotModel robot = io::load_robot(c.robot);
  if (robot.find_pattern(c.pattern) == nullptr) {
    m.fail("pattern", "robot '" + robot.name + "' has no control pattern '" + c.pattern + "'");
  }
  m.finish();
  return c;
}

ViewOptions view_options(const DisplayConfig& c) {
  ViewOptions o;
  o.match_band = c.match_band;
  o.deadzone = c.deadzone;
  o.stale_after = c.stale_periods / c.update_rate_hz;
  o.tool_name = c.tool_name;
  o.service_timeout = c.service_timeout_ms / 1000.0;
  o.offline_after = c.offline_after_ms / 1000.0;
  o.policy_service = c.policy_service;
  o.magnitude_steps = c.magnitude_steps;
  o.low_confidence = c.low_confidence;
  o.escalate_after = c.escalate_after_s;
  return o;
}

nlohmann::ordered_json page_layout_json(const Layout& layout, const DisplayConfig& c) {
  nlohmann::ordered_json j = layout_json(layout);
  j["mode"] = c.mode;
  j["update_rate_hz"] = c.update_rate_hz;
  j["stale_after"] = view_options(c).stale_after;
  j["match_band"] = c.match_band;
  j["deadzone"] = c.deadzone;
  j["accept_browser_joystick"] = c.accept_browser_joystick;
  j["text_px"] = c.text_px;
  j["tool_name"] = c.tool_name;
  j["offline_advice"] = offline_advice();
  j["audio_cue"] = c.audio_cue;
  return j;
}

}  // namespace coteach::display
