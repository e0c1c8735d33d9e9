// What `coteach report` draws, without gnuplot, dot or a browser (services/cli/report_data.hpp,
// report_render.hpp): decision boundaries against the closed form, histogram normalisation,
// trajectory windows, ellipses, subgoal assignment, graph edges, operator words and the page.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "coteach/core/policy.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "report_data.hpp"
#include "report_render.hpp"

namespace coteach::report {
namespace {

const std::filesystem::path kRobots = std::filesystem::path(COTEACH_SOURCE_DIR) / "config/robots";

/// One joint: stationary N(0, sd^2) with weight w0, motions N(+-1, sd^2) with weight w1 each.
SegmentationModel one_joint_model(double eta, double sd, double w0, double w1) {
  SegmentationModel m;
  m.params.eta = eta;
  m.params.class_fit = ClassFit::kKMeans;
  JointClassModel j;
  j.classes = {Gaussian1d{1.0, sd * sd, w1}, Gaussian1d{0.0, sd * sd, w0},
               Gaussian1d{-1.0, sd * sd, w1}};
  m.joints.push_back(j);
  return m;
}

/// Posterior p(stationary | v) = eta between the stationary class and the positive one (equal
/// variances): v = 1/2 + sd^2 (ln(w0 / w1) - ln(eta / (1 - eta))).
double closed_form_boundary(double eta, double sd, double w0, double w1) {
  return 0.5 + sd * sd * (std::log(w0 / w1) - std::log(eta / (1.0 - eta)));
}

TEST(ReportData, DecisionBoundariesAreWherePosteriorCrossesEta) {
  for (double eta : {0.5, 0.9, 0.1}) {
    const SegmentationModel m = one_joint_model(eta, 0.1, 0.5, 0.25);
    const auto b = decision_boundaries(MotionClassifier(m), 0, -2.0, 2.0);
    ASSERT_EQ(b.size(), 2u) << "eta " << eta;
    const double v = closed_form_boundary(eta, 0.1, 0.5, 0.25);
    EXPECT_NEAR(b[0].velocity, -v, 1e-6) << "eta " << eta;
    EXPECT_NEAR(b[1].velocity, v, 1e-6) << "eta " << eta;
    EXPECT_EQ(b[0].below, Motion::kNegative);
    EXPECT_EQ(b[0].above, Motion::kStationary);
    EXPECT_EQ(b[1].below, Motion::kStationary);
    EXPECT_EQ(b[1].above, Motion::kPositive);
  }
  // A larger eta asks more of the stationary class: its region shrinks.
  const auto lo = decision_boundaries(MotionClassifier(one_joint_model(0.2, 0.1, 0.5, 0.25)), 0,
                                      -2.0, 2.0);
  const auto hi = decision_boundaries(MotionClassifier(one_joint_model(0.8, 0.1, 0.5, 0.25)), 0,
                                      -2.0, 2.0);
  EXPECT_GT(lo[1].velocity, hi[1].velocity);
}

TEST(ReportData, NoBoundaryInsideOneClass) {
  const SegmentationModel m = one_joint_model(0.5, 0.1, 0.5, 0.25);
  EXPECT_TRUE(decision_boundaries(MotionClassifier(m), 0, -0.2, 0.2).empty());
  EXPECT_TRUE(decision_boundaries(MotionClassifier(m), 0, 0.2, 0.2).empty());
}

Demonstration ramp_demo(std::size_t n, double rate) {
  Demonstration d;
  d.name = "ramp";
  d.position = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 1);
  d.velocity = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 1);
  d.pose = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 4);
  for (std::size_t i = 0; i < n; ++i) {
    d.time.push_back(static_cast<double>(i) / rate);
    // Alternating stationary noise and fast motion, so that the histogram has three bumps.
    const double phase = std::fmod(static_cast<double>(i), 300.0);
    d.velocity(static_cast<Eigen::Index>(i), 0) =
        (phase < 100 ? 1.0 : phase < 200 ? 0.0 : -1.0) + 0.05 * std::sin(0.7 * i);
  }
  return d;
}

