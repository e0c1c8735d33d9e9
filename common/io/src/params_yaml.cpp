#include "coteach/io/params_yaml.hpp"
#include "coteach/io/text_file.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "coteach/io/error.hpp"
#include "params_section.hpp"

namespace coteach::io {
namespace detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Range {
  double lo;
  bool lo_open;
  double hi;
  bool hi_open;
  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi) && !std::isnan(v);
  }
  std::string text() const {
    return std::string(lo_open ? "(" : "[") + format_double(lo) + ", " +
           (std::isinf(hi) ? std::string("inf") : format_double(hi)) + (hi_open ? ")" : "]");
  }
};

// The one table of parameter ranges, used for files and for command-line values alike.
constexpr Range kEta{0.0, true, 1.0, true};
constexpr Range kMinDuration{0.0, false, kInf, true};
constexpr Range kFraction{0.0, false, 1.0, true};
constexpr Range kPositive{0.0, true, kInf, true};
constexpr Range kNonNegative{0.0, false, kInf, true};
constexpr Range kProbability{0.0, false, 1.0, false};
constexpr Range kUnitInterval{0.0, true, 1.0, false};

void check(const std::string& source, const std::string& field, double v, const Range& range) {
  if (!range.contains(v)) {
    throw InputError(source, 0, field, "must be in " + range.text() + ", found " +
                                           format_double(v));
  }
}

// Reads `key` of `map` into `value` when present (or required).
class ParamReader {
 public:
  ParamReader(const Reader& r, bool require_all) : r_(r), require_all_(require_all) {}

  std::optional<Node> node(const Node& map, const char* key) const {
    if (require_all_) return r_.get(map, key);
    return r_.find(map, key);
  }
  void number(const Node& map, const char* key, const Range& range, double& value) const {
    if (const auto n = node(map, key)) {
      const double v = r_.number(*n);
      if (!range.contains(v)) r_.fail(*n, "must be in " + range.text() + ", found " + n->scalar());
      value = v;
    }
  }
  void integer(const Node& map, const char* key, int& value) const {
    if (const auto n = node(map, key)) {
      const std::int64_t v = r_.integer(*n);
      if (v < 1 || v > 1000000) r_.fail(*n, "must be an integer in [1, 1000000]");
      value = static_cast<int>(v);
    }
  }
  const Reader& r_;
  bool require_all_;
};

}  // namespace

void write_params(std::string& out, const PolicyParams& q, int indent) {
  const std::string i0(static_cast<std::size_t>(indent), ' ');
  const std::string i1 = i0 + "  ";
  out += i0 + "segmentation:\n";
  out += i1 + "eta: " + format_double(q.segmentation.eta) + "\n";
  out += i1 + "min_duration: " + format_double(q.segmentation.min_duration) + "\n";
  out += i1 + "min_motion_fraction: " + format_double(q.segmentation.min_motion_fraction) + "\n";
  out += i1 + "max_iterations: " + std::to_string(q.segmentation.max_iterations) + "\n";
  out += i1 + "class_fit: " + std::string(class_fit_name(q.segmentation.class_fit)) + "\n";
  out += i0 + "dpmirl:\n";
  out += i1 + "lambda: " + format_double(q.dpmirl.lambda) + "\n";
  out += i1 + "pitch_weight: " + format_double(q.dpmirl.pitch_weight) + "\n";
  out += i1 + "covariance_floor: " + flow_vector(q.dpmirl.covariance_floor) + "\n";
  out += i1 + "max_iterations: " + std::to_string(q.dpmirl.max_iterations) + "\n";
  out += i0 + "smoothing: " + format_double(q.smoothing) + "\n";
  out += i0 + "error_probability: " + format_double(q.error_probability) + "\n";
  out += i0 + "gate_mahalanobis2: " + format_double(q.gate_mahalanobis2) + "\n";
  const GuidanceParams& g = q.guidance;
  out += i0 + "guidance:\n";
  out += i1 + "arrive_mahalanobis2: " + format_double(g.arrive_mahalanobis2) + "\n";
  out += i1 + "stay_mahalanobis2: " + format_double(g.stay_mahalanobis2) + "\n";
  out += i1 + "approach_time: " + format_double(g.approach_time) + "\n";
  out += i1 + "min_speed_fraction: " + format_double(g.min_speed_fraction) + "\n";
  out += i1 + "min_hold: " + format_double(g.min_hold) + "\n";
  out += i1 + "reversal_window: " + format_double(g.reversal_window) + "\n";
  out += i1 + "adopt_time: " + format_double(g.adopt_time) + "\n";
  out += i1 + "reaction_prior: " + format_double(g.reaction_prior) + "\n";
  out += i1 + "restart_time: " + format_double(g.restart_time) + "\n";
}

