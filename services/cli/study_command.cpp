#include "study_command.hpp"

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "validators.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/study/report.hpp"
#include "coteach/study/study.hpp"
#include "coteach/study/study_yaml.hpp"
#include "subprocess.hpp"

namespace coteach::cli {
namespace fs = std::filesystem;

namespace {

// Runs `gnuplot script` in dir; the script writes its PNG to a temporary name that is renamed
// into place afterwards, so a reader never sees a half-written image.
void run_gnuplot(const fs::path& dir, const std::string& script_name) {
  run_program_checked({"gnuplot", script_name}, dir, "gnuplot-nox");
}

void plot(const fs::path& dir, const std::string& name, bool retention) {
  const std::string script = name + ".gp";
  const std::string tmp_png = "." + name + ".png.tmp";
  io::write_file_atomic(dir / script,
                        study::gnuplot_script("participants.csv", tmp_png, retention));
  run_gnuplot(dir, script);
  const fs::path png = dir / (name + ".png");
  if (!fs::exists(dir / tmp_png) || fs::file_size(dir / tmp_png) == 0) {
    throw std::runtime_error("gnuplot wrote no image for " + png.string());
  }
  fs::rename(dir / tmp_png, png);
}

}  // namespace

StudyCommand::StudyCommand(CLI::App& app) {
  cmd_ = app.add_subcommand("study",
                            "simulated teaching study: novices with no GUI, circles or "
                            "bars (docs/study.md)");
  cmd_->add_option("--participants", participants_, "simulated participants")
      ->capture_default_str()
      ->check(cli::count_in(3, 10000));
  cmd_->add_option("--seed", seed_, "seed of assignment, novices and configurations")
      ->capture_default_str()
      ->check(cli::unsigned_integer());
  cmd_->add_option("--out", out_, "output directory (created if missing)")->required()
      ->check(cli::non_empty());
  cmd_->add_option("--config", config_,
                   "study configuration (default: built-in defaults, "
                   "identical to config/study.yaml)")
      ->check(cli::regular_file());
  cmd_->add_option("--policy", policy_, "use this policy instead of training one in process")
      ->check(cli::regular_file());
  cmd_->add_option("--robot", robot_, "robot description (default: config/robots/excavator.yaml)")
      ->check(cli::regular_file());
  cmd_->add_option("--cycles", cycles_, "training cycles per participant (overrides the config)")
      ->check(cli::count_in(1, 100));
  cmd_->add_option("--retention-cycles", retention_cycles_,
                   "cycles of the unguided retention session, 0 = none (overrides the config)")
      ->check(cli::count_in(0, 100));
}

bool StudyCommand::selected() const { return cmd_->parsed(); }

int StudyCommand::run() {
  const fs::path robot_path =
      robot_.empty() ? config_dir() / "robots" / "excavator.yaml" : fs::path(robot_);
  const RobotModel robot = io::load_robot(robot_path);
  study::StudyConfig config =
      config_.empty() ? study::StudyConfig{} : study::load_study_config(config_);
  config.participants = participants_;
  config.seed = seed_;
  if (cycles_) config.cycles = *cycles_;
  if (retention_cycles_) config.retention_cycles = *retention_cycles_;
  if (!robot.find_pattern(config.pattern)) {
    throw io::InputError(
        config_.empty() ? "defaults" : config_, 0, "study.pattern",
        "robot '" + robot.name + "' has no control pattern '" + config.pattern + "'");
  }

  study::ReportContext context;
  context.robot = robot.name;
  context.config = config_.empty() ? "built-in defaults (= config/study.yaml)" : config_;
  InstructionPolicy policy;
  if (!policy_.empty()) {
    policy = io::load_policy(policy_, &robot);
    context.policy = "loaded from " + policy_;
  } else {
    spdlog::info("training the policy on {} scripted expert demos ({} cycles each, seed {})",
                 config.demos, config.demo_cycles, config.demo_seed);
    policy = study::train_study_policy(robot, config);
    policy.robot_hash = io::robot_hash(robot);
    context.policy = "trained in process from " + std::to_string(config.demos) +
                     " scripted expert demos of " + std::to_string(config.demo_cycles) +
                     " cycles (seed " + std::to_string(config.demo_seed) + ")";
  }
  context.subgoals = policy.subgoal_count();
  context.primitives = policy.primitive_count();

  spdlog::info("simulating {} participants (seed {})", config.participants, config.seed);
  const study::StudyResult result =
      study::run_study(robot, policy, config, [](std::size_t done, std::size_t total) {
        if (done % 10 == 0 || done == total) spdlog::info("participants: {}/{}", done, total);
      });
  const auto analysis = study::analyze(result);

  const fs::path dir(out_);
  for (const char* name : {"participants.csv", "cycles.csv", "report.md", "boxplots.png",
                           "boxplots.gp", "retention_boxplots.png", "retention_boxplots.gp"}) {
    io::refuse_overwriting_input(dir / name, "--out");
  }
  fs::create_directories(dir);
  io::write_file_atomic(dir / "participants.csv", study::participants_csv(result));
  io::write_file_atomic(dir / "cycles.csv", study::cycles_csv(result));
  io::write_file_atomic(dir / "report.md", study::report_markdown(result, analysis, context));
  plot(dir, "boxplots", false);
  if (config.retention_cycles > 0) plot(dir, "retention_boxplots", true);
  spdlog::info("wrote {}/{{participants.csv, cycles.csv, report.md, boxplots.png}}", out_);
  return 0;
}

}  // namespace coteach::cli
