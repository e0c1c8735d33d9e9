#include "coteach/study/report.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace coteach::study {
namespace {

constexpr double kAlpha = 0.05;

std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  return buf;
}

// Fixed formats only, so that the text is byte-identical for identical results.
std::string num(double v, int decimals = 3) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt("%.*f", decimals, v);
}

std::string pval(double p) {
  if (std::isnan(p)) return "NaN";
  if (p < 1e-4) return fmt("%.1e", p);
  return fmt("%.4f", p);
}

int decimals_of(Metric m) { return m == Metric::kDumpHeight ? 3 : 2; }

const char* session_name(bool retention) { return retention ? "retention" : "training"; }

std::string group_label(Group g) {
  switch (g) {
    case Group::kNone:
      return "no GUI";
    case Group::kCircles:
      return "circles";
    case Group::kBars:
      return "bars";
  }
  return "?";
}

}  // namespace

const char* metric_key(Metric m) {
  switch (m) {
    case Metric::kCycleTime:
      return "cycle_time";
    case Metric::kPrimitives:
      return "primitives";
    case Metric::kErroneous:
      return "erroneous";
    case Metric::kDumpHeight:
      return "dump_height";
  }
  return "?";
}

const char* metric_title(Metric m) {
  switch (m) {
    case Metric::kCycleTime:
      return "Cycle time [s]";
    case Metric::kPrimitives:
      return "Action primitives executed per cycle";
    case Metric::kErroneous:
      return "Erroneous action primitives per cycle";
    case Metric::kDumpHeight:
      return "Dump height above the bed [m]";
  }
  return "?";
}

double metric_value(const SessionMetrics& s, Metric m) {
  switch (m) {
    case Metric::kCycleTime:
      return s.cycle_time;
    case Metric::kPrimitives:
      return s.primitives;
    case Metric::kErroneous:
      return s.erroneous;
    case Metric::kDumpHeight:
      return s.dump_height;
  }
  return std::nan("");
}

std::vector<MetricAnalysis> analyze(const StudyResult& result) {
  std::vector<MetricAnalysis> out;
  const bool has_retention = result.config.retention_cycles > 0;
  for (const bool retention : {false, true}) {
    if (retention && !has_retention) break;
    for (const Metric m : kMetrics) {
      MetricAnalysis a;
      a.metric = m;
      a.retention = retention;
      std::vector<std::vector<double>> values(kGroups);
      for (const ParticipantResult& p : result.participants) {
        const double v = metric_value(retention ? p.retention : p.training, m);
        if (!std::isnan(v)) values[static_cast<std::size_t>(p.group)].push_back(v);
      }
      a.tested = true;
      for (int g = 0; g < kGroups; ++g) {
        a.summary[static_cast<std::size_t>(g)] = summarize(values[static_cast<std::size_t>(g)]);
        a.tested = a.tested && values[static_cast<std::size_t>(g)].size() >= 2;
      }
      if (a.tested) {
        a.anova = one_way_anova(values);
        a.kruskal = kruskal_wallis(values);
        const std::array<std::pair<Group, Group>, 3> pairs = {
            std::pair{Group::kNone, Group::kCircles}, std::pair{Group::kNone, Group::kBars},
            std::pair{Group::kCircles, Group::kBars}};
        std::vector<double> pw, pm;
        for (std::size_t i = 0; i < pairs.size(); ++i) {
          PairwiseResult& r = a.pairs[i];
          r.a = pairs[i].first;
          r.b = pairs[i].second;
          const auto& va = values[static_cast<std::size_t>(r.a)];
          const auto& vb = values[static_cast<std::size_t>(r.b)];
          r.welch = welch_t(va, vb);
          r.mann_whitney = mann_whitney(va, vb);
          pw.push_back(r.welch.p);
          pm.push_back(r.mann_whitney.p);
        }
        const std::vector<double> hw = holm_adjust(pw), hm = holm_adjust(pm);
        for (std::size_t i = 0; i < pairs.size(); ++i) {
          a.pairs[i].welch_holm = hw[i];
          a.pairs[i].mann_whitney_holm = hm[i];
        }
      }
      out.push_back(a);
    }
  }
  return out;
}

