// coteach-policy-server: serves instructions for live robots from hot-swappable policies.
#include "coteach/app/application.hpp"
#include "policy_server_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-policy-server",
       "Answers every live robot state sample with an instruction from the active policy"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<policy_server::PolicyServerNode>(
            policy_server::load_policy_server_config(options));
      });
}
