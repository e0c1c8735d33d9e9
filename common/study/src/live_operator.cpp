#include "coteach/study/live_operator.hpp"

namespace coteach::study {
namespace {

sim::NoviceProfile profile_for(const StudyConfig& config, std::uint64_t seed) {
  sim::Rng rng(sim::derive_seed(seed, 0, 1));
  return sim::draw_profile(config.novice, rng);
}

}  // namespace

LiveOperator::LiveOperator(const RobotModel& robot, const StudyConfig& config,
                           sim::Display display, std::uint64_t seed)
    : robot_(robot),
      config_(config),
      display_(display),
      plant_(robot, config.pattern, config.plant),
      novice_(robot, config.pattern, profile_for(config, seed), sim::derive_seed(seed, 0, 2)),
      sensor_(sim::derive_seed(seed, 0, 5)),
      measured_(robot.dof(), 0.0) {
  screen_.display = display;
}

void LiveOperator::begin(const sim::TruckTask& task) {
  plant_.reset(task);
  novice_.begin_session(false);
  records_.clear();
  instructed_.clear();
  held_.assign(plant_.pattern().axes.size(), 0.0);
  dumps_ = spills_ = 0;
}

void LiveOperator::show(const std::vector<double>& instructed) { instructed_ = instructed; }

sim::PlantEvent LiveOperator::step() {
  screen_.bars.clear();
  screen_.circles.clear();
  if (instructed_.size() == held_.size()) {
    if (display_ == sim::Display::kBars) {
      screen_.bars = instructed_;
    } else if (display_ == sim::Display::kCircles) {
      screen_.circles =
          sim::circle_states(plant_.pattern(), instructed_, held_.data(), config_.dead_zone);
    }
  }
  held_ = novice_.act(plant_, screen_);
  const sim::PlantEvent event = plant_.step(held_.data());
  for (std::size_t j = 0; j < robot_.dof(); ++j) {
    measured_[j] = plant_.velocity()[static_cast<Eigen::Index>(j)] +
                   config_.velocity_noise * sensor_.normal();
  }
  SampleRecord r;
  r.time = plant_.time();
  r.current = records_.empty() ? stationary_primitive(robot_.dof()) : records_.back().current;
  r.event = event;
  if (event == sim::PlantEvent::kDump || event == sim::PlantEvent::kSpill) {
    r.release_height = plant_.monitor().last_dump_height();
  }
  records_.push_back(r);
  if (event == sim::PlantEvent::kDump) {
    ++dumps_;
    novice_.cycle_done(r.release_height);
  } else if (event == sim::PlantEvent::kSpill) {
    ++spills_;
  }
  return event;
}

void LiveOperator::answer(PrimitiveCode current, bool erroneous) {
  if (records_.empty()) return;
  records_.back().current = current;
  records_.back().erroneous = erroneous;
}

std::vector<CycleMetrics> LiveOperator::cycles() const {
  return cycle_metrics(records_, config_.max_cycle_time);
}

}  // namespace coteach::study
