#include "report_render.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "display_view.hpp"

namespace coteach::report {
namespace {

/// display::fixed without a minus sign on a value that rounds to zero ("0.000", not "-0.000").
std::string fixed(double v, int decimals) {
  std::string s = display::fixed(v, decimals);
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

// Dark line colours for the joints, so that they stand out of the light primitive bands.
constexpr const char* kJointColours[] = {"#000000", "#b2182b", "#2166ac", "#1b7837",
                                         "#762a83", "#8c510a"};

std::string joint_colour(std::size_t j) { return kJointColours[j % 6]; }

/// "#rrggbb" as the integer gnuplot's `lc rgb variable` reads.
std::string rgb_int(const std::string& hex) {
  return std::to_string(std::stoul(hex.substr(1), nullptr, 16));
}

/// A gnuplot single-quoted string (a quote is doubled).
std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

/// A dot double-quoted string.
std::string dot_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string gp_header(const std::string& output, int width, int height) {
  return "# Drawn by coteach report (docs/report.md); run `gnuplot " + output.substr(
             0, output.rfind('.')) + ".gp` in this directory to draw it again.\n"
         "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
         " font 'sans,10' noenhanced\nset output " + gp_quote(output) +
         "\nset encoding utf8\n";
}

std::string band_objects(const TrajectoryPlot& plot, const InstructionPolicy& policy) {
  std::string s;
  std::size_t tag = 1;
  for (const Band& b : plot.bands) {
    const PrimitiveCode code = b.primitive == kNone ? 0 : policy.primitives[b.primitive].code;
    s += "set object " + std::to_string(tag++) + " rect from " + data_number(b.start) +
         ", graph 0 to " + data_number(b.end) + ", graph 1 fc rgb " +
         gp_quote(primitive_colour(b.primitive, code, policy.dof)) +
         " fs solid 0.45 noborder behind\n";
  }
  return s;
}

std::string series_plot(const std::string& data, std::size_t first_column,
                        const RobotModel& robot) {
  std::string s = "plot ";
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    s += std::string(j ? ", \\\n     " : "") + gp_quote(data) + " using 1:" +
         std::to_string(first_column + j) + " with lines lw 1.4 dt " + std::to_string(1 + j % 4) +
         " lc rgb " + gp_quote(joint_colour(j)) + " title " + gp_quote(robot.joints[j].name);
  }
  return s + "\n";
}

}  // namespace

std::string data_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v + 0.0);
  return std::string(buf, r.ptr);
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

FigureJob trajectory_figure(const std::string& stem, const Demonstration& demo,
                            const TrajectoryPlot& plot, const InstructionPolicy& policy,
                            const RobotModel& robot, const std::string& title) {
  FigureJob job{stem + ".png", "gnuplot", stem + ".gp", "", {}};
  const std::string data_name = stem + ".dat";
  std::string data = "# time [s], positions [rad], velocities [rad/s] in joint order\n";
  const std::size_t dof = robot.dof();
  for (std::size_t i : plot.rows) {
    const auto r = static_cast<Eigen::Index>(i);
    data += data_number(demo.time[i]);
    for (std::size_t j = 0; j < dof; ++j) {
      data += " " + data_number(demo.position(r, static_cast<Eigen::Index>(j)));
    }
    for (std::size_t j = 0; j < dof; ++j) {
      data += " " + data_number(demo.velocity(r, static_cast<Eigen::Index>(j)));
    }
    data += "\n";
  }
  job.data.emplace_back(data_name, std::move(data));
  std::string& s = job.script;
  s = gp_header(job.output, 1400, 720);
  s += "set multiplot layout 2,1 title " + gp_quote(title) + "\n";
  s += "set xrange [" + data_number(plot.t_begin) + ":" + data_number(plot.t_end) + "]\n";
  s += "set grid xtics ytics\nset key outside right top\nset lmargin 10\nset rmargin 14\n";
  s += band_objects(plot, policy);
  s += "set ylabel 'joint position [rad]'\nset format x ''\n";
  s += series_plot(data_name, 2, robot);
  s += "set ylabel 'joint velocity [rad/s]'\nset xlabel 'time [s]'\nset format x '%g'\n";
  s += series_plot(data_name, 2 + dof, robot);
  s += "unset multiplot\n";
  return job;
}

