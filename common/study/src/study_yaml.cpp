#include "coteach/study/study_yaml.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/text_file.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <utility>
#include <vector>

#include "coteach/io/error.hpp"

namespace coteach::study {
namespace {

int line_of(const YAML::Node& n, int fallback) {
  if (!n.IsDefined() || n.IsNull()) return fallback;
  return n.Mark().line >= 0 ? n.Mark().line + 1 : fallback;
}

class Parser {
 public:
  explicit Parser(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(int line, const std::string& field, const std::string& message) const {
    throw io::InputError(source_, line, field, message);
  }

  double number(const YAML::Node& n, int line, const std::string& field) const {
    if (!n.IsScalar()) fail(line, field, "expected a number");
    const std::string& text = n.Scalar();
    double v = 0.0;
    const char* begin = text.data() + (!text.empty() && text.front() == '+');
    const auto r = std::from_chars(begin, text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v)) {
      fail(line, field, "expected a finite number, found '" + io::excerpt(text) + "'");
    }
    return v;
  }

  double positive(const YAML::Node& n, int line, const std::string& field) const {
    const double v = number(n, line, field);
    if (!(v > 0.0)) fail(line, field, "must be positive");
    return v;
  }

  double non_negative(const YAML::Node& n, int line, const std::string& field) const {
    const double v = number(n, line, field);
    if (v < 0.0) fail(line, field, "must not be negative");
    return v;
  }

  std::size_t count(const YAML::Node& n, int line, const std::string& field) const {
    const double v = number(n, line, field);
    if (v < 0.0 || v != std::floor(v) || v > 1e9) fail(line, field, "expected a whole number >= 0");
    return static_cast<std::size_t>(v);
  }

  std::string text(const YAML::Node& n, int line, const std::string& field) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail(line, field, "expected a name");
    return n.Scalar();
  }

  /// [lo, hi] with lo <= hi, both within [min, max].
  sim::Range range(const YAML::Node& n, int line, const std::string& field, double min,
                   double max) const {
    if (!n.IsSequence() || n.size() != 2) fail(line, field, "expected [low, high]");
    sim::Range r{number(n[0], line, field), number(n[1], line, field)};
    if (r.lo > r.hi) fail(line, field, "low must not exceed high");
    if (r.lo < min || r.hi > max) {
      std::ostringstream os;
      os << "values must lie in [" << min << ", " << max << "]";
      fail(line, field, os.str());
    }
    return r;
  }

  using Handler = std::function<void(const YAML::Node&, int, const std::string&)>;

  void section(const YAML::Node& map, int line, const std::string& name,
               const std::vector<std::pair<std::string, Handler>>& keys) const {
    if (!map.IsMap()) fail(line, name, "expected a mapping");
    std::vector<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const int key_line = line_of(it->first, line);
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string();
      const std::string field = name.empty() ? key : name + "." + key;
      for (const auto& s : seen) {
        if (s == key) fail(key_line, field, "duplicate key");
      }
      seen.push_back(key);
      const Handler* handler = nullptr;
      for (const auto& [k, h] : keys) {
        if (k == key) handler = &h;
      }
      if (!handler) {
        std::string expected;
        for (const auto& kv : keys) expected += (expected.empty() ? "" : ", ") + kv.first;
        fail(key_line, field, "unknown key (expected one of: " + expected + ")");
      }
      (*handler)(it->second, line_of(it->second, key_line), field);
    }
  }

 private:
  std::string source_;
};

using N = const YAML::Node&;
using S = const std::string&;
using Keys = std::vector<std::pair<std::string, Parser::Handler>>;

// The keys of each section of config/study.yaml (docs/study.md), each with its range check.
Keys study_keys(const Parser& p, StudyConfig& c) {
  return {
    {"cycles", [&](N n, int l, S f) {
      c.cycles = p.count(n, l, f);
      if (c.cycles == 0) p.fail(l, f, "must be at least 1");
    }},
    {"retention_cycles", [&](N n, int l, S f) { c.retention_cycles = p.count(n, l, f); }},
    {"max_cycle_time", [&](N n, int l, S f) { c.max_cycle_time = p.positive(n, l, f); }},
    {"velocity_noise", [&](N n, int l, S f) { c.velocity_noise = p.non_negative(n, l, f); }},
    {"dead_zone", [&](N n, int l, S f) {
      c.dead_zone = p.non_negative(n, l, f);
      if (c.dead_zone >= 1.0) p.fail(l, f, "must be below 1");
    }},
    {"pattern", [&](N n, int l, S f) { c.pattern = p.text(n, l, f); }},
    {"demos", [&](N n, int l, S f) {
      c.demos = p.count(n, l, f);
      if (c.demos == 0) p.fail(l, f, "must be at least 1");
    }},
    {"demo_cycles", [&](N n, int l, S f) {
      c.demo_cycles = p.count(n, l, f);
      if (c.demo_cycles == 0) p.fail(l, f, "must be at least 1");
    }},
    {"demo_seed", [&](N n, int l, S f) { c.demo_seed = p.count(n, l, f); }},
  };
}