TEST(ReportData, HistogramIsADensityWithTheModelsCurvesAndBoundaries) {
  const SegmentationModel m = one_joint_model(0.5, 0.1, 0.5, 0.25);
  const std::vector<Demonstration> demos = {ramp_demo(3000, 25.0)};
  const JointHistogram h = joint_histogram(m, 0, "boom", demos, 80);
  EXPECT_EQ(h.samples, 3000u);
  ASSERT_EQ(h.density.size(), 80u);
  double mass = 0.0;
  for (double d : h.density) mass += d * h.bin_width;
  EXPECT_NEAR(mass, double(h.samples - h.outside) / double(h.samples), 1e-12);
  EXPECT_LE(h.outside, 10u);  // at most the 0.2 % beyond the quantiles
  EXPECT_LE(h.lo, -1.0);
  EXPECT_GE(h.hi, 1.0);
  ASSERT_EQ(h.grid.size(), h.component[1].size());
  // The stationary curve peaks at v = 0 with w0 / sqrt(2 pi sd^2).
  double peak = 0.0;
  for (double c : h.component[1]) peak = std::max(peak, c);
  EXPECT_NEAR(peak, 0.5 / std::sqrt(2.0 * std::numbers::pi * 0.01), 0.05 * peak);
  ASSERT_EQ(h.boundaries.size(), 2u);
  EXPECT_NEAR(h.boundaries[1].velocity, closed_form_boundary(0.5, 0.1, 0.5, 0.25), 1e-6);
}

InstructionPolicy one_primitive_policy() {
  InstructionPolicy p;
  p.dof = 1;
  PrimitiveInfo info;
  const Motion up = Motion::kPositive;
  info.code = make_primitive(&up, 1);
  info.velocity_mean = Eigen::VectorXd::Constant(1, 0.42);
  info.velocity_variance = Eigen::VectorXd::Constant(1, 0.01);
  p.primitives.push_back(info);
  return p;
}

TEST(ReportData, TrajectoryWindowStrideAndBands) {
  const Demonstration d = ramp_demo(1000, 25.0);  // 0 .. 39.96 s
  const InstructionPolicy p = one_primitive_policy();
  std::vector<Segment> segs(2);
  segs[0].start_time = 0.0;
  segs[0].end_time = 20.0;
  segs[0].primitive = p.primitives[0].code;
  segs[1].start_time = 20.0;
  segs[1].end_time = 39.96;
  segs[1].primitive = stationary_primitive(1);  // not in the policy
  const TrajectoryPlot all = trajectory_plot(d, segs, p, 0.0, 1e9, 300);
  EXPECT_EQ(all.stride, 4u);
  EXPECT_EQ(all.rows.front(), 0u);
  EXPECT_EQ(all.rows.back(), 999u);  // the last sample is always drawn
  EXPECT_LE(all.rows.size(), 301u);
  ASSERT_EQ(all.bands.size(), 2u);
  EXPECT_EQ(all.bands[0].primitive, 0u);
  EXPECT_EQ(all.bands[1].primitive, kNone);
  const TrajectoryPlot close = trajectory_plot(d, segs, p, 0.0, 10.0, SIZE_MAX);
  EXPECT_EQ(close.stride, 1u);
  EXPECT_EQ(close.rows.size(), 251u);  // 0, 0.04, ..., 10.0 s: every sample
  ASSERT_EQ(close.bands.size(), 1u);
  EXPECT_DOUBLE_EQ(close.bands[0].end, 10.0);  // clipped to the window
}

TEST(ReportData, SigmaEllipseIsAtTwoMahalanobis) {
  Eigen::Matrix2d cov;
  cov << 0.04, 0.01, 0.01, 0.02;
  const Eigen::Vector2d mean(0.3, -0.1);
  const auto pts = sigma_ellipse(mean, cov, 2.0, 40);
  ASSERT_EQ(pts.size(), 41u);
  EXPECT_TRUE(pts.front().isApprox(pts.back()));
  const Eigen::Matrix2d inv = cov.inverse();
  for (const auto& q : pts) {
    const Eigen::Vector2d d = q - mean;
    EXPECT_NEAR(d.dot(inv * d), 4.0, 1e-9);
  }
}