std::string participants_csv(const StudyResult& result) {
  const bool retention = result.config.retention_cycles > 0;
  std::string s =
      "id,group,group_index,cycle_time,primitives,erroneous,dump_height,cycles,completed,spills,"
      "region_fraction,match_fraction,beliefs_before,beliefs_after";
  if (retention) {
    s += ",retention_cycle_time,retention_primitives,retention_erroneous,retention_dump_height,"
         "retention_cycles,retention_completed";
  }
  s += "\n";
  for (const ParticipantResult& p : result.participants) {
    const SessionMetrics& t = p.training;
    s += fmt("%zu,%s,%d,%s,%s,%s,%s,%zu,%zu,%zu,%s,%s,%zu,%zu", p.id, group_name(p.group),
             static_cast<int>(p.group), num(t.cycle_time, 3).c_str(), num(t.primitives, 3).c_str(),
             num(t.erroneous, 3).c_str(), num(t.dump_height, 4).c_str(), t.cycles, t.completed,
             t.spills, num(p.region_fraction, 4).c_str(), num(p.match_fraction, 4).c_str(),
             p.beliefs_before, p.beliefs_after);
    if (retention) {
      const SessionMetrics& r = p.retention;
      s += fmt(",%s,%s,%s,%s,%zu,%zu", num(r.cycle_time, 3).c_str(), num(r.primitives, 3).c_str(),
               num(r.erroneous, 3).c_str(), num(r.dump_height, 4).c_str(), r.cycles, r.completed);
    }
    s += "\n";
  }
  return s;
}

std::string cycles_csv(const StudyResult& result) {
  std::string s =
      "timestamp,participant,group,session,cycle,start,cycle_time,primitives,erroneous,"
      "dump_height,completed,spills\n";
  for (const CycleRow& c : result.cycles) {
    const CycleMetrics& m = c.metrics;
    s += fmt("%.2f,%zu,%s,%s,%zu,%.2f,%.2f,%zu,%zu,%s,%d,%zu\n", c.timestamp, c.participant,
             group_name(c.group), session_name(c.retention), c.cycle, m.start, m.cycle_time,
             m.primitives, m.erroneous, num(m.dump_height, 4).c_str(), m.completed ? 1 : 0,
             m.spills);
  }
  return s;
}

namespace {

void metric_section(std::string& s, const MetricAnalysis& a) {
  const int d = decimals_of(a.metric);
  s += fmt("### %s\n\n", metric_title(a.metric));
  s += "| group | n | mean | SD | median | Q1 | Q3 |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (int g = 0; g < kGroups; ++g) {
    const Summary& x = a.summary[static_cast<std::size_t>(g)];
    s += fmt("| %s | %zu | %s | %s | %s | %s | %s |\n", group_label(static_cast<Group>(g)).c_str(),
             x.n, num(x.mean, d).c_str(), num(x.sd, d).c_str(), num(x.median, d).c_str(),
             num(x.q1, d).c_str(), num(x.q3, d).c_str());
  }
  s += "\n";
  if (!a.tested) {
    s += "Not tested: a group has fewer than two values.\n\n";
    return;
  }
  s += fmt("- One-way ANOVA: F(%.0f, %.0f) = %s, p = %s, eta^2 = %s\n", a.anova.df_between,
           a.anova.df_within, num(a.anova.f, 3).c_str(), pval(a.anova.p).c_str(),
           num(a.anova.eta_squared, 3).c_str());
  s += fmt("- Kruskal-Wallis (tie-corrected): H = %s, df = %.0f, p = %s\n\n",
           num(a.kruskal.h, 3).c_str(), a.kruskal.df, pval(a.kruskal.p).c_str());
  s += "| comparison | mean difference | Welch t | df | p | p (Holm) | Mann-Whitney U | z | p | "
       "p (Holm) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const PairwiseResult& r : a.pairs) {
    s += fmt("| %s - %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", group_label(r.a).c_str(),
             group_label(r.b).c_str(), num(r.welch.mean_difference, d).c_str(),
             num(r.welch.t, 3).c_str(), num(r.welch.df, 1).c_str(), pval(r.welch.p).c_str(),
             pval(r.welch_holm).c_str(), num(r.mann_whitney.u, 1).c_str(),
             num(r.mann_whitney.z, 3).c_str(), pval(r.mann_whitney.p).c_str(),
             pval(r.mann_whitney_holm).c_str());
  }
  s += "\n";
}

