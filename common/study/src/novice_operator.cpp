#include "coteach/study/novice_operator.hpp"

#include <cstdarg>
#include <cstdio>
#include <stdexcept>

#include "coteach/core/primitive.hpp"
#include "coteach/sim/random.hpp"

namespace coteach::study {
namespace {

sim::Note note(bool warning, const char* format, ...) {
  char text[256];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return {warning, text};
}

}  // namespace

NoviceOperator::NoviceOperator(const RobotModel& robot, const StudyConfig& config,
                               sim::Display display, std::uint64_t seed, std::size_t cycles,
                               std::size_t sessions)
    : robot_(robot),
      config_(config),
      op_(robot, config, display, seed),
      seed_(seed),
      cycles_(cycles),
      sessions_(sessions) {}

std::optional<sim::Episode> NoviceOperator::begin() {
  if (sessions_ != 0 && session_ >= sessions_) return std::nullopt;
  const sim::TruckTask task =
      draw_task(robot_, sim::derive_seed(seed_, static_cast<std::uint64_t>(session_), 3));
  ++session_;
  op_.begin(task);
  op_.show({});
  over_ = false;
  cycle_start_ = 0.0;
  dumps_ = 0;
  last_sequence_ = 0;
  return sim::Episode{"novice session " + std::to_string(session_), "", task.objects()};
}

void NoviceOperator::read(const sim::InstructionInput& ins, sim::OperatorSample& s) {
  ++totals_.instructions;
  totals_.policy_version = ins.policy_version;
  if (!ins.ok) {
    op_.show({});
    return;
  }
  // The one answering the last sample also goes into the cycle metrics.
  if (totals_.samples > 0 && ins.source_sequence == last_sequence_) {
    try {
      op_.answer(primitive_from_string(ins.current_primitive, robot_.dof()), ins.erroneous);
      ++totals_.answered;
    } catch (const std::invalid_argument&) {
      s.counted.push_back("instructions_malformed");
    }
  }
  op_.show(ins.sticks);
}

std::optional<sim::OperatorSample> NoviceOperator::step(const sim::OperatorInput& input) {
  if (over_) return std::nullopt;
  sim::OperatorSample s;
  // The screen shows the newest instruction.
  for (const sim::InstructionInput& ins : input.instructions) read(ins, s);
  const sim::PlantEvent event = op_.step();
  const sim::ExcavatorPlant& plant = op_.plant();
  s.stamp = time_offset_ + plant.time();
  s.position = plant.position();
  s.velocity = Eigen::Map<const Eigen::VectorXd>(
      op_.measured_velocity().data(), static_cast<Eigen::Index>(op_.measured_velocity().size()));
  s.pose = plant.pose();
  s.sticks = op_.deflection();
  last_sequence_ = input.sequence;
  ++totals_.samples;
  if (event == sim::PlantEvent::kDump) {
    ++dumps_;
    s.counted.push_back("dumps");
    cycle_start_ = plant.time();
    s.notes.push_back(note(false, "session %zu: cycle %zu done at %.1f s, dump %.3f m above the bed",
                           session_, dumps_, plant.time(), plant.monitor().last_dump_height()));
    if (dumps_ >= cycles_) end_session(s, false);
  } else if (event == sim::PlantEvent::kSpill) {
    s.counted.push_back("spills");
  } else if (plant.time() - cycle_start_ >= config_.max_cycle_time - 1e-9) {
    s.notes.push_back(note(true, "session %zu: cycle %zu timed out after %.0f s", session_,
                           dumps_ + 1, config_.max_cycle_time));
    end_session(s, true);
  }
  return s;
}

void NoviceOperator::end_session(sim::OperatorSample& s, bool timed_out) {
  over_ = true;
  for (const auto& c : op_.cycles()) all_.push_back(c);
  totals_.simulated += op_.plant().time();
  time_offset_ += op_.plant().time() + 1.0 / robot_.sample_rate;
  totals_.sessions = session_;
  totals_.metrics = session_metrics(all_);
  s.session_done = true;
  s.notes.push_back(note(false, "session %zu done: %zu of %zu cycles completed%s", session_,
                         totals_.metrics.completed, totals_.metrics.cycles,
                         timed_out ? " (timed out)" : ""));
}

}  // namespace coteach::study
