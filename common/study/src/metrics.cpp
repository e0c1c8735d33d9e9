#include "coteach/study/metrics.hpp"

#include <cmath>

namespace coteach::study {

std::vector<CycleMetrics> cycle_metrics(std::span<const SampleRecord> samples,
                                        double max_cycle_time) {
  std::vector<CycleMetrics> out;
  CycleMetrics cycle;
  bool was_erroneous = false;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const SampleRecord& s = samples[i];
    // The first sample sets the operator's initial primitive; that is not an executed change.
    if (i > 0 && s.current != samples[i - 1].current) ++cycle.primitives;
    if (s.erroneous && !was_erroneous) ++cycle.erroneous;
    was_erroneous = s.erroneous;
    if (s.event == sim::PlantEvent::kSpill) ++cycle.spills;
    if (s.event == sim::PlantEvent::kDump) {
      cycle.end = s.time;
      cycle.cycle_time = cycle.end - cycle.start;
      cycle.dump_height = s.release_height;
      cycle.completed = true;
      out.push_back(cycle);
      cycle = CycleMetrics{};
      cycle.start = s.time;
    } else if (i + 1 == samples.size() && s.time - cycle.start >= max_cycle_time - 1e-9) {
      cycle.end = s.time;
      cycle.cycle_time = cycle.end - cycle.start;
      out.push_back(cycle);
    }
  }
  return out;
}

SessionMetrics session_metrics(std::span<const CycleMetrics> cycles) {
  SessionMetrics m;
  double height = 0.0;
  for (const CycleMetrics& c : cycles) {
    m.cycle_time += c.cycle_time;
    m.primitives += static_cast<double>(c.primitives);
    m.erroneous += static_cast<double>(c.erroneous);
    m.spills += c.spills;
    if (c.completed) {
      height += c.dump_height;
      ++m.completed;
    }
  }
  m.cycles = cycles.size();
  if (m.cycles > 0) {
    const double n = static_cast<double>(m.cycles);
    m.cycle_time /= n;
    m.primitives /= n;
    m.erroneous /= n;
  }
  if (m.completed > 0) m.dump_height = height / static_cast<double>(m.completed);
  return m;
}

}  // namespace coteach::study
