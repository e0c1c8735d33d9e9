#include "report_command.hpp"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "coteach/core/inference.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/text_file.hpp"
#include "display_view.hpp"
#include "progress.hpp"
#include "report_data.hpp"
#include "report_render.hpp"
#include "subprocess.hpp"
#include "validators.hpp"

namespace coteach::cli {
namespace fs = std::filesystem;
using report::FigureJob;
using report::FigureRef;

namespace {

constexpr double kCloseupWindow = 30.0;   ///< [s] the full-resolution figure
constexpr std::size_t kMaxPoints = 2500;  ///< samples drawn per overview figure at most
const char* const kFigures = "figures";   ///< DIR/figures

/// Throws std::runtime_error naming the program and its Debian package when it is not on PATH.
void require_program(const std::string& name, const std::string& package) {
  const char* env = std::getenv("PATH");
  const std::string path = env ? env : "";
  std::size_t begin = 0;
  while (begin <= path.size()) {
    const std::size_t end = std::min(path.find(':', begin), path.size());
    const std::string dir = end > begin ? path.substr(begin, end - begin) : ".";
    const std::string file = dir + "/" + name;
    struct stat st {};
    if (stat(file.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(file.c_str(), X_OK) == 0) {
      return;
    }
    begin = end + 1;
  }
  throw std::runtime_error(name + " not found on PATH (Debian: apt-get install " + package +
                           "); coteach report draws its figures with it");
}

/// The demo's objects in the policy's order, or an error naming the manifest entry.
std::vector<TaskObject> policy_objects(const io::Dataset& ds, std::size_t d,
                                       const InstructionPolicy& policy) {
  std::string missing;
  auto objects = objects_in_policy_order(policy, ds.demos[d].objects, &missing);
  if (!objects) {
    throw io::InputError(ds.manifest.path.string(), ds.manifest.demos[d].line,
                         "demos[" + std::to_string(d) + "].objects",
                         "the policy needs object '" + missing +
                             "', which this demo does not name");
  }
  return std::move(*objects);
}

/// The dataset with its demos' objects in the policy's order.
std::vector<Demonstration> demos_for_policy(const io::Dataset& ds,
                                            const InstructionPolicy& policy) {
  std::vector<Demonstration> demos = ds.demos;
  for (std::size_t d = 0; d < demos.size(); ++d) demos[d].objects = policy_objects(ds, d, policy);
  return demos;
}

std::string index_name(const std::string& prefix, std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s_%03zu", prefix.c_str(), i);
  return buf;
}

struct Inputs {
  io::Dataset ds;
  InstructionPolicy policy;
  std::string hash;
  std::vector<Demonstration> demos;  ///< objects in the policy's order
  std::vector<std::vector<Segment>> segments;
};

/// The trajectory, close-up and histogram figures, with their places on the page.
void demo_figures(const Inputs& in, std::vector<FigureJob>& jobs, report::ReportPage& page) {
  const RobotModel& robot = in.ds.robot;
  for (std::size_t d = 0; d < in.demos.size(); ++d) {
    const Demonstration& demo = in.demos[d];
    const auto plot = report::trajectory_plot(demo, in.segments[d], in.policy, demo.time.front(),
                                              demo.time.back(), kMaxPoints);
    std::string title = demo.name + ": " + display::fixed(plot.t_end - plot.t_begin, 1) +
                        " s, " + std::to_string(plot.segments) + " segments";
    if (plot.stride > 1) title += ", every " + std::to_string(plot.stride) + "th sample drawn";
    jobs.push_back(report::trajectory_figure(index_name("trajectory", d), demo, plot, in.policy,
                                             robot, title));
    page.trajectories.push_back({std::string(kFigures) + "/" + jobs.back().output, title});
  }
  const Demonstration& first = in.demos.front();
  const auto close = report::trajectory_plot(first, in.segments.front(), in.policy,
                                             first.time.front(),
                                             first.time.front() + kCloseupWindow, SIZE_MAX);
  const std::string title = first.name + ": the first " +
                            display::fixed(close.t_end - close.t_begin, 1) + " s, all " +
                            std::to_string(close.rows.size()) + " samples, " +
                            std::to_string(close.segments) + " segments";
  jobs.push_back(report::trajectory_figure("closeup", first, close, in.policy, robot, title));
  page.closeup = {std::string(kFigures) + "/closeup.png", title};
  const auto words = report::joint_words(robot);
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    page.histogram_data.push_back(report::joint_histogram(in.policy.segmentation, j,
                                                          robot.joints[j].name, in.demos));
    const report::JointHistogram& h = page.histogram_data.back();
    jobs.push_back(report::histogram_figure(index_name("histogram", j), h, words[j],
                                            in.policy.segmentation.params.eta));
    std::string caption = h.joint + ": velocity histogram and class Gaussians";
    if (h.outside > 0) caption += " (" + std::to_string(h.outside) + " samples outside the range)";
    page.histograms.push_back({std::string(kFigures) + "/" + jobs.back().output, caption});
  }
}

/// The task-space views and the transition graph.
void policy_figures(const Inputs& in, std::vector<FigureJob>& jobs, report::ReportPage& page) {
  const auto views = report::object_views(in.policy, in.demos, in.segments);
  page.assigned.assign(in.policy.subgoal_count(), 0);
  for (const auto& v : views) {
    for (const auto& p : v.points) ++page.assigned[p.subgoal];
  }
  jobs.push_back(report::taskspace_figure("taskspace_top", views, in.policy, 1));
  page.top = {std::string(kFigures) + "/" + jobs.back().output,
              "Top view (x, y) of each object's frame: segment starts by subgoal, subgoal means "
              "and 2-sigma ellipses"};
  jobs.push_back(report::taskspace_figure("taskspace_side", views, in.policy, 2));
  page.side = {std::string(kFigures) + "/" + jobs.back().output,
               "Side view (x, z) of each object's frame"};
  jobs.push_back(report::transition_graph_figure("transitions", in.policy,
                                                 report::subgoal_graph_edges(in.policy)));
  page.graph = {std::string(kFigures) + "/" + jobs.back().output,
                "Subgoal transition graph: edge width and label = smoothed probability"};
}

/// Writes the jobs' scripts and data into dir, runs their programs and checks their outputs.
void draw(const fs::path& dir, const std::vector<FigureJob>& jobs, ProgressLine& progress) {
  for (const FigureJob& job : jobs) {
    for (const auto& [name, text] : job.data) io::write_file_atomic(dir / name, text);
    io::write_file_atomic(dir / job.script_name, job.script);
    if (job.program == "dot") {
      run_program_checked({"dot", "-Tsvg", job.script_name, "-o", job.output}, dir, "graphviz");
    } else {
      run_program_checked({"gnuplot", job.script_name}, dir, "gnuplot-nox");
    }
    std::error_code ec;
    if (!fs::is_regular_file(dir / job.output, ec) || fs::file_size(dir / job.output, ec) == 0) {
      throw std::runtime_error(job.program + " wrote no image " + (dir / job.output).string());
    }
    progress.step("figure " + job.output);
  }
}

/// Puts the complete new figures directory in place of DIR/figures in one step (the old one is
/// swapped out with renameat2(RENAME_EXCHANGE) and removed), so a reader never sees a mix.
void install_figures(const fs::path& fresh, const fs::path& target) {
  std::error_code ec;
  if (!fs::exists(target, ec)) {
    fs::rename(fresh, target);
    return;
  }
  if (renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
    throw std::runtime_error("cannot replace " + target.string() + ": " + std::strerror(errno));
  }
  fs::remove_all(fresh);  // now the old figures
}

/// Refuses an --out whose report.html or figures/ cannot be replaced, or would replace an input.
void check_output(const fs::path& dir) {
  std::error_code ec;
  for (const fs::path& p : {dir, dir / kFigures}) {
    if (fs::exists(p, ec) && !fs::is_directory(p, ec)) {
      throw io::InputError("command line", 0, "--out",
                           "'" + io::excerpt(p.string(), 256) + "' is not a directory");
    }
  }
  io::refuse_overwriting_input(dir / "report.html", "--out");
  if (fs::is_directory(dir / kFigures, ec)) {
    for (const auto& entry : fs::directory_iterator(dir / kFigures)) {
      io::refuse_overwriting_input(entry.path(), "--out");  // DIR/figures is replaced
    }
  }
}

}  // namespace

ReportCommand::ReportCommand(CLI::App& app) {
  cmd_ = app.add_subcommand("report",
                            "draw what the policy learned from a dataset: DIR/report.html with "
                            "figures (gnuplot, graphviz dot; docs/report.md)");
  cmd_->add_option("manifest", manifest_, "dataset manifest (usually the training data)")
      ->required()
      ->check(regular_file());
  cmd_->add_option("policy", policy_, "policy file")->required()->check(regular_file());
  cmd_->add_option("--out", out_, "output directory: report.html and figures/ (created)")
      ->required()
      ->check(non_empty());
  cmd_->add_option("--heldout", heldout_,
                   "held-out dataset manifest: adds the next-primitive accuracy of "
                   "`coteach evaluate`")
      ->check(regular_file());
}

bool ReportCommand::selected() const { return cmd_->parsed(); }

int ReportCommand::run() {
  require_program("gnuplot", "gnuplot-nox");
  require_program("dot", "graphviz");
  Inputs in;
  in.ds = io::load_dataset(manifest_);
  const std::string text = io::read_text_file(policy_, io::InputKind::kPolicy);
  in.policy = io::parse_policy(text, policy_, &in.ds.robot, &in.hash);
  in.demos = demos_for_policy(in.ds, in.policy);
  report::ReportPage page;
  page.manifest = manifest_;
  page.policy_file = policy_;
  page.policy_hash = in.hash;
  page.policy = &in.policy;
  page.robot = &in.ds.robot;
  std::optional<std::vector<Demonstration>> heldout;
  std::optional<io::Dataset> held;
  if (!heldout_.empty()) {
    held = io::load_dataset(heldout_);
    (void)io::parse_policy(text, policy_, &held->robot);  // the policy must fit its robot too
    heldout = demos_for_policy(*held, in.policy);
  }
  const fs::path dir(out_);
  check_output(dir);
  std::error_code ec;
  for (std::size_t d = 0; d < in.demos.size(); ++d) {
    in.segments.push_back(segment_demo(in.policy.segmentation, in.demos[d], d));
    page.samples += in.demos[d].size();
    page.segments += in.segments.back().size();
  }
  page.demos = in.demos.size();
  std::vector<FigureJob> jobs;
  demo_figures(in, jobs, page);
  policy_figures(in, jobs, page);
  ProgressLine progress("report", jobs.size() + (heldout ? 2 : 1));
  if (heldout) {
    page.evaluation = evaluate_next_primitive(in.policy, held->robot, *heldout);
    page.heldout = heldout_;
    page.heldout_demos = heldout->size();
    progress.step("held-out evaluation");
  }
  fs::create_directories(dir);
  const fs::path tmp = dir / (".figures.tmp." + std::to_string(getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directory(tmp);
  try {
    draw(tmp, jobs, progress);
    install_figures(tmp, dir / kFigures);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  io::write_file_atomic(dir / "report.html", report::report_html(page));
  progress.step("report.html");
  std::cout << "report written to " << (dir / "report.html").string() << " (" << jobs.size()
            << " figures in " << (dir / kFigures).string() << ")\n";
  return 0;
}

}  // namespace coteach::cli