FigureJob histogram_figure(const std::string& stem, const JointHistogram& h,
                           const std::array<std::string, 2>& words, double eta) {
  FigureJob job{stem + ".png", "gnuplot", stem + ".gp", "", {}};
  std::string bins = "# bin centre [rad/s], density [s/rad]\n";
  for (std::size_t b = 0; b < h.density.size(); ++b) {
    const double centre = h.lo + (static_cast<double>(b) + 0.5) * h.bin_width;
    bins += data_number(centre) + " " + data_number(h.density[b]) + "\n";
  }
  std::string fit = "# velocity [rad/s], weighted class densities [s/rad]: positive, "
                    "stationary, negative\n";
  for (std::size_t i = 0; i < h.grid.size(); ++i) {
    fit += data_number(h.grid[i]);
    for (const auto& c : h.component) fit += " " + data_number(c[i]);
    fit += "\n";
  }
  job.data.emplace_back(stem + ".dat", std::move(bins));
  job.data.emplace_back(stem + "_fit.dat", std::move(fit));
  std::string& s = job.script;
  s = gp_header(job.output, 760, 430);
  s += "set title " + gp_quote(h.joint + ": " + std::to_string(h.samples) +
                               " velocity samples, 3 fitted classes, boundaries at eta = " +
                               fixed(eta, 2)) + "\n";
  s += "set xlabel 'joint velocity [rad/s]'\nset ylabel 'density [s/rad] (log scale)'\n";
  s += "set logscale y\nset yrange [1e-3:*]\nset xrange [" + data_number(h.lo) + ":" +
       data_number(h.hi) + "]\nset grid\nset key top right\n";
  s += "set style fill solid 0.6 noborder\nset boxwidth " + data_number(h.bin_width) +
       " absolute\n";
  for (std::size_t b = 0; b < h.boundaries.size(); ++b) {
    const double v = h.boundaries[b].velocity;
    s += "set arrow " + std::to_string(b + 1) + " from " + data_number(v) + ", graph 0 to " +
         data_number(v) + ", graph 1 nohead dt 2 lw 1.5 lc rgb '#000000'\n";
    s += "set label " + std::to_string(b + 1) + " " + gp_quote(fixed(v, 3)) + " at " +
         data_number(v) + ", graph " + (b % 2 ? "0.10" : "0.04") +
         " offset 0.4,0 left front font 'sans,8'\n";
  }
  const char* names[3] = {"positive", "stationary", "negative"};
  const char* colours[3] = {"#d55e00", "#404040", "#0072b2"};
  s += "plot " + gp_quote(stem + ".dat") +
       " using 1:($2 > 0 ? $2 : NaN) with boxes lc rgb '#b8b8b8' title 'samples'";
  for (int c = 0; c < 3; ++c) {
    std::string label = names[c];
    if (c != 1) label += " (" + words[c == 0 ? 0 : 1] + ")";
    if (h.synthetic[static_cast<std::size_t>(c)]) label += " (not observed: synthetic)";
    s += ", \\\n     " + gp_quote(stem + "_fit.dat") + " using 1:" + std::to_string(2 + c) +
         " with lines lw 2 lc rgb " + gp_quote(colours[c]) + " title " + gp_quote(label);
  }
  s += ", \\\n     " + gp_quote(stem + "_fit.dat") +
       " using 1:($2 + $3 + $4) with lines lw 1 dt 3 lc rgb '#000000' title 'mixture'\n";
  return job;
}

