// coteach-ingest: recorded demonstrations over DDS -> dataset files.
#include "coteach/app/application.hpp"
#include "ingest_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-ingest", "Stores recorded demonstrations as a dataset (CSV files + manifest)"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<ingest::IngestNode>(ingest::load_ingest_config(options));
      });
}
