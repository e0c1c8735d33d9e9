// coteach-segmenter: segmentation model and segments of a dataset over DDS.
#include "coteach/app/application.hpp"
#include "segmenter_node.hpp"

int main(int argc, char** argv) {
  using namespace coteach;
  return app::run_main(
      argc, argv,
      {"coteach-segmenter", "Publishes the segmentation model and segments of a dataset"},
      [](const app::LaunchOptions& options) -> std::unique_ptr<app::Application> {
        return std::make_unique<segmenter::SegmenterNode>(
            segmenter::load_segmenter_config(options));
      });
}