namespace {

struct Extent {
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  void add(double a, double b) {
    lo[0] = std::min(lo[0], a);
    hi[0] = std::max(hi[0], a);
    lo[1] = std::min(lo[1], b);
    hi[1] = std::max(hi[1], b);
  }
  std::string ranges() const {
    std::string s;
    for (int i = 0; i < 2; ++i) {
      const double pad = 0.12 * std::max(hi[i] - lo[i], 0.05);
      s += std::string(i ? "set yrange [" : "set xrange [") + data_number(lo[i] - pad) + ":" +
           data_number(hi[i] + pad) + "]\n";
    }
    return s;
  }
};

/// One object's panel: its data files and plot command.
std::string object_panel(FigureJob& job, const std::string& stem, std::size_t index,
                         const ObjectView& v, const InstructionPolicy& policy, int vertical) {
  const int a = 0, b = vertical;
  const std::string base = stem + "_object" + std::to_string(index);
  Extent ext;
  ext.add(0.0, 0.0);
  std::string points = "# segment start in the object frame: x y z [m] pitch [rad], colour, "
                       "subgoal\n";
  for (const StartPoint& p : v.points) {
    points += data_number(p.state[0]) + " " + data_number(p.state[1]) + " " +
              data_number(p.state[2]) + " " + data_number(p.state[3]) + " " +
              rgb_int(subgoal_colour(p.subgoal)) + " " + std::to_string(p.subgoal) + "\n";
    ext.add(p.state[a], p.state[b]);
  }
  std::string means = "# subgoal mean: x y z [m], colour, label\n";
  std::string ellipses = "# 2-sigma ellipses of the subgoals (one block each): a b [m], colour\n";
  for (std::size_t k : v.subgoals) {
    const Subgoal& g = policy.subgoals[k];
    const std::string colour = rgb_int(subgoal_colour(k));
    means += data_number(g.mean[0]) + " " + data_number(g.mean[1]) + " " +
             data_number(g.mean[2]) + " " + colour + " g" + std::to_string(k) + "\n";
    Eigen::Matrix2d cov;
    cov << g.covariance(a, a), g.covariance(a, b), g.covariance(b, a), g.covariance(b, b);
    for (const auto& e : sigma_ellipse(Eigen::Vector2d(g.mean[a], g.mean[b]), cov)) {
      ellipses += data_number(e[0]) + " " + data_number(e[1]) + " " + colour + "\n";
      ext.add(e[0], e[1]);
    }
    ellipses += "\n\n";
  }
  // Three blocks (gnuplot `index` 0, 1, 2): the object, the robot bases, the other objects.
  std::string bases, others;
  for (const ObjectState& r : v.robot_bases) {
    bases += data_number(r[a]) + " " + data_number(r[b]) + " base\n";
    ext.add(r[a], r[b]);
  }
  for (const auto& [name, o] : v.others) {
    others += data_number(o[a]) + " " + data_number(o[b]) + " " + name + "\n";
    ext.add(o[a], o[b]);
  }
  const std::string context = "# the object (origin), robot bases, other objects: a b [m]\n"
                              "0 0 object\n\n\n" + (bases.empty() ? "NaN NaN none\n" : bases) +
                              "\n\n" + (others.empty() ? "NaN NaN none\n" : others);
  job.data.emplace_back(base + "_points.dat", points);
  job.data.emplace_back(base + "_means.dat", means);
  job.data.emplace_back(base + "_ellipses.dat", ellipses);
  job.data.emplace_back(base + "_context.dat", context);
  const std::string col_b = std::to_string(b + 1);
  std::string s = "set title " + gp_quote(v.object + " frame, " +
                                          (vertical == 1 ? "top view" : "side view")) + "\n";
  s += "set xlabel 'x [m] (robot base towards the object)'\nset ylabel " +
       gp_quote(vertical == 1 ? "y [m] (left)" : "z [m] (up)") + "\n";
  s += ext.ranges();
  s += "plot " + gp_quote(base + "_points.dat") + " using 1:" + col_b +
       ":5 with points pt 7 ps 0.6 lc rgb variable title 'segment starts (colour: subgoal)', \\\n"
       "     " + gp_quote(base + "_ellipses.dat") +
       " using 1:2:3 with lines lw 1.5 lc rgb variable title '2-sigma ellipse', \\\n"
       "     " + gp_quote(base + "_means.dat") + " using 1:" + col_b +
       ":4 with points pt 2 ps 1.6 lw 2 lc rgb variable title 'subgoal mean', \\\n"
       "     " + gp_quote(base + "_means.dat") + " using 1:" + col_b +
       ":5 with labels offset 1.2,0.8 font 'sans,8' notitle, \\\n"
       "     " + gp_quote(base + "_context.dat") +
       " index 0 using 1:2 with points pt 5 ps 2 lc rgb '#000000' title " + gp_quote(v.object) +
       ", \\\n     " + gp_quote(base + "_context.dat") +
       " index 1 using 1:2 with points pt 9 ps 1.5 lc rgb '#606060' title 'robot base', \\\n"
       "     " + gp_quote(base + "_context.dat") +
       " index 2 using 1:2 with points pt 4 ps 1.5 lc rgb '#606060' title 'other objects'\n";
  return s;
}

}  // namespace

