// coteach-display: logs and exposes instructions, joystick input and service status.
#include "coteach/app/application.hpp"
#include "display_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-display", "Logs instructions and service status, writes a JSON snapshot"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<display::DisplayNode>(display::load_display_config(options));
      });
}
