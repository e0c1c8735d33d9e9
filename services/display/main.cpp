// coteach-display: the operator page (bars / circles / none) over HTTP, plus logs and a JSON
// snapshot of instructions, joystick input and service status.
#include "coteach/app/application.hpp"
#include "display_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-display", "Serves the operator display page; logs instructions and service status"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<display::DisplayNode>(display::load_display_config(options));
      });
}
