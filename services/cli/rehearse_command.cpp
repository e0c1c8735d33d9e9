#include "rehearse_command.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "validators.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "coteach/sim/world.hpp"

namespace coteach::cli {
namespace fs = std::filesystem;

namespace {

nlohmann::ordered_json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

}  // namespace

RehearseCommand::RehearseCommand(CLI::App& app) {
  using cli::count_in;
  using cli::non_empty;
  using cli::number_in;
  using cli::regular_file;
  using cli::unsigned_integer;
  cmd_ = app.add_subcommand(
      "rehearse",
      "a pure follower (sticks = the instructed deflections, acted on late) works the simulated "
      "plant in novel placements: does following the screen load the truck?");
  cmd_->add_option("policy", policy_, "policy file")->required()->check(regular_file());
  cmd_->add_option("--world", world_,
                   "simulated world: its plant, task rules and placements (docs/worlds.md)")
      ->capture_default_str()
      ->check(non_empty());
  cmd_->add_option("--robot", robot_,
                   "another excavator-like robot description for the excavator world")
      ->check(regular_file());
  cmd_->add_option("--placements", config_.placements, "novel task placements")
      ->capture_default_str()
      ->check(count_in(1, 10000));
  cmd_->add_option("--cycles", config_.cycles, "truck-loading cycles asked per placement")
      ->capture_default_str()
      ->check(count_in(1, 100));
  cmd_->add_option("--reaction", config_.reaction,
                   "[s] the follower acts on each instruction this late (at least one sample)")
      ->capture_default_str()
      ->check(number_in(0.0, 10.0, false, false, "s"));
  cmd_->add_option("--seed", config_.seed, "seed of the placements and sensor noise")
      ->capture_default_str()
      ->check(unsigned_integer());
  cmd_->add_option("--pattern", config_.pattern, "control pattern of the sticks")
      ->capture_default_str()
      ->check(non_empty());
  cmd_->add_option("--demos", demos_,
                   "manifest of the demonstrations the policy was trained on: their mean cycle "
                   "is the reference (default: the world's expert, 6 demos of 5 cycles, seed 1)")
      ->check(regular_file());
  cmd_->add_option("--trace", trace_,
                   "write every sample (time, joints, sticks, instruction, target, events) as "
                   "CSV to this file")
      ->check(non_empty());
  cmd_->add_flag("--json", json_, "print JSON");
}

bool RehearseCommand::selected() const { return cmd_->parsed(); }

namespace {

// One CSV line of --trace: the sample, the sticks and the instruction on the screen.
std::string trace_line(const study::RehearsalSample& s, std::size_t dof) {
  const Instruction& ins = *s.instruction;
  auto join = [](auto begin, auto end) {
    std::string out;
    for (auto it = begin; it != end; ++it) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%s%.4f", out.empty() ? "" : " ", *it);
      out += buf;
    }
    return out;
  };
  static const char* kEvents[] = {"", "pickup", "dump", "spill"};
  char line[512];
  std::snprintf(line, sizeof line, "%zu,%.2f,%s,%s,%s,%s,%s,%d,%.4f,%.4f,%.3f,%s,%s\n",
                s.placement, s.time,
                join(s.position->data(), s.position->data() + s.position->size()).c_str(),
                join(s.sticks->begin(), s.sticks->end()).c_str(),
                primitive_to_string(ins.current, dof).c_str(),
                primitive_to_string(ins.instructed, dof).c_str(), plan_event_name(ins.event),
                ins.target.subgoal, ins.target.distance, ins.target.pitch_error,
                ins.target.progress,
                join(ins.target.offset.data(), ins.target.offset.data() + 4).c_str(),
                kEvents[static_cast<int>(s.event)]);
  return line;
}

// The progress line: live on a terminal, every 10 placements otherwise.
void show_progress(bool tty, std::size_t done, std::size_t total) {
  if (tty) {
    std::fprintf(stderr, "\rrehearse: placement %zu/%zu", done, total);
    if (done == total) std::fprintf(stderr, "\n");
  } else if (done % 10 == 0 || done == total) {
    std::fprintf(stderr, "rehearse: placement %zu/%zu\n", done, total);
  }
}

void print_result(const study::RehearsalResult& r, const study::DemoReference& experts,
                  const study::RehearsalConfig& config) {
  std::printf("completion            %zu / %zu cycles (%.1f %%)\n", r.cycles_done, r.cycles_asked,
              100.0 * r.completion);
  std::printf("mean cycle            %.2f s (experts %.2f s, ratio %.2f)\n", r.mean_cycle_time,
              r.expert_cycle_time, r.cycle_ratio);
  std::printf("spills                %zu of %zu loads (%.1f %%; experts %zu of %zu, %.1f %%)\n",
              r.spills, r.pickups, 100.0 * r.spills_per_load, experts.spills, experts.pickups,
              100.0 * experts.spills_per_load);
  std::printf("dump height           %.3f m\n", r.dump_height);
  std::printf("instruction changes   %.1f per min\n", r.changes_per_minute);
  std::printf("reversals (< %.1f s)   %.2f per min\n", config.reversal_window,
              r.reversals_per_minute);
  std::printf("longest stand-still   %.2f s (longest expert hold %.2f s)\n", r.longest_still,
              r.longest_expert_hold);
}

}  // namespace

