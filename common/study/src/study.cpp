#include "coteach/study/study.hpp"

#include <cmath>
#include <stdexcept>

#include "coteach/core/inference.hpp"
#include "coteach/sim/random.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::study {
namespace {

// Random streams per participant (sim::derive_seed(seed, participant, stream)).
enum Stream : std::uint64_t {
  kProfile = 1,
  kBehaviour = 2,
  kTrainingTask = 3,
  kRetentionTask = 4,
  kSensor = 5,
  kAssignment = 6,
};

struct Session {
  std::vector<CycleMetrics> cycles;
  double duration = 0.0;
  std::size_t samples = 0;
  std::size_t in_region = 0;
  std::size_t matching = 0;
};

Session run_session(const RobotModel& robot, Instructor& instructor, sim::ExcavatorPlant& plant,
                    sim::Novice& novice, const sim::TruckTask& task, sim::Display display,
                    std::size_t cycles, const StudyConfig& config, sim::Rng& sensor) {
  plant.reset(task);
  const std::vector<TaskObject> objects = task.objects();
  instructor.reset(objects);
  const ControlPattern& pattern = plant.pattern();
  const std::size_t dof = robot.dof();
  std::vector<double> held(pattern.axes.size(), 0.0);  // deflection the screen is judged on
  std::vector<double> velocity(dof, 0.0);
  std::vector<SampleRecord> samples;
  samples.reserve(static_cast<std::size_t>(config.max_cycle_time * robot.sample_rate) * cycles);
  sim::Screen screen;
  screen.display = display;
  std::size_t dumps = 0, in_region = 0, matching = 0;
  double cycle_start = 0.0;
  const Instruction* last = nullptr;
  while (dumps < cycles) {
    // The screen shows the instruction computed from the previous sample.
    if (last && display == sim::Display::kBars) {
      screen.bars = last->joystick;
    } else if (last && display == sim::Display::kCircles) {
      screen.circles = sim::circle_states(pattern, last->joystick, held.data(), config.dead_zone);
    }
    const std::vector<double>& deflection = novice.act(plant, screen);
    held = deflection;
    const sim::PlantEvent event = plant.step(deflection.data());
    for (std::size_t j = 0; j < dof; ++j) {
      velocity[j] =
          plant.velocity()[static_cast<Eigen::Index>(j)] + config.velocity_noise * sensor.normal();
    }
    last = &instructor.step(plant.time(), plant.position().data(), velocity.data());
    SampleRecord r;
    r.time = plant.time();
    r.current = last->current;
    r.erroneous = last->erroneous;
    r.event = event;
    if (event == sim::PlantEvent::kDump || event == sim::PlantEvent::kSpill) {
      r.release_height = plant.monitor().last_dump_height();
    }
    samples.push_back(r);
    in_region += last->in_region;
    matching += last->operator_matches;
    if (event == sim::PlantEvent::kDump) {
      ++dumps;
      cycle_start = r.time;
      novice.cycle_done(r.release_height);
    } else if (r.time - cycle_start >= config.max_cycle_time - 1e-9) {
      break;  // timed out: the session ends
    }
  }
  Session s;
  s.cycles = cycle_metrics(samples, config.max_cycle_time);
  s.duration = plant.time();
  s.samples = samples.size();
  s.in_region = in_region;
  s.matching = matching;
  return s;
}

sim::Display display_of(Group g) {
  switch (g) {
    case Group::kCircles:
      return sim::Display::kCircles;
    case Group::kBars:
      return sim::Display::kBars;
    default:
      return sim::Display::kNone;
  }
}

}  // namespace

const char* group_name(Group g) {
  switch (g) {
    case Group::kNone:
      return "none";
    case Group::kCircles:
      return "circles";
    case Group::kBars:
      return "bars";
  }
  return "?";
}

sim::TruckTask draw_task(const RobotModel& robot, std::uint64_t seed) {
  return sim::draw_truck_task(robot, seed);
}

