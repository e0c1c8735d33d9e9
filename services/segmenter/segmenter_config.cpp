// The segmenter's configuration file (docs/config.md, "coteach-segmenter"): read and checked.
#include "coteach/io/params_yaml.hpp"
#include "segmenter_node.hpp"

namespace coteach::segmenter {

SegmenterConfig load_segmenter_config(const app::LaunchOptions& options) {
  SegmenterConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "segmenter");
  m.optional("datasets", c.datasets);
  m.optional_path("params", c.params);
  m.optional("request_period_ms", c.request_period_ms);
  if (c.request_period_ms < 50) m.fail("request_period_ms", "must be >= 50");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.check_file("params", c.params, "training parameters");
  if (!c.params.empty()) (void)io::load_policy_params(c.params);  // its errors name its lines
  m.finish();
  return c;
}

}  // namespace coteach::segmenter
