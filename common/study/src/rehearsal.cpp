#include "coteach/study/rehearsal.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>

#include "coteach/core/inference.hpp"
#include "coteach/sim/random.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Random streams per placement (sim::derive_seed(seed, placement, stream)).
enum Stream : std::uint64_t { kTask = 1, kSensor = 2 };

std::vector<TaskObject> in_policy_order(const InstructionPolicy& policy,
                                        const std::vector<TaskObject>& objects) {
  std::string missing;
  std::optional<std::vector<TaskObject>> out = objects_in_policy_order(policy, objects, &missing);
  if (!out) {
    throw std::invalid_argument("the rehearsal task has no object '" + missing +
                                "' that the policy needs");
  }
  return std::move(*out);
}

double longest_expert_hold(const InstructionPolicy& policy) {
  const PrimitiveCode still = stationary_primitive(policy.dof);
  double longest = 0.0;
  for (const SubgoalEdge& e : policy.edges) {
    if (e.primitive == still) longest = std::max(longest, e.duration_max);
  }
  return longest;
}

}  // namespace

std::size_t count_reversals(PrimitiveCode initial,
                            std::span<const std::pair<double, PrimitiveCode>> changes,
                            double window) {
  std::size_t reversals = 0;
  PrimitiveCode before = initial;  // primitive given before the one now in force
  PrimitiveCode now = initial;
  double last_change = -std::numeric_limits<double>::infinity();
  for (const auto& [time, code] : changes) {
    if (code == now) continue;
    if (code == before && time - last_change < window) ++reversals;
    before = now;
    now = code;
    last_change = time;
  }
  return reversals;
}

DemoReference judge_demos(const sim::World& world, std::span<const Demonstration> demos,
                          const std::string& pattern) {
  const std::unique_ptr<sim::ExcavatorPlant> plant = world.make_plant(pattern);
  const std::unique_ptr<sim::TaskJudge> judge = plant->judge().clone();
  DemoReference r;
  double total = 0.0;
  for (const Demonstration& d : demos) {
    if (d.size() < 2) continue;
    sim::TruckTask task;
    for (const TaskObject& o : d.objects) {
      if (o.name == "pile") task.pile = o.position;
      if (o.name == "truck") task.truck = o.position;
    }
    task.start = d.position.row(0).transpose();
    judge->reset(task);
    double cycle_start = d.time.front();
    for (std::size_t i = 1; i < d.size(); ++i) {
      const Eigen::VectorXd q = d.position.row(static_cast<Eigen::Index>(i)).transpose();
      const Eigen::VectorXd v = d.velocity.row(static_cast<Eigen::Index>(i)).transpose();
      switch (judge->update(q.data(), v.data(), d.time[i] - d.time[i - 1])) {
        case sim::PlantEvent::kPickup:
          ++r.pickups;
          break;
        case sim::PlantEvent::kSpill:
          ++r.spills;
          break;
        case sim::PlantEvent::kDump:
          total += d.time[i] - cycle_start;
          cycle_start = d.time[i];
          ++r.dumps;
          break;
        case sim::PlantEvent::kNone:
          break;
      }
    }
  }
  r.cycle_time = r.dumps > 0 ? total / static_cast<double>(r.dumps) : kNaN;
  r.spills_per_load =
      r.pickups > 0 ? static_cast<double>(r.spills) / static_cast<double>(r.pickups) : kNaN;
  return r;
}

double demo_cycle_time(const sim::World& world, std::span<const Demonstration> demos,
                       const std::string& pattern) {
  return judge_demos(world, demos, pattern).cycle_time;
}