std::vector<Group> assign_groups(std::size_t participants, std::uint64_t seed) {
  std::vector<Group> groups(participants);
  for (std::size_t i = 0; i < participants; ++i) groups[i] = static_cast<Group>(i % kGroups);
  sim::Rng rng(sim::derive_seed(seed, 0, kAssignment));
  for (std::size_t i = participants; i > 1; --i) {  // Fisher-Yates
    std::swap(groups[i - 1], groups[rng.below(i)]);
  }
  return groups;
}

InstructionPolicy train_study_policy(const RobotModel& robot, const StudyConfig& config) {
  sim::SimOptions options;
  options.demos = config.demos;
  options.cycles = config.demo_cycles;
  options.seed = config.demo_seed;
  const sim::SimulatedDataset ds = sim::simulate_truck_loading(robot, options);
  std::vector<Demonstration> demos;
  for (const auto& d : ds.demos) demos.push_back(d.demo);
  return train_policy(robot, demos, PolicyParams{});
}

StudyResult run_study(const RobotModel& robot, const InstructionPolicy& policy,
                      const StudyConfig& config,
                      const std::function<void(std::size_t, std::size_t)>& progress) {
  if (config.participants == 0) throw std::invalid_argument("the study needs participants");
  if (config.cycles == 0) throw std::invalid_argument("the study needs at least one cycle");
  if (policy.object_names.size() != 2) {
    throw std::invalid_argument("the truck-loading study needs a policy with objects pile, truck");
  }
  StudyResult result;
  result.config = config;
  const std::vector<Group> groups = assign_groups(config.participants, config.seed);
  Instructor instructor(policy, robot, config.pattern);
  sim::ExcavatorPlant plant(robot, config.pattern, config.plant);
  double clock = 0.0;
  for (std::size_t i = 0; i < config.participants; ++i) {
    ParticipantResult p;
    p.id = i + 1;
    p.group = groups[i];
    sim::Rng profile_rng(sim::derive_seed(config.seed, i, kProfile));
    p.profile = sim::draw_profile(config.novice, profile_rng);
    sim::Novice novice(robot, config.pattern, p.profile,
                       sim::derive_seed(config.seed, i, kBehaviour));
    sim::Rng sensor(sim::derive_seed(config.seed, i, kSensor));
    p.beliefs_before = novice.correct_beliefs();

    auto record = [&](const Session& s, bool retention) {
      for (std::size_t c = 0; c < s.cycles.size(); ++c) {
        CycleRow row;
        row.participant = p.id;
        row.group = p.group;
        row.retention = retention;
        row.cycle = c + 1;
        row.metrics = s.cycles[c];
        row.timestamp = clock + s.cycles[c].end;
        result.cycles.push_back(row);
      }
      clock += s.duration;
      result.simulated_time += s.duration;
      result.samples += s.samples;
    };

    novice.begin_session(false);
    const Session training =
        run_session(robot, instructor, plant, novice,
                    draw_task(robot, sim::derive_seed(config.seed, i, kTrainingTask)),
                    display_of(p.group), config.cycles, config, sensor);
    p.training = session_metrics(training.cycles);
    p.beliefs_after = novice.correct_beliefs();
    if (training.samples > 0) {
      p.region_fraction =
          static_cast<double>(training.in_region) / static_cast<double>(training.samples);
      p.match_fraction =
          static_cast<double>(training.matching) / static_cast<double>(training.samples);
    }
    record(training, false);
    if (config.retention_cycles > 0) {
      novice.begin_session(true);
      const Session retention =
          run_session(robot, instructor, plant, novice,
                      draw_task(robot, sim::derive_seed(config.seed, i, kRetentionTask)),
                      sim::Display::kNone, config.retention_cycles, config, sensor);
      p.retention = session_metrics(retention.cycles);
      record(retention, true);
    }
    result.participants.push_back(p);
    if (progress) progress(i + 1, config.participants);
  }
  return result;
}

}  // namespace coteach::study