std::string verdict(bool significant, bool favourable) {
  if (!significant) return "not supported (no significant difference)";
  return favourable ? "supported" : "reversed (significant, in the other direction)";
}

// Lower is better for all four metrics.
void claims_table(std::string& s, const std::vector<MetricAnalysis>& analysis, bool retention) {
  s += "| metric | claim | test | p | result |\n|---|---|---|---:|---|\n";
  for (const MetricAnalysis& a : analysis) {
    if (a.retention != retention || !a.tested) continue;
    const char* title = metric_title(a.metric);
    s += fmt("| %s | the three groups differ | one-way ANOVA | %s | %s |\n", title,
             pval(a.anova.p).c_str(), a.anova.p < kAlpha ? "supported" : "not supported");
    s += fmt("| %s | the three groups differ | Kruskal-Wallis | %s | %s |\n", title,
             pval(a.kruskal.p).c_str(), a.kruskal.p < kAlpha ? "supported" : "not supported");
    for (const PairwiseResult& r : a.pairs) {
      const bool gui_pair = r.a != Group::kNone;
      const std::string claim = gui_pair ? "circles and bars differ"
                                         : group_label(r.b) + " lower than no GUI" +
                                               (retention ? " (trained with it)" : "");
      const bool favourable_w = gui_pair || r.welch.mean_difference > 0.0;
      const bool favourable_m = gui_pair || r.mann_whitney.z > 0.0;
      s += fmt("| %s | %s | Welch t, Holm | %s | %s |\n", title, claim.c_str(),
               pval(r.welch_holm).c_str(), verdict(r.welch_holm < kAlpha, favourable_w).c_str());
      s += fmt("| %s | %s | Mann-Whitney U, Holm | %s | %s |\n", title, claim.c_str(),
               pval(r.mann_whitney_holm).c_str(),
               verdict(r.mann_whitney_holm < kAlpha, favourable_m).c_str());
    }
  }
  s += "\n";
}

// Sums per group of the diagnostics the report shows as group means.
struct GroupTotals {
  std::array<std::size_t, kGroups> n{};
  std::array<double, kGroups> region{}, match{}, timeouts{}, spills{}, before{}, after{};
};

GroupTotals group_totals(const StudyResult& result) {
  GroupTotals t;
  auto& n = t.n;
  auto& region = t.region;
  auto& match = t.match;
  auto& timeouts = t.timeouts;
  auto& spills = t.spills;
  auto& before = t.before;
  auto& after = t.after;
  for (const ParticipantResult& p : result.participants) {
    const auto g = static_cast<std::size_t>(p.group);
    ++n[g];
    region[g] += p.region_fraction;
    match[g] += p.match_fraction;
    timeouts[g] += static_cast<double>(p.training.cycles - p.training.completed);
    spills[g] += static_cast<double>(p.training.spills);
    before[g] += static_cast<double>(p.beliefs_before);
    after[g] += static_cast<double>(p.beliefs_after);
  }
  return t;
}

void setup_section(std::string& s, const StudyResult& result, const GroupTotals& t,
                   const ReportContext& context) {
  const StudyConfig& c = result.config;
  const auto& n = t.n;
  s += "# Simulated teaching study\n\n";
  s += "Simulated novices, not people: read docs/study.md for the model and its limits.\n\n";
  s += "## Setup\n\n";
  s +=
      fmt("- Participants: %zu (no GUI %zu, circles %zu, bars %zu), randomly assigned; seed %llu\n",
          result.participants.size(), n[0], n[1], n[2], static_cast<unsigned long long>(c.seed));
  s +=
      fmt("- Training session: %zu truck-loading cycles in a fresh random configuration, with "
          "the group's screen; a cycle without a dump after %.0f s ends the session\n",
          c.cycles, c.max_cycle_time);
  if (c.retention_cycles > 0) {
    s +=
        fmt("- Retention session: %zu cycles in another fresh configuration, no screen for "
            "anyone\n",
            c.retention_cycles);
  }
  s += fmt("- Robot: %s, control pattern %s; policy: %s (%zu subgoals, %zu primitives)\n",
           context.robot.c_str(), c.pattern.c_str(), context.policy.c_str(), context.subgoals,
           context.primitives);
  s += fmt("- Configuration: %s\n", context.config.c_str());
  s += fmt("- Simulated: %zu samples at 25 Hz, %.1f s of operation\n\n", result.samples,
           result.simulated_time);
  s += "Metrics per participant are means over its cycles (docs/study.md, \"Definitions\"): "
       "cycle time from the previous dump (or the session start) to this dump, action primitives "
       "executed = changes of the Instructor's debounced operator primitive, erroneous action "
       "primitives = rising edges of Instruction::erroneous, dump height = tool height above the "
       "truck bed when the load is released over the bed. Lower is better for all four.\n\n";
}