namespace {

// The sums the result's means are made of, over every placement in order [s, m].
struct Totals {
  double cycle_time = 0.0;
  double dump_height = 0.0;
};

// The pure follower on one placement (plant and instructor already reset): its sticks are the
// instructed deflections `delay` samples late, until config.cycles are done or a cycle times out.
PlacementResult follow(std::size_t p, Instructor& instructor, sim::ExcavatorPlant& plant_ref,
                       const RobotModel& robot, const RehearsalConfig& config, std::size_t delay,
                       sim::Rng& sensor, Totals& totals,
                       const std::function<void(const RehearsalSample&)>& trace) {
  sim::ExcavatorPlant* plant = &plant_ref;
  const std::size_t axes = plant->pattern().axes.size();
  const std::size_t dof = robot.dof();
  PlacementResult r;
  std::deque<std::vector<double>> pending;  // instructed deflections not yet acted on
  std::vector<double> sticks(axes, 0.0);
  std::vector<double> velocity(dof, 0.0);
  std::vector<std::pair<double, PrimitiveCode>> changes;
  // The first instruction answers the start state.
  const Instruction* ins = &instructor.step(0.0, plant->position().data(), velocity.data());
  const PrimitiveCode initial = ins->instructed;
  pending.push_back(ins->joystick);
  double cycle_start = 0.0, still_since = 0.0;
  while (r.cycles_done < config.cycles) {
    if (pending.size() >= delay) {
      sticks = pending.front();
      pending.pop_front();
    }
    const sim::PlantEvent event = plant->step(sticks.data());
    const double t = plant->time();
    for (std::size_t j = 0; j < dof; ++j) {
      velocity[j] = plant->velocity()[static_cast<Eigen::Index>(j)] +
                    config.velocity_noise * sensor.normal();
    }
    ins = &instructor.step(t, plant->position().data(), velocity.data());
    pending.push_back(ins->joystick);
    if (ins->changed) changes.emplace_back(t, ins->instructed);
    if (sim::true_primitive(robot, plant->velocity().data()) != stationary_primitive(dof)) {
      still_since = t;
    }
    r.longest_still = std::max(r.longest_still, t - still_since);
    if (trace) {
      RehearsalSample sample;
      sample.placement = p;
      sample.time = t;
      sample.position = &plant->position();
      sample.sticks = &sticks;
      sample.instruction = ins;
      sample.event = event;
      trace(sample);
    }
    if (event == sim::PlantEvent::kPickup) ++r.pickups;
    if (event == sim::PlantEvent::kSpill) ++r.spills;
    if (event == sim::PlantEvent::kDump) {
      ++r.dumps;
      ++r.cycles_done;
      totals.cycle_time += t - cycle_start;
      totals.dump_height += plant->judge().last_dump_height();
      cycle_start = t;
    } else if (t - cycle_start >= config.max_cycle_time - 1e-9) {
      break;  // timed out: the session ends
    }
  }
  r.duration = plant->time();
  r.changes = changes.size();
  r.reversals = count_reversals(initial, changes, config.reversal_window);
  return r;
}

}  // namespace

RehearsalResult rehearse(const InstructionPolicy& policy, const sim::World& world,
                         const RehearsalConfig& config,
                         double expert_cycle_time,
                         const std::function<void(std::size_t, std::size_t)>& progress,
                         const std::function<void(const RehearsalSample&)>& trace) {
  if (config.placements == 0) throw std::invalid_argument("rehearsal needs at least 1 placement");
  if (config.cycles == 0) throw std::invalid_argument("rehearsal needs at least 1 cycle");
  if (!(config.reaction >= 0.0) || !std::isfinite(config.reaction)) {
    throw std::invalid_argument("reaction must be a finite time >= 0 s");
  }
  const RobotModel& robot = world.robot;
  RehearsalResult result;
  result.config = config;
  result.expert_cycle_time = expert_cycle_time;
  result.longest_expert_hold = longest_expert_hold(policy);
  Instructor instructor(policy, robot, config.pattern);
  const std::unique_ptr<sim::ExcavatorPlant> plant = world.make_plant(config.pattern);
  const double dt = plant->sample_period();
  // The instruction that answers sample k reaches the sticks at step k + delay.
  const auto delay = static_cast<std::size_t>(
      std::max(1.0, std::round(config.reaction / dt)));
  Totals totals;
  std::size_t changes_total = 0, reversals_total = 0;
  for (std::size_t p = 0; p < config.placements; ++p) {
    const sim::TruckTask task = world.draw_task(sim::derive_seed(config.seed, p, kTask));
    sim::Rng sensor(sim::derive_seed(config.seed, p, kSensor));
    plant->reset(task);
    instructor.reset(in_policy_order(policy, task.objects()));
    const PlacementResult r =
        follow(p, instructor, *plant, robot, config, delay, sensor, totals, trace);
    result.cycles_done += r.cycles_done;
    result.pickups += r.pickups;
    result.dumps += r.dumps;
    result.spills += r.spills;
    result.simulated_time += r.duration;
    result.longest_still = std::max(result.longest_still, r.longest_still);
    changes_total += r.changes;
    reversals_total += r.reversals;
    result.placements.push_back(r);
    if (progress) progress(p + 1, config.placements);
  }
  result.cycles_asked = config.placements * config.cycles;
  result.completion =
      static_cast<double>(result.cycles_done) / static_cast<double>(result.cycles_asked);
  result.mean_cycle_time =
      result.cycles_done > 0 ? totals.cycle_time / static_cast<double>(result.cycles_done) : kNaN;
  result.cycle_ratio = result.mean_cycle_time / expert_cycle_time;
  result.spills_per_load =
      result.pickups > 0 ? static_cast<double>(result.spills) / static_cast<double>(result.pickups)
                         : 0.0;
  result.dump_height =
      result.dumps > 0 ? totals.dump_height / static_cast<double>(result.dumps) : kNaN;
  const double minutes = result.simulated_time / 60.0;
  result.changes_per_minute = minutes > 0 ? static_cast<double>(changes_total) / minutes : 0.0;
  result.reversals_per_minute = minutes > 0 ? static_cast<double>(reversals_total) / minutes : 0.0;
  return result;
}

}  // namespace coteach::study
