#pragma once
// Display backend: listens to instructions, joystick input and service status; logs what
// changes and exposes a JSON snapshot file (written atomically) for a front end, and optionally
// a JSON-lines record of every instruction.
//
// Threading: listener threads only copy into the readers' queues; run() does the rest.
#include <filesystem>
#include <fstream>
#include <memory>

#include "coteach/app/application.hpp"
#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"
#include "display_model.hpp"

namespace coteach::display {

struct DisplayConfig {
  app::CommonConfig common;
  std::filesystem::path snapshot_file;  ///< JSON snapshot; empty = none
  int snapshot_period_ms = 200;         ///< [ms]
  std::filesystem::path record_file;    ///< JSON lines, one per instruction; empty = none
  int status_period_ms = 1000;          ///< [ms]
};

DisplayConfig load_display_config(const app::LaunchOptions& options);

class DisplayNode : public app::Application {
 public:
  explicit DisplayNode(DisplayConfig config);
  ~DisplayNode() override;
  void run() override;

 private:
  void on_stop() override { wakeup_.notify(); }
  void write_snapshot();

  DisplayConfig config_;
  DisplayModel model_;
  std::ofstream record_;
  std::map<std::string, std::uint64_t> counters_;

  dds::Wakeup wakeup_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::InstructionPubSubType>> instruction_in_;
  std::unique_ptr<dds::Reader<msg::JoystickInputPubSubType>> joystick_in_;
  std::unique_ptr<dds::Reader<msg::ServiceStatusPubSubType>> status_in_;
  std::unique_ptr<app::StatusReporter> status_;
};

}  // namespace coteach::display
