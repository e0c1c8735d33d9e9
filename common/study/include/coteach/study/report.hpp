#pragma once
// Statistics over the study's participants and the text of its outputs (CSV, Markdown report,
// gnuplot script). Pure functions of a StudyResult: the same result gives the same bytes.
#include <array>
#include <string>
#include <vector>

#include "coteach/study/stats.hpp"
#include "coteach/study/study.hpp"

namespace coteach::study {

enum class Metric { kCycleTime, kPrimitives, kErroneous, kDumpHeight };
inline constexpr std::array<Metric, 4> kMetrics = {Metric::kCycleTime, Metric::kPrimitives,
                                                   Metric::kErroneous, Metric::kDumpHeight};
const char* metric_key(Metric m);    ///< CSV column: cycle_time, primitives, erroneous, dump_height
const char* metric_title(Metric m);  ///< e.g. "Cycle time [s]"
double metric_value(const SessionMetrics& s, Metric m);

struct PairwiseResult {
  Group a = Group::kNone;
  Group b = Group::kNone;
  WelchResult welch;
  double welch_holm = 1.0;  ///< Holm-adjusted over the three pairs
  MannWhitneyResult mann_whitney;
  double mann_whitney_holm = 1.0;
};

struct MetricAnalysis {
  Metric metric = Metric::kCycleTime;
  bool retention = false;                ///< retention session (all unguided) rather than training
  std::array<Summary, kGroups> summary;  ///< per group, in Group order
  bool tested = false;                   ///< every group had at least 2 values
  AnovaResult anova;
  KruskalResult kruskal;
  std::array<PairwiseResult, 3> pairs;  ///< none-circles, none-bars, circles-bars
};

/// Training metrics, then (when the study ran one) retention metrics. Participants without a
/// value (dump height when no cycle completed) are left out of that metric.
std::vector<MetricAnalysis> analyze(const StudyResult& result);

/// One row per participant (header row first).
std::string participants_csv(const StudyResult& result);
/// One row per participant and cycle, `timestamp` [s] first (monotonic study clock).
std::string cycles_csv(const StudyResult& result);

/// Where the policy and the configuration came from, for the report.
struct ReportContext {
  std::string robot;   ///< robot name
  std::string policy;  ///< e.g. "trained in process from 6 scripted expert demos (seed 1)"
  std::string config;  ///< config file, or "built-in defaults"
  std::size_t subgoals = 0;
  std::size_t primitives = 0;
};

std::string report_markdown(const StudyResult& result, const std::vector<MetricAnalysis>& analysis,
                            const ReportContext& context);

/// gnuplot script: box plots of the four metrics by group from the participants CSV, written as
/// a PNG to png_path.
std::string gnuplot_script(const std::string& csv_path, const std::string& png_path,
                           bool retention);

}  // namespace coteach::study