void summary_section(std::string& s, const std::vector<MetricAnalysis>& analysis) {
  // Summary: per metric and guided group, what the rank test (Holm) says against no GUI.
  s += "## Summary (training session, Mann-Whitney U with Holm correction, alpha 0.05)\n\n";
  for (const MetricAnalysis& a : analysis) {
    if (a.retention || !a.tested) continue;
    std::string line = std::string("- ") + metric_title(a.metric) + ": ";
    for (std::size_t i = 0; i < 2; ++i) {
      const PairwiseResult& r = a.pairs[i];
      const bool sig = r.mann_whitney_holm < kAlpha;
      line += group_label(r.b) +
              (sig ? (r.mann_whitney.z > 0.0 ? " better than" : " worse than")
                   : " not different from") +
              " no GUI";
      line += "; ";
    }
    const PairwiseResult& g = a.pairs[2];
    line += g.mann_whitney_holm < kAlpha ? "circles and bars differ"
                                         : "circles vs bars: no "
                                           "difference detected";
    s += line + fmt(" (p = %s, %s, %s)\n", pval(a.pairs[0].mann_whitney_holm).c_str(),
                    pval(a.pairs[1].mann_whitney_holm).c_str(), pval(g.mann_whitney_holm).c_str());
  }
  s += "\nLower is better for every metric. Why guidance can make this model worse is explained "
       "in docs/study.md (\"Reading the results\"); the diagnostics below show how rarely the "
       "novices' states fall inside a subgoal region, where the instruction is updated.\n\n";
}

void diagnostics_section(std::string& s, const GroupTotals& t) {
  const auto& n = t.n;
  s += "## Diagnostics (training session, group means)\n\n";
  s += "| group | samples in a subgoal region | samples matching the instruction | "
       "timed-out cycles | spills | sticks believed right before / after |\n"
       "|---|---:|---:|---:|---:|---:|\n";
  for (int g = 0; g < kGroups; ++g) {
    const auto i = static_cast<std::size_t>(g);
    const double k = n[i] > 0 ? static_cast<double>(n[i]) : 1.0;
    s += fmt("| %s | %s | %s | %s | %s | %s / %s |\n", group_label(static_cast<Group>(g)).c_str(),
             num(t.region[i] / k, 3).c_str(), num(t.match[i] / k, 3).c_str(),
             num(t.timeouts[i] / k, 2).c_str(), num(t.spills[i] / k, 2).c_str(),
             num(t.before[i] / k, 2).c_str(), num(t.after[i] / k, 2).c_str());
  }
  s += "\n";
}