FigureJob taskspace_figure(const std::string& stem, const std::vector<ObjectView>& views,
                           const InstructionPolicy& policy, int vertical) {
  FigureJob job{stem + ".png", "gnuplot", stem + ".gp", "", {}};
  const int panels = std::max<int>(1, static_cast<int>(views.size()));
  job.script = gp_header(job.output, 640 * panels, vertical == 1 ? 620 : 500);
  job.script += "set multiplot layout 1," + std::to_string(panels) + "\n";
  job.script += "set size ratio -1\nset grid\nset key below maxrows 3 font 'sans,8'\n";
  for (std::size_t o = 0; o < views.size(); ++o) {
    job.script += object_panel(job, stem, o, views[o], policy, vertical);
  }
  job.script += "unset multiplot\n";
  return job;
}

FigureJob transition_graph_figure(const std::string& stem, const InstructionPolicy& policy,
                                  const std::vector<GraphEdge>& edges) {
  FigureJob job{stem + ".svg", "dot", stem + ".dot", "", {}};
  std::string& s = job.script;
  s = "// The subgoal transition graph Pi, drawn by coteach report (docs/report.md):\n"
      "// dot -Tsvg " + stem + ".dot -o " + stem + ".svg\n";
  s += "digraph subgoals {\n  graph [rankdir=LR, fontname=\"sans\", fontsize=11, "
       "nodesep=0.25, ranksep=0.5];\n  node [shape=ellipse, style=filled, fontname=\"sans\", "
       "fontsize=10];\n  edge [fontname=\"sans\", fontsize=8, arrowsize=0.6];\n";
  for (std::size_t o = 0; o < policy.object_names.size(); ++o) {
    s += "  subgraph cluster_" + std::to_string(o) + " {\n    label=" +
         dot_quote(policy.object_names[o]) + ";\n    color=\"#909090\";\n";
    for (std::size_t k = 0; k < policy.subgoals.size(); ++k) {
      const Subgoal& g = policy.subgoals[k];
      if (g.object != o) continue;
      const bool start = static_cast<Eigen::Index>(k) < policy.subgoal_start_counts.size() &&
                         policy.subgoal_start_counts[static_cast<Eigen::Index>(k)] > 0;
      s += "    g" + std::to_string(k) + " [label=" +
           dot_quote("g" + std::to_string(k) + "\n" + std::to_string(g.members) + " starts") +
           ", fillcolor=\"" + subgoal_colour(k) + "55\", color=\"" + subgoal_colour(k) + "\"" +
           (start ? ", peripheries=2" : "") + "];\n";
    }
    s += "  }\n";
  }
  for (const GraphEdge& e : edges) {
    s += "  g" + std::to_string(e.from) + " -> g" + std::to_string(e.to) + " [penwidth=" +
         fixed(0.4 + 5.0 * e.probability, 2) + ", label=\"" + fixed(e.probability, 2) +
         "\", color=\"" + subgoal_colour(e.from) + "\"];\n";
  }
  s += "}\n";
  return job;
}

