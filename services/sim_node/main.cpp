// coteach-sim: a simulated excavator as a live robot on DDS.
#include "coteach/app/application.hpp"
#include "sim_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-sim", "Publishes a simulated robot's task configuration and live state"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<sim_node::SimNode>(sim_node::load_sim_node_config(options));
      });
}
