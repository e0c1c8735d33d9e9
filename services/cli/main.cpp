// coteach: the offline pipeline on files (simulate, segment, train, instruct, evaluate, inspect,
// calibrate). The same core code runs inside the services.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "commands.hpp"
#include "validators.hpp"
#include "rehearse_command.hpp"
#include "report_command.hpp"
#include "security_command.hpp"
#include "study_command.hpp"
#include "coteach/dds/topic_table.hpp"
#include "coteach/io/error.hpp"
#include "coteach/version.hpp"

namespace {

void add_param_flags(CLI::App* cmd, coteach::cli::ParamOverrides& p) {
  using coteach::cli::finite_number;
  cmd->add_option("--config", p.config, "training parameters (YAML, see docs/config.md)")
      ->check(coteach::cli::regular_file());
  cmd->add_option("--eta", p.eta, "stationary posterior threshold, 0 < eta < 1")
      ->check(finite_number());
  cmd->add_option("--min-duration", p.min_duration, "shortest segment [s]")
      ->check(finite_number());
  cmd->add_option("--lambda", p.lambda, "DP-means penalty (squared distance)")
      ->check(finite_number());
  cmd->add_option("--pitch-weight", p.pitch_weight, "pitch scale in clustering [m/rad]")
      ->check(finite_number());
  cmd->add_option("--smoothing", p.smoothing, "additive smoothing of transition counts")
      ->check(finite_number());
  cmd->add_option("--class-fit", p.class_fit,
                  "class Gaussians: kmeans, em or auto (the default; docs/algorithms.md)")
      ->check(CLI::IsMember({"kmeans", "em", "auto"}));
}


using namespace coteach::cli;

CLI::App* add_simulate(CLI::App& app, SimulateArgs& sim) {
  namespace cli = coteach::cli;
  auto* c_sim = app.add_subcommand("simulate", "simulate expert truck-loading demonstrations");
  c_sim->add_option("--demos", sim.demos, "number of demonstrations")->capture_default_str()
      ->check(count_in(1, cli::kMaxSimulatedDemos));
  c_sim->add_option("--seed", sim.seed, "random seed")->capture_default_str()
      ->check(cli::unsigned_integer());
  c_sim->add_option("--cycles", sim.cycles, "truck-loading cycles per demo")->capture_default_str()
      ->check(count_in(1, cli::kMaxSimulatedCycles));
  c_sim->add_option("--position-noise", sim.position_noise, "joint position noise [rad]")
      ->capture_default_str()
      ->check(number_in(0, 1, false, false, "rad"));
  c_sim->add_option("--velocity-noise", sim.velocity_noise, "joint velocity noise [rad/s]")
      ->capture_default_str()
      ->check(number_in(0, 10, false, false, "rad/s"));
  c_sim->add_option("--world", sim.world,
                    "simulated world: excavator (scripted expert, any --robot) or backhoe "
                    "(docs/worlds.md)")
      ->capture_default_str()
      ->check(non_empty());
  c_sim->add_option("--robot", sim.robot,
                    "robot description for the excavator world (default: excavator)")
      ->check(regular_file());
  c_sim->add_option("--out", sim.out, "output directory")->required()->check(non_empty());
  return c_sim;
}

// The commands on files: segment, train, instruct, evaluate, inspect (one set of arguments).
struct FileCommands {
  std::filesystem::path manifest, out, policy;
  ParamOverrides params;
  std::string pattern = "iso";
  std::optional<std::filesystem::path> out_opt;
  bool json = false;
  CLI::App *segment = nullptr, *train = nullptr, *instruct = nullptr, *evaluate = nullptr,
           *inspect = nullptr;
};

void add_file_commands(CLI::App& app, FileCommands& f) {
  f.segment = app.add_subcommand("segment", "segment demonstrations into action primitives");
  f.segment->add_option("manifest", f.manifest, "dataset manifest")
      ->required()
      ->check(regular_file());
  f.segment->add_option("--out", f.out, "segments CSV")->required()->check(non_empty());
  add_param_flags(f.segment, f.params);

  f.train = app.add_subcommand("train", "train the instruction policy (DPMIRL)");
  f.train->add_option("manifest", f.manifest, "dataset manifest")
      ->required()
      ->check(regular_file());
  f.train->add_option("--out", f.out, "policy file (YAML)")->required()->check(non_empty());
  add_param_flags(f.train, f.params);
  f.train->add_option("--subgoals", f.params.subgoals,
                      "subgoal learner: dpmirl (the default) or bnirl (docs/algorithms.md)")
      ->check(CLI::IsMember({"dpmirl", "bnirl"}));

  f.instruct =
      app.add_subcommand("instruct", "replay demonstrations through the policy (JSON lines)");
  f.instruct->add_option("policy", f.policy, "policy file")->required()->check(regular_file());
  f.instruct->add_option("manifest", f.manifest, "dataset manifest")
      ->required()
      ->check(regular_file());
  f.instruct->add_option("--pattern", f.pattern, "control pattern for joystick commands")
      ->capture_default_str()
      ->check(non_empty());
  f.instruct->add_option("--out", f.out_opt, "write JSON lines here instead of standard output")
      ->check(non_empty());

  f.evaluate = app.add_subcommand("evaluate", "next-primitive accuracy on held-out demos");
  f.evaluate->add_option("policy", f.policy, "policy file")->required()->check(regular_file());
  f.evaluate->add_option("manifest", f.manifest, "held-out dataset manifest")->required()
      ->check(regular_file());
  f.evaluate->add_flag("--json", f.json, "print JSON");

  f.inspect = app.add_subcommand("inspect", "show subgoals, primitives and matrices of a policy");
  f.inspect->add_option("policy", f.policy, "policy file")->required()->check(regular_file());
  f.inspect->add_flag("--json", f.json, "print JSON");
}

CLI::App* add_calibrate(CLI::App& app, CalibrateArgs& cal) {
  namespace cli = coteach::cli;
  auto* c_cal =
      app.add_subcommand("calibrate", "choose eta and the minimum duration from labelled demos");
  c_cal->add_option("manifest", cal.manifest, "dataset manifest")->required()
      ->check(regular_file());
  c_cal->add_option("--labels-suffix", cal.labels_suffix,
                    "label file beside each CSV: <stem><suffix> (columns time, primitive)")
      ->capture_default_str()
      ->check(non_empty());
  c_cal->add_option("--eta-grid", cal.eta_grid, "eta values to try, each in (0, 1)")
      ->delimiter(',')
      ->check(number_in(0, 1, true, true));
  c_cal->add_option("--duration-grid", cal.duration_grid,
                    "minimum durations to try [s], each in [0, 10]")
      ->delimiter(',')
      ->check(number_in(0, cli::kMaxCalibrationDuration, false, false, "s"));
  c_cal->add_option("--tolerance", cal.tolerance, "edge tolerance [samples]")->capture_default_str()
      ->check(count_in(0, 1000));
  c_cal->add_flag("--json", cal.json, "print JSON");
  c_cal->add_option("--out", cal.out, "write the chosen parameters as a training config file")
      ->check(non_empty());
  add_param_flags(c_cal, cal.params);
  return c_cal;
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = coteach::cli;
  CLI::App app{"coteach: learn from expert demonstrations how to instruct a novice operator"};
  app.set_version_flag("--version", std::string("coteach ") + coteach::kVersion);
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  std::vector<std::string> input_limits;
  app.add_option("--input-limit", input_limits,
                 "KIND=SIZE: size limit of an input kind (robot, manifest, csv, labels, policy, "
                 "config, journal; line, yaml_depth), e.g. policy=16M (docs/formats.md)");

  cli::SimulateArgs sim;
  CLI::App* c_sim = add_simulate(app, sim);
  FileCommands f;
  add_file_commands(app, f);
  cli::CalibrateArgs cal;
  CLI::App* c_cal = add_calibrate(app, cal);

  // `coteach study` (simulated teaching study) registers its own options.
  cli::StudyCommand study(app);
  cli::RehearseCommand rehearse(app);
  cli::ReportCommand report(app);
  cli::SecurityCommand security(app);
  CLI::App* c_topics = app.add_subcommand(
      "topics", "print the topic table (names, types, QoS, publishers, subscribers) as Markdown");

  // Every command-line error is bad input (exit 2); --help and --version exit 0.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // Logs go to stderr so that JSON on stdout stays machine-readable.
  spdlog::set_default_logger(spdlog::stderr_color_mt("coteach"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  try {
    // The environment's limits first, then the command line's on top.
    (void)coteach::io::input_limits();
    for (const auto& spec : input_limits) coteach::io::set_input_limits(spec);
    if (*c_sim) return cli::simulate(sim);
    if (*f.segment) return cli::segment(f.manifest, f.out, f.params);
    if (*f.train) return cli::train(f.manifest, f.out, f.params);
    if (*f.instruct) return cli::instruct(f.policy, f.manifest, f.pattern, f.out_opt);
    if (*f.evaluate) return cli::evaluate(f.policy, f.manifest, f.json);
    if (*f.inspect) return cli::inspect(f.policy, f.json);
    if (*c_cal) return cli::calibrate(cal);
    if (study.selected()) return study.run();
    if (rehearse.selected()) return rehearse.run();
    if (report.selected()) return report.run();
    if (security.selected()) return security.run();
    if (*c_topics) {
      std::cout << coteach::dds::topic_table_markdown();
      return 0;
    }
  } catch (const coteach::io::InputError& e) {
    std::cerr << "coteach: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "coteach: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