namespace {

const char* kStyle =
    "body{font-family:sans-serif;margin:1.5em auto;max-width:1450px;color:#202020;"
    "line-height:1.4}h1{font-size:1.6em}h2{border-bottom:1px solid #c0c0c0;margin-top:2em}"
    "table{border-collapse:collapse;margin:0.5em 0 1em}td,th{border:1px solid #c8c8c8;"
    "padding:2px 8px;text-align:left;vertical-align:top}th{background:#f0f0f0}"
    "td.n{text-align:right;font-variant-numeric:tabular-nums}"
    "figure{margin:0.5em 0 1.5em}figcaption{font-size:0.9em;color:#404040;max-width:1400px}"
    "img{max-width:100%;height:auto;border:1px solid #e0e0e0}"
    ".grid{display:flex;flex-wrap:wrap;gap:12px}.grid figure{margin:0}"
    ".sw{display:inline-block;width:2.2em;height:1em;border:1px solid #808080;"
    "vertical-align:middle}code{background:#f4f4f4;padding:0 3px}";

std::string td(const std::string& text) { return "<td>" + html_escape(text) + "</td>"; }
std::string tdn(const std::string& text) { return "<td class=\"n\">" + text + "</td>"; }
std::string swatch(const std::string& colour) {
  return "<span class=\"sw\" style=\"background:" + colour + "\"></span>";
}

std::string figure(const FigureRef& f, int width) {
  return "<figure><img src=\"" + html_escape(f.file) + "\" alt=\"" + html_escape(f.caption) +
         "\" width=\"" + std::to_string(width) + "\"><figcaption>" + html_escape(f.caption) +
         "</figcaption></figure>\n";
}

std::string section(const std::string& id, const std::string& title) {
  return "<section id=\"" + id + "\">\n<h2>" + html_escape(title) + "</h2>\n";
}

std::string code_of(const InstructionPolicy& p, std::size_t i) {
  return primitive_to_string(p.primitives[i].code, p.dof);
}

std::string overview_html(const ReportPage& page) {
  const InstructionPolicy& p = *page.policy;
  std::string s = section("overview", "Inputs");
  s += "<table>\n<tr><th>dataset manifest</th>" + td(page.manifest) + "</tr>\n<tr><th>policy"
       "</th>" + td(page.policy_file) + "</tr>\n<tr><th>policy content hash</th><td><code>" +
       html_escape(page.policy_hash) + "</code></td></tr>\n<tr><th>robot</th>" +
       td(page.robot->name + " (" + std::to_string(page.robot->dof()) + " joints: " + [&] {
         std::string j;
         for (const auto& joint : page.robot->joints) j += (j.empty() ? "" : ", ") + joint.name;
         return j;
       }() + ")") + "</tr>\n";
  s += "<tr><th>policy trained on</th>" +
       td(std::to_string(p.summary.demos) + " demos, " + std::to_string(p.summary.samples) +
          " samples, " + std::to_string(p.summary.segments) + " segments, " +
          fixed(p.summary.duration, 1) + " s") + "</tr>\n";
  s += "<tr><th>this report's dataset</th>" +
       td(std::to_string(page.demos) + " demos, " + std::to_string(page.samples) + " samples, " +
          std::to_string(page.segments) + " segments (segmented with the policy's model)") +
       "</tr>\n";
  s += "<tr><th>segmentation</th>" +
       td(std::string("class fit ") + class_fit_name(p.segmentation.params.class_fit) +
          ", eta " + fixed(p.segmentation.params.eta, 2) + ", minimum duration " +
          fixed(p.segmentation.params.min_duration, 2) + " s") + "</tr>\n";
  s += "<tr><th>model</th>" +
       td(std::to_string(p.primitive_count()) + " primitives, " +
          std::to_string(p.subgoal_count()) + " subgoals (DP-means lambda " +
          fixed(p.params.dpmirl.lambda, 4) + ", pitch weight " +
          fixed(p.params.dpmirl.pitch_weight, 3) + " m/rad)") + "</tr>\n</table>\n";
  s += "<p>Sections: <a href=\"#trajectories\">trajectories</a> · <a href=\"#closeup\">first "
       "30 s</a> · <a href=\"#histograms\">velocity classes</a> · <a href=\"#taskspace\">task "
       "space</a> · <a href=\"#transitions\">transitions</a> · <a href=\"#primitives\">"
       "primitives</a> · <a href=\"#subgoals\">subgoals</a> · <a href=\"#evaluation\">held-out "
       "evaluation</a></p>\n</section>\n";
  return s;
}

std::string trajectories_html(const ReportPage& page) {
  std::string s = section("trajectories", "Joint trajectories by primitive");
  s += "<p>Per demonstration: joint positions (top) and velocities (bottom) over time. The "
       "background of each segment has the colour of its primitive (the <a href=\"#primitives\">"
       "primitives table</a> is the key; grey: every joint still), as in the paper's "
       "segmentation figure. Segments are those of the policy's own segmentation model.</p>\n";
  for (const FigureRef& f : page.trajectories) s += figure(f, 1400);
  s += "</section>\n";
  s += section("closeup", "The first 30 s at full resolution");
  s += figure(page.closeup, 1400);
  s += "</section>\n";
  return s;
}

std::string motion_words(Motion m, const std::array<std::string, 2>& w) {
  return m == Motion::kStationary ? "still" : m == Motion::kPositive ? w[0] : w[1];
}

std::string histograms_html(const ReportPage& page) {
  const auto words = joint_words(*page.robot);
  const double eta = page.policy->segmentation.params.eta;
  std::string s = section("histograms", "Velocity classes per joint");
  s += "<p>Histogram of every sample's velocity of the dataset (log scale), with the three "
       "class Gaussians of the policy's segmentation model, each weighted by its prior (so "
       "they add up to the fitted mixture), and the decision boundaries (dashed): where the "
       "classifier's answer changes, found by evaluating the model's own rule (stationary when "
       "p(stationary | v) &gt; eta = " + fixed(eta, 2) +
       ") on a fine grid.</p>\n<div class=\"grid\">\n";
  for (const FigureRef& f : page.histograms) s += figure(f, 620);
  s += "</div>\n<table>\n<tr><th>joint</th><th>class</th><th>mean [rad/s]</th><th>sd [rad/s]"
       "</th><th>weight</th></tr>\n";
  const char* names[3] = {"positive", "stationary", "negative"};
  for (std::size_t j = 0; j < page.histogram_data.size(); ++j) {
    const JointHistogram& h = page.histogram_data[j];
    for (std::size_t c = 0; c < 3; ++c) {
      std::string name = names[c];
      if (c != 1) name += " (" + words[j][c == 0 ? 0 : 1] + ")";
      if (h.synthetic[c]) name += ", not observed (synthetic)";
      s += "<tr>" + td(c == 0 ? h.joint : "") + td(name) + tdn(fixed(h.classes[c].mean, 3)) +
           tdn(fixed(std::sqrt(h.classes[c].variance), 3)) + tdn(fixed(h.classes[c].weight, 3)) +
           "</tr>\n";
    }
    std::string b;
    for (const DecisionBoundary& d : h.boundaries) {
      b += (b.empty() ? "" : "; ") + fixed(d.velocity, 3) + " rad/s (" +
           motion_words(d.below, words[j]) + " | " + motion_words(d.above, words[j]) + ")";
    }
    s += "<tr>" + td("") + td("decision boundaries") +
         "<td colspan=\"3\">" + html_escape(b.empty() ? "none in range" : b) + "</td></tr>\n";
  }
  s += "</table>\n</section>\n";
  return s;
}

std::string taskspace_html(const ReportPage& page) {
  std::string s = section("taskspace", "Task space and subgoals");
  s += "<p>Subgoals live in object frames (docs/algorithms.md): this figure draws <b>each "
       "object in its own frame</b> rather than converting back to the robot base frame, where "
       "every demo's different placement would smear them. Origin: the object's centre; x: "
       "horizontal from the robot base towards the object; z: up; y: z &times; x (left). "
       "Each segment's start pose of the dataset is drawn in the frame of the object nearest "
       "to it and coloured by its subgoal, assigned as DPMIRL assigns it (nearest subgoal mean "
       "of that object in the DP-means metric); crosses mark the subgoal means, curves their "
       "2-sigma ellipses (the marginal of the subgoal Gaussian in the two coordinates shown). "
       "Grey diamonds: the robot base of each demo; grey squares: the other objects of each "
       "demo (when in view). Pitch is not shown.</p>\n";
  s += figure(page.top, 1240) + figure(page.side, 1240);
  s += "</section>\n";
  return s;
}

}  // namespace