Keys plant_keys(const Parser& p, sim::PlantParams& pl) {
  return {
    {"hydraulic_lag", [&](N n, int l, S f) { pl.hydraulic_lag = p.non_negative(n, l, f); }},
    {"dig_radius", [&](N n, int l, S f) { pl.dig_radius = p.positive(n, l, f); }},
    {"dig_height", [&](N n, int l, S f) { pl.dig_height = p.positive(n, l, f); }},
    {"fill_curl", [&](N n, int l, S f) { pl.fill_curl = p.positive(n, l, f); }},
    {"dump_open", [&](N n, int l, S f) { pl.dump_open = p.positive(n, l, f); }},
    {"bed_half_length", [&](N n, int l, S f) { pl.bed_half_length = p.positive(n, l, f); }},
    {"bed_half_width", [&](N n, int l, S f) { pl.bed_half_width = p.positive(n, l, f); }},
  };
}

Keys novice_keys(const Parser& p, sim::NoviceParams& nv) {
  auto probability = [&p](sim::Range& r) {
    return [&p, &r](N n, int l, S f) { r = p.range(n, l, f, 0.0, 1.0); };
  };
  auto span = [&p](sim::Range& r, double max) {
    return [&p, &r, max](N n, int l, S f) { r = p.range(n, l, f, 0.0, max); };
  };
  return {
    {"reaction_time", span(nv.reaction_time, 5.0)},
    {"stick_confusion", probability(nv.stick_confusion)},
    {"direction_error", probability(nv.direction_error)},
    {"slip_probability", probability(nv.slip_probability)},
    {"gain", span(nv.gain, 10.0)},
    {"max_deflection", span(nv.max_deflection, 1.0)},
    {"gain_noise", span(nv.gain_noise, 1.0)},
    {"hesitation_probability", probability(nv.hesitation_probability)},
    {"hesitation_time", span(nv.hesitation_time, 30.0)},
    {"notice_probability", probability(nv.notice_probability)},
    {"learning_rate", probability(nv.learning_rate)},
    {"dump_clearance", span(nv.dump_clearance, 1.0)},
    {"perception_sd", span(nv.perception_sd, 0.5)},
    {"tolerance", span(nv.tolerance, 10.0)},
    {"concurrency", probability(nv.concurrency)},
    {"attention", probability(nv.attention)},
    {"compliance", probability(nv.compliance)},
    {"retention", probability(nv.retention)},
    {"imitation", probability(nv.imitation)},
    {"commitment", span(nv.commitment, 30.0)},
  };
}

}  // namespace

StudyConfig parse_study_config(const std::string& text, const std::string& source_name,
                               const StudyConfig& defaults) {
  Parser p(source_name);
  YAML::Node doc;
  try {
    io::check_yaml_shape(text, source_name);
    doc = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    p.fail(e.mark.line >= 0 ? e.mark.line + 1 : 0, "", "YAML syntax error: " + e.msg);
  }
  StudyConfig c = defaults;
  if (!doc.IsDefined() || doc.IsNull()) return c;  // an empty file keeps every default
  p.section(doc, 1, "", {
    {"study", [&](N s, int line, S name) { p.section(s, line, name, study_keys(p, c)); }},
    {"plant", [&](N s, int line, S name) { p.section(s, line, name, plant_keys(p, c.plant)); }},
    {"novice", [&](N s, int line, S name) {
      p.section(s, line, name, novice_keys(p, c.novice));
    }},
  });
  if (c.novice.reaction_time.lo <= 0.0) {
    p.fail(0, "novice.reaction_time", "must be positive");
  }
  return c;
}

StudyConfig load_study_config(const std::filesystem::path& path, const StudyConfig& defaults) {
  return parse_study_config(io::read_text_file(path, io::InputKind::kConfig), path.string(), defaults);
}

}  // namespace coteach::study
