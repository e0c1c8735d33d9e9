// coteach: the offline pipeline on files (simulate, segment, train, instruct, evaluate, inspect,
// calibrate). The same core code runs inside the services.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "commands.hpp"
#include "rehearse_command.hpp"
#include "study_command.hpp"
#include "coteach/io/error.hpp"
#include "coteach/version.hpp"

namespace {

void add_param_flags(CLI::App* cmd, coteach::cli::ParamOverrides& p) {
  cmd->add_option("--config", p.config, "training parameters (YAML, see docs/config.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--eta", p.eta, "stationary posterior threshold, 0 < eta < 1");
  cmd->add_option("--min-duration", p.min_duration, "shortest segment [s]");
  cmd->add_option("--lambda", p.lambda, "DP-means penalty (squared distance)");
  cmd->add_option("--pitch-weight", p.pitch_weight, "pitch scale in clustering [m/rad]");
  cmd->add_option("--smoothing", p.smoothing, "additive smoothing of transition counts");
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = coteach::cli;
  CLI::App app{"coteach: learn from expert demonstrations how to instruct a novice operator"};
  app.set_version_flag("--version", std::string("coteach ") + coteach::kVersion);
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();

  cli::SimulateArgs sim;
  auto* c_sim = app.add_subcommand("simulate", "simulate expert truck-loading demonstrations");
  c_sim->add_option("--demos", sim.demos, "number of demonstrations")->capture_default_str();
  c_sim->add_option("--seed", sim.seed, "random seed")->capture_default_str();
  c_sim->add_option("--cycles", sim.cycles, "truck-loading cycles per demo")->capture_default_str();
  c_sim->add_option("--position-noise", sim.position_noise, "joint position noise [rad]")
      ->capture_default_str();
  c_sim->add_option("--velocity-noise", sim.velocity_noise, "joint velocity noise [rad/s]")
      ->capture_default_str();
  c_sim->add_option("--world", sim.world,
                    "simulated world: excavator (scripted expert, any --robot) or backhoe "
                    "(docs/worlds.md)")
      ->capture_default_str();
  c_sim->add_option("--robot", sim.robot,
                    "robot description for the excavator world (default: excavator)")
      ->check(CLI::ExistingFile);
  c_sim->add_option("--out", sim.out, "output directory")->required();

  std::filesystem::path manifest, out, policy;
  cli::ParamOverrides params;
  auto* c_seg = app.add_subcommand("segment", "segment demonstrations into action primitives");
  c_seg->add_option("manifest", manifest, "dataset manifest")->required()->check(CLI::ExistingFile);
  c_seg->add_option("--out", out, "segments CSV")->required();
  add_param_flags(c_seg, params);

  auto* c_train = app.add_subcommand("train", "train the instruction policy (DPMIRL)");
  c_train->add_option("manifest", manifest, "dataset manifest")->required()->check(CLI::ExistingFile);
  c_train->add_option("--out", out, "policy file (YAML)")->required();
  add_param_flags(c_train, params);

  std::string pattern = "iso";
  std::optional<std::filesystem::path> out_opt;
  auto* c_ins = app.add_subcommand("instruct", "replay demonstrations through the policy (JSON lines)");
  c_ins->add_option("policy", policy, "policy file")->required()->check(CLI::ExistingFile);
  c_ins->add_option("manifest", manifest, "dataset manifest")->required()->check(CLI::ExistingFile);
  c_ins->add_option("--pattern", pattern, "control pattern for joystick commands")
      ->capture_default_str();
  c_ins->add_option("--out", out_opt, "write JSON lines here instead of standard output");

  bool json = false;
  auto* c_eval = app.add_subcommand("evaluate", "next-primitive accuracy on held-out demos");
  c_eval->add_option("policy", policy, "policy file")->required()->check(CLI::ExistingFile);
  c_eval->add_option("manifest", manifest, "held-out dataset manifest")->required()
      ->check(CLI::ExistingFile);
  c_eval->add_flag("--json", json, "print JSON");

  auto* c_insp = app.add_subcommand("inspect", "show subgoals, primitives and matrices of a policy");
  c_insp->add_option("policy", policy, "policy file")->required()->check(CLI::ExistingFile);
  c_insp->add_flag("--json", json, "print JSON");

  cli::CalibrateArgs cal;
  auto* c_cal = app.add_subcommand("calibrate", "choose eta and the minimum duration from labelled demos");
  c_cal->add_option("manifest", cal.manifest, "dataset manifest")->required()
      ->check(CLI::ExistingFile);
  c_cal->add_option("--labels-suffix", cal.labels_suffix,
                    "label file beside each CSV: <stem><suffix> (columns time, primitive)")
      ->capture_default_str();
  c_cal->add_option("--eta-grid", cal.eta_grid, "eta values to try")->delimiter(',');
  c_cal->add_option("--duration-grid", cal.duration_grid, "minimum durations to try [s]")
      ->delimiter(',');
  c_cal->add_option("--tolerance", cal.tolerance, "edge tolerance [samples]")->capture_default_str();
  c_cal->add_flag("--json", cal.json, "print JSON");
  c_cal->add_option("--out", cal.out, "write the chosen parameters as a training config file");
  add_param_flags(c_cal, cal.params);

  // `coteach study` (simulated teaching study) registers its own options.
  cli::StudyCommand study(app);
  cli::RehearseCommand rehearse(app);

  CLI11_PARSE(app, argc, argv);
  // Logs go to stderr so that JSON on stdout stays machine-readable.
  spdlog::set_default_logger(spdlog::stderr_color_mt("coteach"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");

  try {
    if (*c_sim) return cli::simulate(sim);
    if (*c_seg) return cli::segment(manifest, out, params);
    if (*c_train) return cli::train(manifest, out, params);
    if (*c_ins) return cli::instruct(policy, manifest, pattern, out_opt);
    if (*c_eval) return cli::evaluate(policy, manifest, json);
    if (*c_insp) return cli::inspect(policy, json);
    if (*c_cal) return cli::calibrate(cal);
    if (study.selected()) return study.run();
    if (rehearse.selected()) return rehearse.run();
  } catch (const coteach::io::InputError& e) {
    std::cerr << "coteach: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "coteach: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
