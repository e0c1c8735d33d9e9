#pragma once
// Display backend: listens to instructions, joystick input and service status; serves the
// operator page (bars / circles / none) over HTTP with Server-Sent Events at the update rate,
// logs what changes, and optionally writes a JSON snapshot file (atomically) and a JSON-lines
// record of every instruction. With accept_browser_joystick, joystick input posted by the page
// (Gamepad API or keyboard) is published on rt/coteach/joystick.
//
// Threading: DDS listener threads only copy into the readers' queues; the HTTP server's I/O and
// fan-out threads only read the FrameHub and hand browser joystick samples over through a
// mutex-guarded slot; run() does everything else (model, frames, snapshot, DDS writes).
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>

#include "coteach/app/application.hpp"
#include "coteach/app/service_loop.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"
#include "display_http.hpp"
#include "display_model.hpp"
#include "display_view.hpp"

namespace coteach::display {

struct DisplayConfig {
  app::CommonConfig common;
  std::filesystem::path snapshot_file;  ///< JSON snapshot; empty = none
  int snapshot_period_ms = 200;         ///< [ms]
  std::filesystem::path record_file;    ///< JSON lines, one per instruction; empty = none
  int status_period_ms = 1000;          ///< [ms]
  bool http_enabled = true;             ///< serve the operator page
  HttpConfig http;                      ///< http_bind, http_port, http_streams, limits
  std::string mode = "bars";            ///< default guidance: "bars", "circles" or "none"
  std::filesystem::path robot;          ///< robot description; empty = the built-in excavator
  std::string pattern = "iso";          ///< control pattern the bars follow
  std::string robot_id;                 ///< robot to show; empty = the first one seen
  double match_band = 0.25;             ///< relative magnitude tolerance of a match
  double deadzone = 0.05;               ///< |deflection| at or below = stick at rest
  int stale_periods = 3;                ///< stale after this many update periods of silence
  double update_rate_hz = 25.0;         ///< [Hz] frames pushed to the page
  bool accept_browser_joystick = false; ///< publish the page's joystick input on DDS
  std::string tool_name = "tool";       ///< operator's word for the tool point ("bucket")
  /// [ms] a service silent for longer is shown gone (more than the services' status period)
  int service_timeout_ms = 1500;
  int offline_after_ms = 2000;          ///< [ms] no instruction for this long: guidance offline
  std::string policy_service = "policy_server";  ///< status name of the policy server
  /// [CSS px] font size of what the operator must read (29 px: 20 arcmin character height at
  /// 70 cm on a 10-inch 1024 x 768 tablet; docs/display.md)
  double text_px = 29.0;
  /// Deflection words: slow below the first, medium below the second, else fast; [] = per cent
  std::vector<double> magnitude_steps = {0.4, 0.7};
  double low_confidence = 0.5;  ///< advice below this confidence is shown as unsure
  double escalate_after_s = 8.0;  ///< [s] advice unheeded this long is escalated
  bool audio_cue = false;       ///< the page beeps on a new instruction (?audio=1|0 overrides)
};

DisplayConfig load_display_config(const app::LaunchOptions& options);
/// What the configuration sets of the view rules, and the page's /api/layout document.
ViewOptions view_options(const DisplayConfig& config);
nlohmann::ordered_json page_layout_json(const Layout& layout, const DisplayConfig& config);

class DisplayNode : public app::Application {
 public:
  explicit DisplayNode(DisplayConfig config);
  ~DisplayNode() override;
  void run() override;

  /// TCP port of the page (0 when http is off).
  int http_port() const { return http_ ? http_->port() : 0; }

 private:
  void on_stop() override { loop_->wake(); }
  void step(dds::Clock::time_point now, dds::Clock::duration frame_period);
  void write_snapshot();
  void take_samples();
  void publish_frame(dds::Clock::time_point now);
  void publish_browser_joystick();
  std::string accept_browser_joystick(const std::string& body);  // HTTP thread

  DisplayConfig config_;
  Layout layout_;
  ViewOptions view_options_;
  DisplayModel model_;
  std::ofstream record_;
  std::string selected_;  ///< robot shown (run() thread)
  std::map<std::string, dds::Clock::time_point> instruction_rx_, joystick_rx_;  // per robot
  std::map<std::string, dds::Clock::time_point> status_rx_;  // per service
  Unheeded unheeded_;  // of the robot shown
  struct TopicStats {
    std::uint64_t samples = 0;
    std::optional<dds::Clock::time_point> last;
  };
  std::map<std::string, TopicStats> topics_;  // by topic name

  std::mutex browser_mutex_;  // guards the two below (HTTP threads and run())
  std::optional<msg::JoystickInput> browser_joystick_;
  std::string browser_robot_;  ///< copy of selected_ for the HTTP threads

  dds::Clock::time_point next_frame_{}, next_snapshot_{};  // run() thread

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::InstructionPubSubType>> instruction_in_;
  std::unique_ptr<dds::Reader<msg::JoystickInputPubSubType>> joystick_in_;
  std::unique_ptr<dds::Reader<msg::ServiceStatusPubSubType>> status_in_;
  std::unique_ptr<dds::Writer<msg::JoystickInputPubSubType>> joystick_out_;  // browser input
  std::unique_ptr<app::ServiceLoop> loop_;  // the wake-up, heartbeat, counters
  FrameHub hub_;
  std::unique_ptr<DisplayHttpServer> http_;
};

}  // namespace coteach::display
