#include "publish_gate.hpp"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/study/rehearsal.hpp"

namespace coteach::trainer {
namespace {

constexpr const char* kPattern = "iso";  // the rehearsal's sticks, as `coteach rehearse`

std::string join(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const auto& p : parts) {
    if (!out.empty()) out += sep;
    out += p;
  }
  return out;
}

}  // namespace

void read_publish_gate(app::ConfigMap& m, PublishGateConfig& c) {
  m.optional("enabled", c.enabled);
  m.optional("world", c.world);
  try {
    (void)sim::world(c.world);
  } catch (const std::invalid_argument& e) {
    m.fail("world", e.what());
  }
  m.optional("placements", c.placements);
  if (c.placements < 1 || c.placements > 100000) m.fail("placements", "must be 1..100000");
  m.optional("cycles", c.cycles);
  if (c.cycles < 1 || c.cycles > 1000) m.fail("cycles", "must be 1..1000");
  m.optional("reaction", c.reaction);
  if (!std::isfinite(c.reaction) || c.reaction < 0.0 || c.reaction > 10.0) {
    m.fail("reaction", "must be a time in [0, 10] s");
  }
  int seed = static_cast<int>(c.seed);
  m.optional("seed", seed);
  if (seed < 0) m.fail("seed", "must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  m.optional("completion", c.completion);
  if (!(c.completion >= 0.0 && c.completion <= 1.0)) m.fail("completion", "must be in [0, 1]");
  m.optional("max_cycle_ratio", c.max_cycle_ratio);
  if (!(c.max_cycle_ratio > 0.0) || !std::isfinite(c.max_cycle_ratio)) {
    m.fail("max_cycle_ratio", "must be a finite number > 0");
  }
  m.optional("max_spills_per_load", c.max_spills_per_load);
  if (!(c.max_spills_per_load >= 0.0) || !std::isfinite(c.max_spills_per_load)) {
    m.fail("max_spills_per_load", "must be a finite number >= 0");
  }
  m.optional("max_reversals_per_minute", c.max_reversals_per_minute);
  if (!(c.max_reversals_per_minute >= 0.0) || !std::isfinite(c.max_reversals_per_minute)) {
    m.fail("max_reversals_per_minute", "must be a finite number >= 0");
  }
}

std::string GateResult::reason_text() const { return join(reasons, "; "); }

std::string GateResult::figures_text() const {
  const GateFigures& f = figures;
  if (!rehearsed) return "no rehearsal";
  return fmt::format(
      "world {}, {} placements: completion {:.3f} ({}/{} cycles), mean cycle {:.2f} s, experts "
      "{:.2f} s, ratio {:.2f}, spills {}/{} loads ({:.3f}), reversals {:.2f}/min, longest "
      "stand-still {:.2f} s ({:.2f} s wall)",
      f.world, f.placements, f.completion, f.cycles_done, f.cycles_asked, f.mean_cycle_time,
      f.expert_cycle_time, f.cycle_ratio, f.spills, f.loads, f.spills_per_load,
      f.reversals_per_minute, f.longest_still, f.seconds);
}

std::string PublishGate::describe() const {
  const PublishGateConfig& g = config_;
  if (!g.enabled) return "publish gate disabled: every stored version is published";
  return fmt::format(
      "publish gate: rehearsal in world '{}' on {} placements x {} cycles (seed {}, reaction {} "
      "s); publish if completion >= {}, cycle ratio <= {}, spills per load <= {}, reversals per "
      "minute <= {}",
      g.world, g.placements, g.cycles, g.seed, g.reaction, g.completion, g.max_cycle_ratio,
      g.max_spills_per_load, g.max_reversals_per_minute);
}

PublishGate::PublishGate(PublishGateConfig config) : config_(std::move(config)) {
  named_ = &sim::world(config_.world);
  named_hash_ = io::robot_hash(named_->robot);
}

PublishGate::~PublishGate() = default;
PublishGate::PublishGate(PublishGate&&) noexcept = default;
PublishGate& PublishGate::operator=(PublishGate&&) noexcept = default;

const PublishGate::Prepared& PublishGate::prepare(const std::string& robot_hash,
                                                  const RobotModel* robot) {
  if (const auto it = prepared_.find(robot_hash); it != prepared_.end()) return it->second;
  Prepared p;
  if (robot_hash == named_hash_) {
    p.world = named_;
  } else {
    if (robot == nullptr) {
      throw std::invalid_argument("the policy's robot is not the robot of world '" +
                                  config_.world + "' and its description is unknown here");
    }
    if (config_.world != "excavator" || !sim::excavator_geometry(*robot)) {
      throw std::invalid_argument(
          "robot '" + robot->name + "' (" + std::to_string(robot->dof()) +
          " joints) does not fit world '" + config_.world + "' (robot '" + named_->robot.name +
          "', " + std::to_string(named_->robot.dof()) + " joints" +
          (config_.world == "excavator" ? ", or another excavator-like robot)" : ")"));
    }
    p.own = sim::truck_loading_world(*robot);
    p.world = p.own.get();
  }
  if (!p.world->robot.find_pattern(kPattern)) {
    throw std::invalid_argument("robot '" + p.world->robot.name + "' has no control pattern '" +
                                kPattern + "' for the rehearsal's sticks");
  }
  // The trainer holds segments, not joint trajectories, so the reference cycle is the world's
  // default expert (the demos of `coteach simulate` with default options) judged by its rules.
  std::vector<Demonstration> demos;
  for (const auto& d : p.world->simulate(sim::SimOptions{}).demos) demos.push_back(d.demo);
  p.expert_cycle_time = study::demo_cycle_time(*p.world, demos, kPattern);
  return prepared_.emplace(robot_hash, std::move(p)).first->second;
}

namespace {

GateFigures figures_of(const study::RehearsalResult& x, std::size_t placements,
                       const std::string& world) {
  GateFigures f;
  f.world = world;
  f.placements = placements;
  f.cycles_asked = x.cycles_asked;
  f.cycles_done = x.cycles_done;
  f.completion = x.completion;
  f.mean_cycle_time = x.mean_cycle_time;
  f.expert_cycle_time = x.expert_cycle_time;
  f.cycle_ratio = x.cycle_ratio;
  f.loads = x.pickups;
  f.spills = x.spills;
  f.spills_per_load = x.spills_per_load;
  f.reversals_per_minute = x.reversals_per_minute;
  f.longest_still = x.longest_still;
  return f;
}

}  // namespace

// Every threshold the figures miss, as a reason the version is held back.
std::vector<std::string> PublishGate::misses(const GateFigures& f) const {
  std::vector<std::string> reasons;
  if (!(f.completion >= config_.completion)) {
    reasons.push_back(fmt::format("completion {:.3f} < {}", f.completion, config_.completion));
  }
  if (!std::isfinite(f.cycle_ratio)) {
    reasons.push_back(
        f.cycles_done == 0
            ? fmt::format("cycle ratio unmeasured: no cycle completed (max {})",
                          config_.max_cycle_ratio)
            : fmt::format("cycle ratio unmeasured: the experts' reference cycle is {} s",
                          f.expert_cycle_time));
  } else if (f.cycle_ratio > config_.max_cycle_ratio) {
    reasons.push_back(
        fmt::format("cycle ratio {:.2f} > {}", f.cycle_ratio, config_.max_cycle_ratio));
  }
  if (f.spills_per_load > config_.max_spills_per_load) {
    reasons.push_back(fmt::format("spills per load {:.3f} > {}", f.spills_per_load,
                                    config_.max_spills_per_load));
  }
  if (f.reversals_per_minute > config_.max_reversals_per_minute) {
    reasons.push_back(fmt::format("reversals per minute {:.2f} > {}", f.reversals_per_minute,
                                    config_.max_reversals_per_minute));
  }
  return reasons;
}

GateResult PublishGate::evaluate(const InstructionPolicy& policy, const RobotModel* robot,
                                 const std::function<bool()>& stop) {
  GateResult r;
  r.figures.world = config_.world;
  if (!config_.enabled) {
    r.passed = true;
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::string hash = robot ? io::robot_hash(*robot) : policy.robot_hash;
  if (robot && !policy.robot_hash.empty() && policy.robot_hash != hash) {
    r.reasons.push_back("the policy was trained for another robot description than '" +
                        robot->name + "'");
    return r;
  }
  study::RehearsalConfig rc;
  rc.placements = static_cast<std::size_t>(config_.placements);
  rc.cycles = static_cast<std::size_t>(config_.cycles);
  rc.reaction = config_.reaction;
  rc.seed = config_.seed;
  rc.pattern = kPattern;
  study::RehearsalResult x;
  try {
    const Prepared& p = prepare(hash, robot);
    if (policy.robot_name != p.world->robot.name || policy.dof != p.world->robot.dof()) {
      throw std::invalid_argument("policy for robot '" + policy.robot_name + "' (" +
                                  std::to_string(policy.dof) + " joints) cannot drive the robot of world '" +
                                  config_.world + "', '" + p.world->robot.name + "' (" +
                                  std::to_string(p.world->robot.dof()) + " joints)");
    }
    x = study::rehearse(policy, *p.world, rc, p.expert_cycle_time,
                        [&stop](std::size_t, std::size_t) {
                          if (stop && stop()) throw GateStopped();
                        });
  } catch (const GateStopped&) {
    throw;
  } catch (const std::exception& e) {
    r.reasons.push_back(std::string("no rehearsal in world '") + config_.world + "': " + e.what());
    return r;
  }
  r.rehearsed = true;
  r.figures = figures_of(x, rc.placements, config_.world);
  GateFigures& f = r.figures;
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  r.reasons = misses(f);
  r.passed = r.reasons.empty();
  return r;
}

}  // namespace coteach::trainer
