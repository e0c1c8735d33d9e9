#pragma once
// The simulator node's novice operator (coteach/sim/operators.hpp): a simulated novice loading
// the truck live (LiveOperator), looking at the instructions it receives. It lives here rather
// than in coteach_sim because it needs the study's novice model and cycle metrics. Each session
// is an episode of `cycles` truck-loading cycles on a new truck placement; a cycle without a
// dump within the study's max_cycle_time ends the session early. Pure C++; one thread.
#include <cstdint>
#include <optional>
#include <vector>

#include "coteach/sim/operators.hpp"
#include "coteach/study/live_operator.hpp"
#include "coteach/study/metrics.hpp"
#include "coteach/study/study.hpp"

namespace coteach::study {

/// Totals over the sessions completed so far.
struct NoviceTotals {
  std::size_t sessions = 0;
  SessionMetrics metrics;           ///< over all cycles of those sessions
  std::uint64_t policy_version = 0; ///< of the newest instruction
  std::uint64_t instructions = 0;   ///< received
  std::uint64_t answered = 0;       ///< instructions that answered the sample before them
  std::uint64_t samples = 0;
  double simulated = 0.0;           ///< [s] simulated time
};

class NoviceOperator : public sim::Operator {
 public:
  /// sessions: how many, then begin() gives nothing; 0 = without end.
  NoviceOperator(const RobotModel& robot, const StudyConfig& config, sim::Display display,
                 std::uint64_t seed, std::size_t cycles, std::size_t sessions);
  std::optional<sim::Episode> begin() override;
  std::optional<sim::OperatorSample> step(const sim::OperatorInput& input) override;

  /// Updated with the last sample of each session (OperatorSample::session_done).
  const NoviceTotals& totals() const { return totals_; }

 private:
  void read(const sim::InstructionInput& ins, sim::OperatorSample& s);
  void end_session(sim::OperatorSample& s, bool timed_out);

  const RobotModel& robot_;
  StudyConfig config_;
  LiveOperator op_;
  std::uint64_t seed_;
  std::size_t cycles_, sessions_;
  std::size_t session_ = 0;         ///< sessions begun
  bool over_ = true;                ///< the current session has ended
  double cycle_start_ = 0.0;        ///< [s] plant time
  std::size_t dumps_ = 0;
  std::uint64_t last_sequence_ = 0;
  double time_offset_ = 0.0;        ///< [s]
  std::vector<CycleMetrics> all_;
  NoviceTotals totals_;
};

}  // namespace coteach::study
