#pragma once
// A simulated novice working the simulated excavator live, one sample at a time, looking at an
// instruction screen fed from outside (the policy server's instructions over DDS, in the
// simulator node). The same novice model, plant and cycle metrics as the simulated study
// (study.hpp), without the in-process Instructor. Pure C++; one thread.
#include <cstdint>
#include <vector>

#include "coteach/core/primitive.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/sim/novice.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/random.hpp"
#include "coteach/study/metrics.hpp"
#include "coteach/study/study.hpp"

namespace coteach::study {

class LiveOperator {
 public:
  /// A novice drawn from config.novice with seed; its screen is display. The robot must be the
  /// excavator (sim::Novice's requirement).
  LiveOperator(const RobotModel& robot, const StudyConfig& config, sim::Display display,
               std::uint64_t seed);

  /// A new session on task (a fresh truck placement; draw_task gives the study's distribution).
  void begin(const sim::TruckTask& task);
  /// What the screen shows from now on: the instructed deflection per pattern axis in [-1, 1]
  /// (bars: as they are; circles: judged against the novice's current sticks); empty = nothing.
  void show(const std::vector<double>& instructed);
  /// One sample: the novice acts, the plant moves. Returns what happened to the load.
  sim::PlantEvent step();
  /// The instruction that answered the last sample: the operator's debounced primitive and the
  /// erroneous flag, for the cycle metrics (actions and erroneous actions per cycle).
  void answer(PrimitiveCode current, bool erroneous);

  const sim::ExcavatorPlant& plant() const { return plant_; }
  const std::vector<double>& deflection() const { return held_; }
  /// Joint velocities a sensor reports [rad/s]: the plant's plus config.velocity_noise.
  const std::vector<double>& measured_velocity() const { return measured_; }
  /// Cycles of this session so far (the last one only once it ended with a dump or timed out).
  std::vector<CycleMetrics> cycles() const;
  std::size_t dumps() const { return dumps_; }
  std::size_t spills() const { return spills_; }

 private:
  const RobotModel& robot_;
  StudyConfig config_;
  sim::Display display_;
  sim::ExcavatorPlant plant_;
  sim::Novice novice_;
  sim::Rng sensor_;
  sim::Screen screen_;
  std::vector<double> instructed_;
  std::vector<double> held_;
  std::vector<double> measured_;
  std::vector<SampleRecord> records_;
  std::size_t dumps_ = 0, spills_ = 0;
};

}  // namespace coteach::study