const sim::World& RehearseCommand::resolve_world(std::unique_ptr<sim::World>& own) const {
  const sim::World* world = nullptr;
  try {
    world = &sim::world(world_);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("--world", 0, "world", e.what());
  }
  if (!robot_.empty()) {
    if (world_ != "excavator") {
      throw io::InputError("--robot", 0, "robot", "--robot goes with the excavator world only");
    }
    own = sim::truck_loading_world(io::load_robot(robot_));
    world = own.get();
  }
  return *world;
}

std::vector<Demonstration> RehearseCommand::reference_demos(const sim::World& world,
                                                            std::string& reference) const {
  std::vector<Demonstration> demos;
  if (!demos_.empty()) {
    const io::Dataset ds = io::load_dataset(demos_);
    if (!trace_.empty()) io::refuse_overwriting_input(trace_, "--trace");
    demos = ds.demos;
    reference = demos_;
  } else {
    sim::SimOptions options;  // the defaults of `coteach simulate`
    for (const auto& d : world.simulate(options).demos) demos.push_back(d.demo);
    reference = world.name + " expert (" + std::to_string(options.demos) + " demos of " +
                std::to_string(options.cycles) + " cycles, seed " + std::to_string(options.seed) +
                ")";
  }
  return demos;
}

nlohmann::ordered_json RehearseCommand::result_json(const study::RehearsalResult& r,
                                                    const study::DemoReference& experts,
                                                    const std::string& world,
                                                    const std::string& reference) const {
  nlohmann::ordered_json j;
  j["policy"] = policy_;
  j["world"] = world;
  j["placements"] = config_.placements;
  j["cycles_per_placement"] = config_.cycles;
  j["reaction_s"] = config_.reaction;
  j["seed"] = config_.seed;
  j["cycles_asked"] = r.cycles_asked;
  j["cycles_done"] = r.cycles_done;
  j["completion"] = r.completion;
  j["mean_cycle_time_s"] = number_or_null(r.mean_cycle_time);
  j["expert_cycle_time_s"] = number_or_null(r.expert_cycle_time);
  j["expert_reference"] = reference;
  j["cycle_time_ratio"] = number_or_null(r.cycle_ratio);
  j["loads"] = r.pickups;
  j["dumps"] = r.dumps;
  j["spills"] = r.spills;
  j["spills_per_load"] = r.spills_per_load;
  // The demonstrations judged by the same rules: what the experts themselves spilled.
  j["expert_loads"] = experts.pickups;
  j["expert_spills"] = experts.spills;
  j["expert_spills_per_load"] = number_or_null(experts.spills_per_load);
  j["dump_height_m"] = number_or_null(r.dump_height);
  j["instruction_changes_per_min"] = r.changes_per_minute;
  j["reversals_per_min"] = r.reversals_per_minute;
  j["longest_standstill_s"] = r.longest_still;
  j["longest_expert_hold_s"] = r.longest_expert_hold;
  j["simulated_time_s"] = r.simulated_time;
  return j;
}

int RehearseCommand::run() {
  std::unique_ptr<sim::World> own;
  const sim::World& world = resolve_world(own);
  const RobotModel& robot = world.robot;
  const InstructionPolicy policy = io::load_policy(policy_, &robot);
  if (!trace_.empty()) io::refuse_overwriting_input(trace_, "--trace");
  if (!robot.find_pattern(config_.pattern)) {
    throw io::InputError("--pattern", 0, "pattern",
                         "robot '" + robot.name + "' has no control pattern '" +
                             config_.pattern + "'");
  }
  std::string reference;
  const std::vector<Demonstration> demos = reference_demos(world, reference);
  const study::DemoReference experts = study::judge_demos(world, demos, config_.pattern);

  std::string trace_text;
  std::function<void(const study::RehearsalSample&)> trace;
  if (!trace_.empty()) {
    trace_text = "placement,time,q,sticks,current,instructed,event,target,distance,pitch_error,"
                 "progress,offset,plant_event\n";
    trace = [&](const study::RehearsalSample& s) { trace_text += trace_line(s, robot.dof()); };
  }
  const bool tty = isatty(STDERR_FILENO) != 0;
  const study::RehearsalResult r = study::rehearse(
      policy, world, config_, experts.cycle_time,
      [tty](std::size_t done, std::size_t total) { show_progress(tty, done, total); }, trace);
  if (!trace_.empty()) write_output(trace_, trace_text, "--trace");
  if (json_) {
    std::cout << result_json(r, experts, world.name, reference).dump(2) << "\n";
    return 0;
  }
  print_result(r, experts, config_);
  return 0;
}

}  // namespace coteach::cli