PolicyParams read_params(const Reader& r, const Node& map, bool require_all) {
  PolicyParams p;
  const ParamReader pr(r, require_all);
  auto keys = [&](const Node& m, std::initializer_list<std::string_view> k) {
    if (require_all) {
      r.check_keys(m, k);
    } else {
      r.check_keys(m, {}, k);
    }
  };
  keys(map, {"segmentation", "dpmirl", "smoothing", "error_probability", "gate_mahalanobis2",
             "guidance"});
  if (const auto seg = pr.node(map, "segmentation")) {
    if (require_all) {
      // class_fit was added within schema coteach-policy/2: optional in a policy file, and a
      // policy written before it was fitted by k-means.
      r.check_keys(*seg, {"eta", "min_duration", "min_motion_fraction", "max_iterations"},
                   {"class_fit"});
      p.segmentation.class_fit = ClassFit::kKMeans;
    } else {
      r.check_keys(*seg, {},
                   {"eta", "min_duration", "min_motion_fraction", "max_iterations", "class_fit"});
    }
    pr.number(*seg, "eta", kEta, p.segmentation.eta);
    pr.number(*seg, "min_duration", kMinDuration, p.segmentation.min_duration);
    pr.number(*seg, "min_motion_fraction", kFraction, p.segmentation.min_motion_fraction);
    pr.integer(*seg, "max_iterations", p.segmentation.max_iterations);
    if (const auto fit = r.find(*seg, "class_fit")) {
      const std::string name = r.string(*fit);
      if (name == "kmeans") {
        p.segmentation.class_fit = ClassFit::kKMeans;
      } else if (name == "em") {
        p.segmentation.class_fit = ClassFit::kEm;
      } else if (name == "auto" && !require_all) {
        p.segmentation.class_fit = ClassFit::kAuto;
      } else if (name == "auto") {
        r.fail(*fit, "must be 'kmeans' or 'em' in a policy file: 'auto' is resolved when the "
                     "policy is trained");
      } else {
        r.fail(*fit, std::string(require_all ? "must be 'kmeans' or 'em'"
                                             : "must be 'kmeans', 'em' or 'auto'") +
                         ", found '" + name + "'");
      }
    }
  }
  if (const auto dp = pr.node(map, "dpmirl")) {
    keys(*dp, {"lambda", "pitch_weight", "covariance_floor", "max_iterations"});
    pr.number(*dp, "lambda", kPositive, p.dpmirl.lambda);
    pr.number(*dp, "pitch_weight", kPositive, p.dpmirl.pitch_weight);
    if (const auto floor = pr.node(*dp, "covariance_floor")) {
      p.dpmirl.covariance_floor = r.vector(*floor, 4);
      for (std::size_t i = 0; i < 4; ++i) {
        if (!(p.dpmirl.covariance_floor[static_cast<Eigen::Index>(i)] > 0.0)) {
          r.fail(r.at(*floor, i), "must be greater than 0 (it keeps covariances invertible)");
        }
      }
    }
    pr.integer(*dp, "max_iterations", p.dpmirl.max_iterations);
  }
  pr.number(map, "smoothing", kNonNegative, p.smoothing);
  pr.number(map, "error_probability", kProbability, p.error_probability);
  pr.number(map, "gate_mahalanobis2", kPositive, p.gate_mahalanobis2);
  if (const auto g = pr.node(map, "guidance")) {
    const std::initializer_list<std::string_view> listed = {
        "arrive_mahalanobis2", "approach_time", "min_speed_fraction", "min_hold",
        "reversal_window",     "adopt_time",    "reaction_prior"};
    if (require_all) {
      r.check_keys(*g, listed, {"stay_mahalanobis2", "restart_time"});
    } else {
      r.check_keys(*g, {}, {"arrive_mahalanobis2", "stay_mahalanobis2", "approach_time",
                            "min_speed_fraction", "min_hold", "reversal_window", "adopt_time",
                            "reaction_prior", "restart_time"});
    }
    GuidanceParams& q = p.guidance;
    pr.number(*g, "arrive_mahalanobis2", kPositive, q.arrive_mahalanobis2);
    // Added within schema coteach-policy/2: optional, so policies written before it still load
    // (with the default).
    ParamReader(r, false).number(*g, "stay_mahalanobis2", kPositive, q.stay_mahalanobis2);
    pr.number(*g, "approach_time", kNonNegative, q.approach_time);
    pr.number(*g, "min_speed_fraction", kUnitInterval, q.min_speed_fraction);
    pr.number(*g, "min_hold", kNonNegative, q.min_hold);
    pr.number(*g, "reversal_window", kNonNegative, q.reversal_window);
    pr.number(*g, "adopt_time", kNonNegative, q.adopt_time);
    pr.number(*g, "reaction_prior", kNonNegative, q.reaction_prior);
    ParamReader(r, false).number(*g, "restart_time", kNonNegative, q.restart_time);
  }
  return p;
}

}  // namespace detail