void method_sections(std::string& s) {
  s += "## Which test supports which claim\n\n";
  s += "- *The groups differ* (omnibus): one-way ANOVA (means, assumes normal residuals and equal "
       "variances) and Kruskal-Wallis (ranks, no normality assumption). Either only says that "
       "some group differs.\n";
  s += "- *A guided group does better than no GUI*: the pairwise Welch t test (means, unequal "
       "variances) and the Mann-Whitney U test (ranks) for no GUI vs circles and no GUI vs bars, "
       "significant after the Holm correction over the three pairs, with the guided group lower.\n";
  s += "- *The two GUIs do not differ*: no test here can support it. A non-significant circles "
       "vs bars comparison means only that no difference was detected at this sample size; "
       "showing equivalence would need an equivalence test (e.g. TOST) with a stated margin.\n";
  s +=
      fmt("- Significance level %.2f throughout; p-values from Boost.Math (fisher_f, "
          "chi_squared, students_t, normal).\n\n",
          kAlpha);

  s += "## What the simulation shows and what it cannot show\n\n";
  s += "It shows what the instruction policy's output does for an operator model that uses "
       "exactly the information each screen carries, in closed loop with the same Instructor "
       "code the policy server runs: whether bars (direction and magnitude per axis) or circles "
       "(right/wrong per stick) change stick choices, errors, cycle times and dump heights of "
       "such a model, and how often a novice's states fall inside the subgoal regions learnt "
       "from the experts (the instruction is only recomputed there; see the diagnostics).\n\n";
  s += "It cannot show how people respond. The novice is a hand-written model: its task "
       "knowledge, mistakes, learning and the way it reads each screen are assumptions with "
       "parameters chosen by hand (config/study.yaml), not fitted to human data. Attention, "
       "workload, trust, motivation, fatigue, the effect of the display on looking at the "
       "machine, and a day's sleep between training and retention are absent or reduced to one "
       "probability. The experts are scripted, so the policy is more regular than one learnt "
       "from people. Group differences here are consequences of the model; they neither confirm "
       "nor refute the paper's human results, and the absolute values (seconds, counts, metres) "
       "are not predictions for people.\n";
}

}  // namespace

std::string report_markdown(const StudyResult& result, const std::vector<MetricAnalysis>& analysis,
                            const ReportContext& context) {
  const StudyConfig& c = result.config;
  const GroupTotals totals = group_totals(result);
  std::string s;
  setup_section(s, result, totals, context);
  summary_section(s, analysis);
  diagnostics_section(s, totals);
  for (const bool retention : {false, true}) {
    if (retention && c.retention_cycles == 0) break;
    s += retention ? "## Retention session (no guidance for anyone)\n\n"
                   : "## Training session (guided groups see their screen)\n\n";
    for (const MetricAnalysis& a : analysis) {
      if (a.retention == retention) metric_section(s, a);
    }
    s += retention ? "### Claims, retention\n\n" : "### Claims, training\n\n";
    claims_table(s, analysis, retention);
  }

  method_sections(s);
  return s;
}

std::string gnuplot_script(const std::string& csv_path, const std::string& png_path,
                           bool retention) {
  const char* prefix = retention ? "retention_" : "";
  std::string s;
  s += "# Box plots of the four study metrics by group (generated by coteach study).\n";
  s += "set terminal pngcairo size 1600,450 font 'sans,10'\n";
  s += "set output '" + png_path + "'\n";
  s += "set datafile separator ','\n";
  s += "set datafile missing 'NaN'\n";
  s += "set datafile columnheaders\n";
  s += "set style data boxplot\n";
  s += "set style boxplot outliers pointtype 7\n";
  s += "set style fill solid 0.4 border -1\n";
  s += "set boxwidth 0.5\n";
  s += "set pointsize 0.5\n";
  s += "unset key\n";
  s += "set xtics ('no GUI' 0, 'circles' 1, 'bars' 2)\n";
  s += "set xrange [-0.6:2.6]\n";
  s += "set grid ytics\n";
  s += "set multiplot layout 1,4 title '" + std::string(retention ? "Retention" : "Training") +
       " session: per-participant means over cycles'\n";
  struct Panel {
    const char* column;
    const char* title;
  };
  const Panel panels[4] = {{"cycle_time", "Average cycle time [s]"},
                           {"primitives", "Action primitives per cycle"},
                           {"erroneous", "Erroneous actions per cycle"},
                           {"dump_height", "Dump height [m]"}};
  for (const Panel& p : panels) {
    const std::string col = std::string(prefix) + p.column;
    s += "set title '" + std::string(p.title) + "'\n";
    s += "plot for [g=0:2] '" + csv_path + "' using (g):(column(3) == g ? column('" + col +
         "') : NaN) lc g+1\n";
  }
  s += "unset multiplot\n";
  return s;
}

}  // namespace coteach::study
