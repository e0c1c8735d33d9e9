// Ingest's configuration file (docs/config.md, "coteach-ingest"): read and cross-checked.
#include "coteach/io/robot_yaml.hpp"
#include "ingest_node.hpp"

namespace coteach::ingest {
namespace {

namespace fs = std::filesystem;

std::string default_dataset_name(const fs::path& dir) {
  fs::path p = dir.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace

IngestConfig load_ingest_config(const app::LaunchOptions& options) {
  IngestConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "ingest");
  m.required_path("dataset_dir", c.dataset_dir, "dataset directory");
  m.optional("dataset", c.dataset);
  m.optional_path("robot", c.robot);
  m.optional("record", c.record);
  m.optional("robot_ids", c.robot_ids);
  m.optional_path("journal", c.journal);
  m.optional("watch_period_ms", c.watch_period_ms);
  if (c.watch_period_ms < 0) m.fail("watch_period_ms", "must be >= 0");
  m.optional("publish_rate", c.publish_rate);
  if (!(c.publish_rate >= 0.0)) m.fail("publish_rate", "must be >= 0 (0 = no cap)");
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  if (c.dataset.empty()) c.dataset = default_dataset_name(c.dataset_dir);
  if (c.dataset.empty()) m.fail("dataset", "empty, and dataset_dir has no name to use");
  m.check_directory("dataset_dir", c.dataset_dir, "dataset directory", true);
  m.check_file("robot", c.robot, "robot description");
  if (!c.robot.empty()) (void)io::load_robot(c.robot);  // its errors name its lines
  std::error_code ec;
  if (!c.journal.empty() && fs::exists(c.journal, ec)) {
    m.check_file("journal", c.journal, "journal");
  }
  if (c.journal.empty()) c.journal = c.dataset_dir / "journal.jsonl";
  m.finish();
  return c;
}

}  // namespace coteach::ingest
