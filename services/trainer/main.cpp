// coteach-trainer: trains, stores and publishes instruction policies.
#include "coteach/app/application.hpp"
#include "trainer_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-trainer",
       "Trains policies from a dataset manifest, keeps every version, publishes the newest"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<trainer::TrainerNode>(trainer::load_trainer_config(options));
      });
}