InstructionPolicy two_object_policy() {
  InstructionPolicy p;
  p.object_names = {"pile", "truck"};
  p.params.dpmirl.pitch_weight = 0.1;
  auto subgoal = [](std::size_t object, ObjectState mean) {
    Subgoal g;
    g.object = object;
    g.mean = mean;
    g.covariance = Eigen::Matrix4d::Identity() * 1e-3;
    return g;
  };
  p.subgoals = {subgoal(0, {0.05, 0, 0, 3.1}), subgoal(0, {-0.05, 0, 0, 0}),
                subgoal(1, {0, 0, 0.1, 0})};
  return p;
}

TEST(ReportData, SubgoalAssignmentIsNearestObjectThenNearestMean) {
  const InstructionPolicy p = two_object_policy();
  const std::vector<TaskObject> objects = {{"pile", {0.5, 0, 0}}, {"truck", {0, 0.5, 0.1}}};
  Pose pose;
  pose << 0.54, 0, 0, 3.1;  // near the pile, on its far side: subgoal 0
  EXPECT_EQ(assign_subgoal(p, pose, objects), 0u);
  pose << 0.46, 0, 0, 0;
  EXPECT_EQ(assign_subgoal(p, pose, objects), 1u);
  // Pitch wraps: -3.1 rad is 0.08 rad from 3.1, not 6.2.
  pose << 0.50, 0, 0, -3.1;
  EXPECT_EQ(assign_subgoal(p, pose, objects), 0u);
  pose << 0.0, 0.45, 0.2, 0;
  EXPECT_EQ(assign_subgoal(p, pose, objects), 2u);
}

TEST(ReportData, GraphEdgesAreTheObservedTransitions) {
  InstructionPolicy p = two_object_policy();
  p.params.smoothing = 0.1;
  p.subgoal_counts = Eigen::MatrixXd::Zero(3, 3);
  p.subgoal_counts(0, 1) = 9;
  p.subgoal_counts(1, 2) = 3;
  p.subgoal_counts(2, 0) = 3;
  const auto edges = subgoal_graph_edges(p);
  ASSERT_EQ(edges.size(), 3u);
  EXPECT_EQ(edges[0].from, 0u);
  EXPECT_EQ(edges[0].to, 1u);
  EXPECT_NEAR(edges[0].probability, 9.1 / 9.2, 1e-12);
}

TEST(ReportData, TopPrimitiveTransitionsByCount) {
  InstructionPolicy p = two_object_policy();
  p.transition_counts = {Eigen::MatrixXd::Zero(3, 3)};
  p.transition_counts[0](0, 1) = 2;
  p.transition_counts[0](1, 2) = 5;
  p.transition_counts[0](2, 0) = 2;
  p.transition_counts[0](2, 1) = 1;
  const auto top = top_primitive_transitions(p, 0, 3);
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].prev, 1u);
  EXPECT_EQ(top[0].count, 5.0);
  EXPECT_EQ(top[1].count, 2.0);
  EXPECT_EQ(top[2].count, 2.0);
  EXPECT_GE(top[1].probability, top[2].probability);
}

TEST(ReportData, ThetaAndPrimitivesInTheRobotsWords) {
  const RobotModel robot = io::load_robot(kRobots / "excavator.yaml");
  const auto words = joint_words(robot);
  PrimitiveInfo info;
  info.code = primitive_from_string("2132", 4);
  info.velocity_mean = Eigen::Vector4d(0.001, 0.4213, -0.397, 0.0);
  EXPECT_EQ(theta_words(info, 4, words), "boom up 0.42 rad/s, arm in 0.40 rad/s");
  EXPECT_EQ(primitive_words(robot, info.code), "boom up, arm in");
  info.code = stationary_primitive(4);
  EXPECT_EQ(theta_words(info, 4, words), "hold still");
  EXPECT_EQ(primitive_words(robot, info.code), "hold still");
}

