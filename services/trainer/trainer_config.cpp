// The trainer's configuration file (docs/config.md, "coteach-trainer"): read and cross-checked.
#include "coteach/io/params_yaml.hpp"
#include "trainer_node.hpp"

namespace coteach::trainer {

TrainerConfig load_trainer_config(const app::LaunchOptions& options) {
  TrainerConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "trainer");
  m.optional("datasets", c.datasets);
  m.optional_path("params", c.params);
  m.required_path("model_store", c.model_store, "policy store directory");
  m.optional("retrain", c.retrain);
  m.optional("republish_newest", c.republish_newest);
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  read_publish_gate(m.child("publish_gate"), c.publish_gate);
  m.check_file("params", c.params, "training parameters");
  m.check_directory("model_store", c.model_store, "policy store", true);
  if (!c.params.empty()) (void)io::load_policy_params(c.params);  // its errors name its lines
  m.finish();
  return c;
}

}  // namespace coteach::trainer
