#pragma once
// The text `coteach report` writes, made from report_data.hpp: gnuplot scripts and their data
// files, the dot graph of Pi and the self-contained HTML page. Pure functions of their inputs
// (locale-independent numbers, fixed orders), so the same inputs give the same bytes. Running
// the programs and writing the files is report_command.cpp's.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "coteach/core/evaluation.hpp"
#include "coteach/core/policy.hpp"
#include "report_data.hpp"

namespace coteach::report {

/// One figure: the file it draws (in the figures directory), the program that draws it from
/// `script` (run in that directory) and the data files the script reads.
struct FigureJob {
  std::string output;       ///< "demo_000.png"
  std::string program;      ///< "gnuplot" or "dot"
  std::string script_name;  ///< "demo_000.gp"
  std::string script;
  std::vector<std::pair<std::string, std::string>> data;  ///< file name, text
};

/// Positions (top) and velocities (bottom) over time, the background coloured by the segment
/// primitive (the colours of primitive_colour, keyed in the primitives table).
FigureJob trajectory_figure(const std::string& stem, const Demonstration& demo,
                            const TrajectoryPlot& plot, const InstructionPolicy& policy,
                            const RobotModel& robot, const std::string& title);

/// Histogram, the three weighted class Gaussians, their sum and the decision boundaries;
/// words: the joint's operator words (positive, negative) for the legend.
FigureJob histogram_figure(const std::string& stem, const JointHistogram& h,
                           const std::array<std::string, 2>& words, double eta);

/// One panel per object in its own frame: segment starts coloured by subgoal, subgoal means
/// and 2-sigma ellipses, the object at the origin, the robot base and the other objects of
/// each demo. vertical = 1: top view (x, y); 2: side view (x, z).
FigureJob taskspace_figure(const std::string& stem, const std::vector<ObjectView>& views,
                           const InstructionPolicy& policy, int vertical);

/// The subgoal transition graph Pi (observed edges, width by probability), clustered by object.
FigureJob transition_graph_figure(const std::string& stem, const InstructionPolicy& policy,
                                  const std::vector<GraphEdge>& edges);

struct FigureRef {
  std::string file;  ///< relative to report.html, e.g. "figures/demo_000.png"
  std::string caption;
};

/// Everything the page shows besides the figures' pixels.
struct ReportPage {
  std::string manifest, policy_file;    ///< as given on the command line
  std::optional<std::string> heldout;   ///< --heldout as given
  std::string policy_hash;              ///< content hash of the policy file
  const InstructionPolicy* policy = nullptr;
  const RobotModel* robot = nullptr;
  std::size_t demos = 0, samples = 0, segments = 0;  ///< of MANIFEST, segmented by the policy
  std::vector<FigureRef> trajectories;  ///< one per demo
  FigureRef closeup;                    ///< first 30 s of one demo, every sample
  std::vector<FigureRef> histograms;    ///< one per joint
  std::vector<JointHistogram> histogram_data;  ///< parallel to histograms
  FigureRef top, side, graph;
  std::vector<std::size_t> assigned;    ///< per subgoal: segment starts of MANIFEST in it
  std::optional<EvaluationResult> evaluation;
  std::size_t heldout_demos = 0;
};

/// The page: every section (overview, trajectories, closeup, histograms, taskspace,
/// transitions, primitives, subgoals, evaluation), figures by relative path, inline CSS, no
/// script, no external reference.
std::string report_html(const ReportPage& page);

/// Text safe inside HTML elements and attribute values.
std::string html_escape(const std::string& s);

/// Shortest text that reads back as the same double ("0.1", "-2.5e-07"): data files.
std::string data_number(double v);

}  // namespace coteach::report