namespace {

std::string prim_cell(const ReportPage& page, std::size_t i) {
  const InstructionPolicy& p = *page.policy;
  return "<td>" + swatch(primitive_colour(i, p.primitives[i].code, p.dof)) + " <code>" +
         code_of(p, i) + "</code> " + html_escape(primitive_words(*page.robot,
                                                                  p.primitives[i].code)) +
         "</td>";
}

std::string transitions_html(const ReportPage& page) {
  const InstructionPolicy& p = *page.policy;
  std::string s = section("transitions", "Subgoal transitions");
  s += "<p>The subgoal transition graph &Pi;: an edge for every transition between consecutive "
       "distinct subgoals the experts made, its width and label the smoothed probability "
       "&Pi;(from, to); subgoals are grouped by object, a double border marks subgoals where "
       "demos start.</p>\n";
  s += figure(page.graph, 1200);
  s += "<p>For each subgoal, its most frequent primitive transitions &pi;(X<sub>k</sub>): "
       "arriving at the subgoal while doing the first primitive, the experts switched to the "
       "second; P = the smoothed probability of that switch.</p>\n<table>\n<tr><th>subgoal"
       "</th><th>object</th><th>arriving with</th><th>switched to</th><th>count</th>"
       "<th>P</th></tr>\n";
  for (std::size_t k = 0; k < p.subgoal_count(); ++k) {
    const auto rows = top_primitive_transitions(p, k, 3);
    const std::string name = "g" + std::to_string(k);
    const std::string object = p.object_names[p.subgoals[k].object];
    if (rows.empty()) {
      s += "<tr>" + td(name) + td(object) + "<td colspan=\"4\">no transition observed</td>"
           "</tr>\n";
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
      s += "<tr>" + td(r == 0 ? name : "") + td(r == 0 ? object : "") +
           prim_cell(page, rows[r].prev) + prim_cell(page, rows[r].next) +
           tdn(fixed(rows[r].count, 0)) + tdn(fixed(rows[r].probability, 2)) + "</tr>\n";
    }
  }
  s += "</table>\n</section>\n";
  return s;
}

std::string primitives_html(const ReportPage& page) {
  const InstructionPolicy& p = *page.policy;
  const auto words = joint_words(*page.robot);
  std::string s = section("primitives", "Primitives and their velocities");
  s += "<p>Each primitive the experts used (digits in joint order: 1 positive, 2 still, "
       "3 negative), its colour in the trajectory figures, and &theta;: the mean speed of each "
       "joint it moves over all samples of its training segments, in the robot description's "
       "words.</p>\n<table>\n<tr><th>colour</th><th>primitive</th><th>operator words</th>"
       "<th>&theta; (mean speeds)</th><th>segments</th><th>samples</th></tr>\n";
  for (std::size_t i = 0; i < p.primitive_count(); ++i) {
    const PrimitiveInfo& info = p.primitives[i];
    s += "<tr><td>" + swatch(primitive_colour(i, info.code, p.dof)) + "</td><td><code>" +
         code_of(p, i) + "</code></td>" + td(primitive_words(*page.robot, info.code)) +
         td(theta_words(info, p.dof, words)) + tdn(std::to_string(info.segments)) +
         tdn(std::to_string(info.samples)) + "</tr>\n";
  }
  s += "<tr><td>" + swatch(primitive_colour(kNone, 0, p.dof)) + "</td>" +
       "<td colspan=\"5\">a primitive of this dataset the policy does not know</td></tr>\n";
  s += "</table>\n</section>\n";
  return s;
}

std::string subgoals_html(const ReportPage& page) {
  const InstructionPolicy& p = *page.policy;
  std::string s = section("subgoals", "Subgoals per object");
  s += "<p>Mean and standard deviation (square root of the covariance diagonal, floor "
       "included) of each subgoal in its object's frame; members: training segment starts; "
       "here: segment starts of this report's dataset assigned to it.</p>\n";
  for (std::size_t o = 0; o < p.object_names.size(); ++o) {
    std::size_t count = 0;
    for (const Subgoal& g : p.subgoals) count += g.object == o ? 1 : 0;
    s += "<h3>" + html_escape(p.object_names[o]) + ": " + std::to_string(count) +
         " subgoals</h3>\n<table>\n<tr><th>subgoal</th><th>members</th><th>here</th>"
         "<th>x [m]</th><th>y [m]</th><th>z [m]</th><th>pitch [rad]</th><th>sd x, y, z [m]</th>"
         "<th>sd pitch [rad]</th></tr>\n";
    for (std::size_t k = 0; k < p.subgoal_count(); ++k) {
      const Subgoal& g = p.subgoals[k];
      if (g.object != o) continue;
      const auto sd = [&](int d) { return std::sqrt(g.covariance(d, d)); };
      s += "<tr><td>" + swatch(subgoal_colour(k)) + " g" + std::to_string(k) + "</td>" +
           tdn(std::to_string(g.members)) +
           tdn(std::to_string(k < page.assigned.size() ? page.assigned[k] : 0)) +
           tdn(fixed(g.mean[0], 3)) + tdn(fixed(g.mean[1], 3)) + tdn(fixed(g.mean[2], 3)) +
           tdn(fixed(g.mean[3], 2)) +
           tdn(fixed(sd(0), 3) + ", " + fixed(sd(1), 3) + ", " + fixed(sd(2), 3)) +
           tdn(fixed(sd(3), 2)) + "</tr>\n";
    }
    s += "</table>\n";
  }
  s += "</section>\n";
  return s;
}

std::string percent(double rate) { return fixed(100.0 * rate, 1) + " %"; }

std::string evaluation_html(const ReportPage& page) {
  std::string s = section("evaluation", "Held-out evaluation");
  if (!page.evaluation) {
    s += "<p>No held-out dataset was given: run <code>coteach report MANIFEST POLICY --out DIR "
         "--heldout HELDOUT_MANIFEST</code> for the next-primitive accuracy of "
         "<code>coteach evaluate</code>.</p>\n</section>\n";
    return s;
  }
  const EvaluationResult& r = *page.evaluation;
  s += "<p>Next-primitive accuracy on " + std::to_string(page.heldout_demos) +
       " held-out demos of <code>" + html_escape(*page.heldout) + "</code> (" +
       std::to_string(r.policy.boundaries) + " segment boundaries), as <code>coteach evaluate"
       "</code> reports it (docs/algorithms.md, section 5).</p>\n<table>\n<tr><th>predictor"
       "</th><th>top-1</th><th>top-3</th></tr>\n";
  const std::pair<const char*, const TopKAccuracy*> rows[3] = {
      {"subgoal policy (forecast)", &r.policy},
      {"plan's next step", &r.plan},
      {"baseline (no subgoals)", &r.baseline}};
  for (const auto& [name, acc] : rows) {
    s += "<tr>" + td(name) + tdn(percent(acc->top1_rate())) + tdn(percent(acc->top3_rate())) +
         "</tr>\n";
  }
  s += "</table>\n</section>\n";
  return s;
}

}  // namespace

std::string report_html(const ReportPage& page) {
  std::string s = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                  "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
                  // No favicon request: the page asks for its figures and nothing else.
                  "<link rel=\"icon\" href=\"data:,\">\n"
                  "<title>coteach report: " + html_escape(page.robot->name) + "</title>\n"
                  "<style>" + kStyle + "</style>\n</head>\n<body>\n<h1>coteach report: " +
                  html_escape(page.robot->name) + "</h1>\n";
  s += overview_html(page);
  s += trajectories_html(page);
  s += histograms_html(page);
  s += taskspace_html(page);
  s += transitions_html(page);
  s += primitives_html(page);
  s += subgoals_html(page);
  s += evaluation_html(page);
  s += "<footer><p>Written by <code>coteach report</code> (docs/report.md). The page is the "
       "same byte for byte for the same inputs; the figures are drawn by gnuplot and "
       "graphviz dot and may differ at the byte level between their versions.</p></footer>\n"
       "</body>\n</html>\n";
  return s;
}

}  // namespace coteach::report