PolicyParams parse_policy_params(const std::string& yaml_text, const std::string& source_name) {
  const detail::Reader r(source_name);
  const detail::Node root = r.parse(yaml_text);
  r.expect_map(root);
  return detail::read_params(r, root, false);
}

PolicyParams load_policy_params(const std::filesystem::path& path) {
  return parse_policy_params(read_text_file(path, InputKind::kConfig), path.string());
}

std::string policy_params_to_yaml(const PolicyParams& params) {
  std::string out = "# coteach training parameters (docs/config.md)\n";
  detail::write_params(out, params, 0);
  return out;
}

void validate_policy_params(const PolicyParams& p, const std::string& source) {
  using detail::check;
  check(source, "segmentation.eta", p.segmentation.eta, detail::kEta);
  check(source, "segmentation.min_duration", p.segmentation.min_duration, detail::kMinDuration);
  check(source, "segmentation.min_motion_fraction", p.segmentation.min_motion_fraction,
        detail::kFraction);
  check(source, "dpmirl.lambda", p.dpmirl.lambda, detail::kPositive);
  check(source, "dpmirl.pitch_weight", p.dpmirl.pitch_weight, detail::kPositive);
  check(source, "smoothing", p.smoothing, detail::kNonNegative);
  check(source, "error_probability", p.error_probability, detail::kProbability);
  check(source, "gate_mahalanobis2", p.gate_mahalanobis2, detail::kPositive);
  const GuidanceParams& g = p.guidance;
  check(source, "guidance.arrive_mahalanobis2", g.arrive_mahalanobis2, detail::kPositive);
  check(source, "guidance.stay_mahalanobis2", g.stay_mahalanobis2, detail::kPositive);
  check(source, "guidance.approach_time", g.approach_time, detail::kNonNegative);
  check(source, "guidance.min_speed_fraction", g.min_speed_fraction, detail::kUnitInterval);
  check(source, "guidance.min_hold", g.min_hold, detail::kNonNegative);
  check(source, "guidance.reversal_window", g.reversal_window, detail::kNonNegative);
  check(source, "guidance.adopt_time", g.adopt_time, detail::kNonNegative);
  check(source, "guidance.reaction_prior", g.reaction_prior, detail::kNonNegative);
  check(source, "guidance.restart_time", g.restart_time, detail::kNonNegative);
}

}  // namespace coteach::io