TEST(ReportRender, HtmlHasEverySectionEscapesAndReferencesNothingOutside) {
  const RobotModel robot = io::load_robot(kRobots / "excavator.yaml");
  sim::SimOptions opt;
  opt.demos = 2;
  opt.cycles = 1;
  const sim::SimulatedDataset sim = sim::simulate_truck_loading(robot, opt);
  std::vector<Demonstration> demos;
  for (const auto& d : sim.demos) demos.push_back(d.demo);
  const InstructionPolicy policy = train_policy(robot, demos, PolicyParams{});
  ReportPage page;
  page.manifest = "<data>/manifest.yaml";
  page.policy_file = "p&q.yaml";
  page.policy = &policy;
  page.robot = &robot;
  page.trajectories = {{"figures/trajectory_000.png", "demo <0>"}};
  page.closeup = {"figures/closeup.png", "close"};
  page.histograms = {{"figures/histogram_000.png", "h"}};
  page.histogram_data = {joint_histogram(policy.segmentation, 0, "swing", demos)};
  page.top = {"figures/taskspace_top.png", "top"};
  page.side = {"figures/taskspace_side.png", "side"};
  page.graph = {"figures/transitions.svg", "graph"};
  const std::string html = report_html(page);
  for (const char* id : {"overview", "trajectories", "closeup", "histograms", "taskspace",
                         "transitions", "primitives", "subgoals", "evaluation"}) {
    EXPECT_NE(html.find(std::string("<section id=\"") + id + "\">"), std::string::npos) << id;
  }
  EXPECT_NE(html.find("&lt;data&gt;/manifest.yaml"), std::string::npos);
  EXPECT_NE(html.find("p&amp;q.yaml"), std::string::npos);
  EXPECT_EQ(html.find("<data>"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("No held-out dataset"), std::string::npos);
  EXPECT_EQ(html, report_html(page));  // deterministic
  page.evaluation = EvaluationResult{};
  page.evaluation->policy = {10, 8, 9};
  page.heldout = "held.yaml";
  page.heldout_demos = 1;
  const std::string with = report_html(page);
  EXPECT_NE(with.find("80.0 %"), std::string::npos);
  EXPECT_NE(with.find("90.0 %"), std::string::npos);
}

TEST(ReportRender, FiguresReadTheirOwnDataFiles) {
  const RobotModel robot = io::load_robot(kRobots / "excavator.yaml");
  sim::SimOptions opt;
  opt.demos = 1;
  opt.cycles = 1;
  const Demonstration demo = sim::simulate_truck_loading(robot, opt).demos[0].demo;
  const InstructionPolicy policy = train_policy(robot, std::vector<Demonstration>{demo},
                                                PolicyParams{});
  const auto segs = segment_demo(policy.segmentation, demo, 0);
  const auto plot = trajectory_plot(demo, segs, policy, 0.0, 1e9, 100000);
  const FigureJob job = trajectory_figure("t", demo, plot, policy, robot, "it's a demo");
  EXPECT_EQ(job.output, "t.png");
  ASSERT_EQ(job.data.size(), 1u);
  EXPECT_EQ(job.data[0].first, "t.dat");
  std::size_t rows = 0, objects = 0;
  for (char c : job.data[0].second) rows += c == '\n';
  for (std::size_t at = 0; (at = job.script.find("set object ", at)) != std::string::npos; ++at) {
    ++objects;
  }
  EXPECT_EQ(rows, demo.size() + 1);  // the comment line and every sample
  EXPECT_EQ(objects, segs.size());   // one background band per segment
  EXPECT_NE(job.script.find("'it''s a demo'"), std::string::npos);  // gnuplot quoting
  const FigureJob graph = transition_graph_figure("g", policy, subgoal_graph_edges(policy));
  EXPECT_EQ(graph.program, "dot");
  for (std::size_t k = 0; k < policy.subgoal_count(); ++k) {
    EXPECT_NE(graph.script.find("    g" + std::to_string(k) + " [label="), std::string::npos);
  }
}

}  // namespace
}  // namespace coteach::report
