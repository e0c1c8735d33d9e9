#pragma once
// Per-cycle metrics of a truck-loading session (docs/study.md, "Definitions").
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "coteach/core/primitive.hpp"
#include "coteach/sim/plant.hpp"

namespace coteach::study {

/// One 25 Hz sample of a session as the metrics see it.
struct SampleRecord {
  double time = 0.0;          ///< [s] since the session started (first sample: one period)
  PrimitiveCode current = 0;  ///< Instruction::current (operator's debounced primitive)
  bool erroneous = false;     ///< Instruction::erroneous
  sim::PlantEvent event = sim::PlantEvent::kNone;
  double release_height = 0.0;  ///< [m] tool height above the bed at a kDump / kSpill
};

struct CycleMetrics {
  double start = 0.0;          ///< [s] session time the cycle began
  double end = 0.0;            ///< [s] session time of its dump (or of the timeout)
  double cycle_time = 0.0;     ///< [s] end - start
  std::size_t primitives = 0;  ///< changes of the operator's primitive within (start, end]
  std::size_t erroneous = 0;   ///< rising edges of the erroneous flag within (start, end]
  std::size_t spills = 0;      ///< loads released anywhere but over the truck bed
  double dump_height = std::numeric_limits<double>::quiet_NaN();  ///< [m]; NaN if timed out
  bool completed = false;  ///< ended with a dump (false: timed out)
};

/// Splits a session at its dumps: cycle 1 runs from the session start (time 0) to the first
/// dump, cycle k from dump k-1 to dump k. Samples after the last dump form a timed-out cycle when
/// they reach max_cycle_time [s] (the session was stopped there), otherwise they are ignored.
std::vector<CycleMetrics> cycle_metrics(std::span<const SampleRecord> samples,
                                        double max_cycle_time);

/// Per-session means over cycles: cycle time, primitives and erroneous actions over all cycles
/// (timed-out cycles count with their capped time), dump height over completed cycles (NaN when
/// none completed).
struct SessionMetrics {
  double cycle_time = 0.0;
  double primitives = 0.0;
  double erroneous = 0.0;
  double dump_height = std::numeric_limits<double>::quiet_NaN();
  std::size_t cycles = 0;
  std::size_t completed = 0;
  std::size_t spills = 0;
};
SessionMetrics session_metrics(std::span<const CycleMetrics> cycles);

}  // namespace coteach::study
