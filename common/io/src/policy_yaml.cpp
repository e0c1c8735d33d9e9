#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/text_file.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/hash.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "params_section.hpp"
#include "yaml_util.hpp"

namespace coteach::io {
namespace {

using detail::flow_vector;
using detail::format_double;
using detail::Node;
using detail::Reader;
using detail::yaml_string;

constexpr std::string_view kHashKey = "content_hash:";
// Tolerance for derived probabilities: they are recomputed from the counts, so only rounding
// differences are acceptable.
constexpr double kProbabilityTolerance = 1e-9;

// ---------------------------------------------------------------------------------------------
// Writing

std::string indent(int n) { return std::string(static_cast<std::size_t>(n), ' '); }

/// "key:\n" followed by one "- [..]" line per row at the given indent.
void write_matrix(std::string& out, int level, const std::string& key, const Eigen::MatrixXd& m) {
  if (m.rows() == 0) {
    out += indent(level) + key + ": []\n";
    return;
  }
  out += indent(level) + key + ":\n";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    out += indent(level + 2) + "- " + flow_vector(m.row(r)) + "\n";
  }
}

std::string body_to_yaml(const InstructionPolicy& p) {
  std::string out;
  out += "schema: " + yaml_string(kPolicySchema) + "\n";
  out += "robot:\n";
  out += "  name: " + yaml_string(p.robot_name) + "\n";
  out += "  hash: " + yaml_string(p.robot_hash) + "\n";
  out += "  dof: " + std::to_string(p.dof) + "\n";
  out += "objects: " + detail::flow_strings(p.object_names) + "\n";

  out += "params:\n";
  detail::write_params(out, p.params, 2);

  out += "training:\n";
  out += "  demos: " + std::to_string(p.summary.demos) + "\n";
  out += "  samples: " + std::to_string(p.summary.samples) + "\n";
  out += "  segments: " + std::to_string(p.summary.segments) + "\n";
  out += "  duration: " + format_double(p.summary.duration) + "\n";

  out += "segmentation:\n";
  out += p.segmentation.joints.empty() ? "  joints: []\n" : "  joints:\n";
  for (const JointClassModel& j : p.segmentation.joints) {
    out += "    - classes:\n";
    for (std::size_t c = 0; c < 3; ++c) {
      const Gaussian1d& g = j.classes[c];
      out += "        - {mean: " + format_double(g.mean) +
             ", variance: " + format_double(g.variance) + ", weight: " + format_double(g.weight) +
             ", synthetic: " + (j.synthetic[c] ? "true" : "false") + "}\n";
    }
    out += "      iterations: " + std::to_string(j.iterations) + "\n";
  }

  out += p.subgoals.empty() ? "subgoals: []\n" : "subgoals:\n";
  for (const Subgoal& s : p.subgoals) {
    const std::string object =
        s.object < p.object_names.size() ? p.object_names[s.object] : std::to_string(s.object);
    out += "  - object: " + yaml_string(object) + "\n";
    out += "    mean: " + flow_vector(s.mean) + "\n";
    write_matrix(out, 4, "covariance", s.covariance);
    out += "    members: " + std::to_string(s.members) + "\n";
  }

  out += p.primitives.empty() ? "primitives: []\n" : "primitives:\n";
  for (const PrimitiveInfo& info : p.primitives) {
    // Always quoted: a code like "1223" must stay a string for every YAML reader.
    out += "  - code: \"" + primitive_to_string(info.code, p.dof) + "\"\n";
    out += "    segments: " + std::to_string(info.segments) + "\n";
    out += "    samples: " + std::to_string(info.samples) + "\n";
    out += "    velocity_mean: " + flow_vector(info.velocity_mean) + "\n";
    out += "    velocity_variance: " + flow_vector(info.velocity_variance) + "\n";
  }

  write_matrix(out, 0, "subgoal_counts", p.subgoal_counts);
  out += "subgoal_start_counts: " + flow_vector(p.subgoal_start_counts) + "\n";
  write_matrix(out, 0, "subgoal_transitions", p.subgoal_transitions());
  out += p.transition_counts.empty() ? "transitions: []\n" : "transitions:\n";
  for (std::size_t k = 0; k < p.transition_counts.size(); ++k) {
    out += "  - subgoal: " + std::to_string(k) + "\n";
    write_matrix(out, 4, "counts", p.transition_counts[k]);
    write_matrix(out, 4, "probabilities", p.primitive_transitions(k));
  }
  write_matrix(out, 0, "global_counts", p.global_counts);
  out += p.edges.empty() ? "edges: []\n" : "edges:\n";
  for (const SubgoalEdge& e : p.edges) {
    out += "  - {from: " + std::to_string(e.from) + ", primitive: \"" +
           primitive_to_string(e.primitive, p.dof) + "\", to: " + std::to_string(e.to) +
           ", count: " + std::to_string(e.count) +
           ", duration_mean: " + format_double(e.duration_mean) +
           ", duration_max: " + format_double(e.duration_max) +
           ", arrival_offset: " + flow_vector(e.arrival_offset) +
           (e.arrival_joints.size() == 0
                ? std::string()
                : ", arrival_joints: " + flow_vector(e.arrival_joints) +
                      ", arrival_joints_sd: " + flow_vector(e.arrival_joints_sd)) +
           (e.openings == 0 ? std::string() : ", openings: " + std::to_string(e.openings)) +
           "}\n";
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Reading

int read_int(const Reader& r, const Node& n, std::int64_t min) {
  const std::int64_t v = r.integer(n);
  if (v < min || v > std::numeric_limits<int>::max()) {
    r.fail(n, "must be an integer from " + std::to_string(min) + " to " +
                  std::to_string(std::numeric_limits<int>::max()));
  }
  return static_cast<int>(v);
}

/// A number within [lo, hi]; open bounds exclude the endpoint.
double read_range(const Reader& r, const Node& n, double lo, bool lo_open, double hi,
                  bool hi_open) {
  const double v = r.number(n);
  const bool ok = (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok) {
    std::string range = std::string(lo_open ? "(" : "[") + format_double(lo) + ", " +
                        (std::isinf(hi) ? std::string("inf") : format_double(hi)) +
                        (hi_open ? ")" : "]");
    r.fail(n, "must be in " + range + ", found " + n.scalar());
  }
  return v;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::MatrixXd read_counts(const Reader& r, const Node& n, std::size_t rows, std::size_t cols) {
  const Eigen::MatrixXd m = r.matrix(n, rows, cols);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (m(i, j) < 0.0) {
        r.fail(r.at(r.at(n, static_cast<std::size_t>(i)), static_cast<std::size_t>(j)),
               "counts must not be negative");
      }
    }
  }
  return m;
}

/// Probabilities are redundant with the counts; checking them catches files whose counts and
/// probabilities were edited apart.
void check_probabilities(const Reader& r, const Node& n, const Eigen::MatrixXd& counts,
                         double smoothing) {
  const auto rows = static_cast<std::size_t>(counts.rows());
  const Eigen::MatrixXd p = r.matrix(n, rows, rows);
  for (std::size_t i = 0; i < rows; ++i) {
    const Node row = r.at(n, i);
    for (std::size_t j = 0; j < rows; ++j) {
      const double v = p(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
      if (v < 0.0 || v > 1.0) r.fail(r.at(row, j), "a probability must be in [0, 1]");
    }
    const double sum = p.row(static_cast<Eigen::Index>(i)).sum();
    if (std::abs(sum - 1.0) > kProbabilityTolerance) {
      r.fail(row, "row " + std::to_string(i) + " sums to " + format_double(sum) + ", not 1");
    }
  }
  const Eigen::MatrixXd expected = smoothed_transitions(counts, smoothing);
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t j = 0; j < rows; ++j) {
      const auto ii = static_cast<Eigen::Index>(i);
      const auto jj = static_cast<Eigen::Index>(j);
      if (!(std::abs(p(ii, jj) - expected(ii, jj)) <= kProbabilityTolerance)) {
        r.fail(r.at(r.at(n, i), j), "probability " + format_double(p(ii, jj)) +
                                        " does not match the smoothed counts (" +
                                        format_double(expected(ii, jj)) + ")");
      }
    }
  }
}

void check_variances(const Reader& r, const Node& n, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!(v(i) > 0.0)) r.fail(r.at(n, static_cast<std::size_t>(i)), "variance must be > 0");
  }
}

Eigen::Matrix4d read_covariance(const Reader& r, const Node& n) {
  const Eigen::Matrix4d c = r.matrix(n, 4, 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    if (!(c(ii, ii) > 0.0)) r.fail(r.at(r.at(n, i), i), "diagonal entries must be > 0");
    for (std::size_t j = i + 1; j < 4; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      const double a = c(ii, jj);
      const double b = c(jj, ii);
      if (std::abs(a - b) > 1e-12 * std::max({1.0, std::abs(a), std::abs(b)})) {
        r.fail(r.at(r.at(n, i), j), "covariance is not symmetric: [" + std::to_string(i) + "][" +
                                        std::to_string(j) + "] = " + format_double(a) + " but [" +
                                        std::to_string(j) + "][" + std::to_string(i) +
                                        "] = " + format_double(b));
      }
    }
  }
  // Inference inverts it; a singular or indefinite matrix would give meaningless likelihoods.
  if (Eigen::LLT<Eigen::Matrix4d>(c).info() != Eigen::Success) {
    r.fail(n, "covariance is not positive definite");
  }
  return c;
}

bool is_hex_digest(const std::string& s) {
  if (s.size() != 64) return false;
  for (const char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) {
    s.remove_prefix(1);
  }
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) {
    s.remove_suffix(1);
  }
  return s;
}

/// Where the final "content_hash:" line starts, if there is one.
std::optional<std::size_t> hash_line_start(std::string_view text) {
  const std::size_t at = text.rfind("\n" + std::string(kHashKey));
  if (at != std::string_view::npos) return at + 1;
  if (text.substr(0, kHashKey.size()) == kHashKey) return 0;
  return std::nullopt;
}

/// Finds the final "content_hash:" line and checks it against the text before it; returns the
/// hash.
std::string check_content_hash(const Reader& r, const std::string& text) {
  const std::optional<std::size_t> found = hash_line_start(text);
  if (!found) {
    r.fail(0, "content_hash",
           "missing content_hash line: the file is truncated or was not written by coteach");
  }
  const std::size_t start = *found;
  const int line =
      1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(start), '\n'));
  const std::size_t eol = text.find('\n', start);
  const std::string_view value = trim(std::string_view(text).substr(
      start + kHashKey.size(),
      eol == std::string::npos ? std::string::npos : eol - start - kHashKey.size()));
  if (eol != std::string::npos && !trim(std::string_view(text).substr(eol)).empty()) {
    r.fail(line, "content_hash", "must be the last line of the file");
  }
  const std::string expected = policy_content_hash(text.substr(0, start));
  if (value != expected) {
    r.fail(line, "content_hash",
           "content hash mismatch: the file was modified, corrupted or truncated after it was "
           "written (recorded " +
               std::string(value) + ", computed " + expected + ")");
  }
  return expected;
}

// An edge's `arrival_joints` and `arrival_joints_sd`: both or neither, one finite number per
// joint, within 100 rad, deviations not negative.
void read_arrival_joints(const Reader& r, const Node& item, std::size_t dof, SubgoalEdge& e) {
  const auto mean = r.find(item, "arrival_joints");
  const auto sd = r.find(item, "arrival_joints_sd");
  if (!mean && !sd) return;
  if (!mean || !sd) {
    r.fail(mean ? *mean : *sd, "arrival_joints and arrival_joints_sd come together");
  }
  e.arrival_joints = r.vector(*mean, dof);
  if (!(e.arrival_joints.cwiseAbs().maxCoeff() <= 100.0)) r.fail(*mean, "must be within 100 rad");
  e.arrival_joints_sd = r.vector(*sd, dof);
  if (!(e.arrival_joints_sd.minCoeff() >= 0.0 && e.arrival_joints_sd.maxCoeff() <= 100.0)) {
    r.fail(*sd, "must be from 0 to 100 rad");
  }
}

}  // namespace

std::string policy_content_hash(const std::string& yaml_text_without_hash_line) {
  return sha256_hex(yaml_text_without_hash_line);
}

std::string policy_to_yaml(const InstructionPolicy& policy) {
  std::string out = body_to_yaml(policy);
  const std::string hash = policy_content_hash(out);
  out += std::string(kHashKey) + " " + hash + "\n";
  return out;
}

void save_policy(const std::filesystem::path& path, const InstructionPolicy& policy) {
  const std::string text = policy_to_yaml(policy);
  // A stored policy that cannot be loaded again is worse than no file: check before writing.
  try {
    parse_policy(text, path.string(), nullptr);
  } catch (const InputError& e) {
    throw std::runtime_error("refusing to write '" + path.string() +
                             "': the policy is invalid: field '" + e.field() + "': " + e.message());
  }
  write_file_atomic(path, text);
}

std::string policy_text_hash(std::string_view text) {
  const std::optional<std::size_t> start = hash_line_start(text);
  return policy_content_hash(std::string(text.substr(0, start.value_or(text.size()))));
}

InstructionPolicy parse_policy(const std::string& text, const std::string& source_name,
                               const RobotModel* expected_robot, std::string* content_hash) {
  const Reader r(source_name);
  const Node root = r.parse(text);
  r.expect_map(root);

  // Schema first: a robot file or manifest given by mistake gets a message that says so.
  const auto schema = r.find(root, "schema");
  if (!schema) r.fail(root.line, "schema", "missing: this is not a coteach policy file");
  if (r.string(*schema) == "coteach-policy/1") {
    r.fail(*schema, std::string("schema 'coteach-policy/1' predates the subgoal edges that the "
                                "goal-directed instructions need (expected ") +
                        kPolicySchema + "): retrain the policy with `coteach train`");
  }
  if (r.string(*schema) != kPolicySchema) {
    r.fail(*schema,
           "unsupported schema '" + schema->scalar() + "' (expected " + kPolicySchema + ")");
  }
  // Then integrity, so that a damaged file is reported as damaged rather than by whatever
  // field the damage happened to hit.
  const std::string text_hash = check_content_hash(r, text);
  if (content_hash != nullptr) *content_hash = text_hash;

  r.check_keys(root, {"schema", "robot", "objects", "params", "training", "segmentation",
                      "subgoals", "primitives", "subgoal_counts", "subgoal_start_counts",
                      "subgoal_transitions", "transitions", "global_counts", "edges",
                      "content_hash"});

  InstructionPolicy p;

  // robot
  const Node robot = r.get(root, "robot");
  r.check_keys(robot, {"name", "hash", "dof"});
  p.robot_name = r.nonempty_string(r.get(robot, "name"));
  const Node hash = r.get(robot, "hash");
  p.robot_hash = r.string(hash);
  if (!is_hex_digest(p.robot_hash)) r.fail(hash, "must be 64 lowercase hex digits (SHA-256)");
  const Node dof_node = r.get(robot, "dof");
  const std::size_t dof = r.count(dof_node);
  if (dof == 0 || dof > kMaxJoints) {
    r.fail(dof_node, "must be from 1 to " + std::to_string(kMaxJoints));
  }
  p.dof = dof;
  if (expected_robot) {
    if (expected_robot->dof() != dof) {
      r.fail(dof_node, "policy was trained for robot '" + p.robot_name + "' with " +
                           std::to_string(dof) + " joints, but robot '" + expected_robot->name +
                           "' has " + std::to_string(expected_robot->dof()));
    }
    const std::string expected_hash = robot_hash(*expected_robot);
    if (expected_hash != p.robot_hash) {
      r.fail(hash, "policy was trained for robot '" + p.robot_name + "' (hash " + p.robot_hash +
                       "), not '" + expected_robot->name + "' (hash " + expected_hash + ")");
    }
  }

  // objects
  const Node objects = r.get(root, "objects");
  const std::size_t object_count = r.size(objects);
  if (object_count == 0) r.fail(objects, "a policy needs at least one task object");
  for (std::size_t i = 0; i < object_count; ++i) {
    const Node item = r.at(objects, i);
    std::string name = r.nonempty_string(item);
    for (const std::string& other : p.object_names) {
      if (other == name) r.fail(item, "duplicate object name '" + name + "'");
    }
    p.object_names.push_back(std::move(name));
  }

  // params
  p.params = detail::read_params(r, r.get(root, "params"), true);
  const SegmentationParams& sp = p.params.segmentation;

  // training
  const Node training = r.get(root, "training");
  r.check_keys(training, {"demos", "samples", "segments", "duration"});
  p.summary.demos = r.count(r.get(training, "demos"));
  p.summary.samples = r.count(r.get(training, "samples"));
  p.summary.segments = r.count(r.get(training, "segments"));
  p.summary.duration = read_range(r, r.get(training, "duration"), 0.0, false, kInf, true);

  // segmentation model
  const Node segmentation = r.get(root, "segmentation");
  r.check_keys(segmentation, {"joints"});
  const Node seg_joints = r.get(segmentation, "joints");
  if (r.size(seg_joints) != dof) {
    r.fail(seg_joints, "expected " + std::to_string(dof) + " joints (robot.dof), found " +
                           std::to_string(r.size(seg_joints)));
  }
  p.segmentation.params = sp;
  for (std::size_t j = 0; j < dof; ++j) {
    const Node item = r.at(seg_joints, j);
    r.check_keys(item, {"classes", "iterations"});
    JointClassModel model;
    const Node classes = r.get(item, "classes");
    if (r.size(classes) != 3) {
      r.fail(classes, "expected 3 classes (positive, stationary, negative), found " +
                          std::to_string(r.size(classes)));
    }
    for (std::size_t c = 0; c < 3; ++c) {
      const Node cls = r.at(classes, c);
      r.check_keys(cls, {"mean", "variance", "weight", "synthetic"});
      Gaussian1d& g = model.classes[c];
      g.mean = r.number(r.get(cls, "mean"));
      g.variance = read_range(r, r.get(cls, "variance"), 0.0, true, kInf, true);
      g.weight = read_range(r, r.get(cls, "weight"), 0.0, false, 1.0, false);
      model.synthetic[c] = r.boolean(r.get(cls, "synthetic"));
    }
    model.iterations = read_int(r, r.get(item, "iterations"), 0);
    p.segmentation.joints.push_back(model);
  }

  // subgoals
  const Node subgoals = r.get(root, "subgoals");
  const std::size_t k_count = r.size(subgoals);
  if (k_count == 0) r.fail(subgoals, "a policy needs at least one subgoal");
  for (std::size_t k = 0; k < k_count; ++k) {
    const Node item = r.at(subgoals, k);
    r.check_keys(item, {"object", "mean", "covariance", "members"});
    Subgoal s;
    const Node object = r.get(item, "object");
    const std::string name = r.nonempty_string(object);
    bool found = false;
    for (std::size_t i = 0; i < p.object_names.size() && !found; ++i) {
      if (p.object_names[i] == name) {
        s.object = i;
        found = true;
      }
    }
    if (!found) r.fail(object, "'" + name + "' is not one of the policy's objects");
    s.mean = r.vector(r.get(item, "mean"), 4);
    s.covariance = read_covariance(r, r.get(item, "covariance"));
    s.members = r.count(r.get(item, "members"));
    p.subgoals.push_back(s);
  }

  // primitives
  const Node primitives = r.get(root, "primitives");
  const std::size_t p_count = r.size(primitives);
  if (p_count == 0) r.fail(primitives, "a policy needs at least one primitive");
  std::string previous_code;
  for (std::size_t i = 0; i < p_count; ++i) {
    const Node item = r.at(primitives, i);
    r.check_keys(item, {"code", "segments", "samples", "velocity_mean", "velocity_variance"});
    PrimitiveInfo info;
    const Node code = r.get(item, "code");
    const std::string text_code = r.string(code);
    try {
      info.code = primitive_from_string(text_code, dof);
    } catch (const std::invalid_argument& e) {
      r.fail(code, e.what());
    }
    if (i > 0 && text_code == previous_code) {
      r.fail(code, "duplicate primitive '" + text_code + "'");
    }
    if (i > 0 && text_code < previous_code) {
      r.fail(code, "primitives must be sorted by code ('" + text_code + "' after '" +
                       previous_code + "')");
    }
    previous_code = text_code;
    info.segments = r.count(r.get(item, "segments"));
    info.samples = r.count(r.get(item, "samples"));
    info.velocity_mean = r.vector(r.get(item, "velocity_mean"), dof);
    const Node variance = r.get(item, "velocity_variance");
    info.velocity_variance = r.vector(variance, dof);
    check_variances(r, variance, info.velocity_variance);
    p.primitives.push_back(std::move(info));
  }

  // transition statistics
  const double smoothing = p.params.smoothing;
  p.subgoal_counts = read_counts(r, r.get(root, "subgoal_counts"), k_count, k_count);
  const Node starts = r.get(root, "subgoal_start_counts");
  p.subgoal_start_counts = r.vector(starts, k_count);
  for (std::size_t k = 0; k < k_count; ++k) {
    if (p.subgoal_start_counts(static_cast<Eigen::Index>(k)) < 0.0) {
      r.fail(r.at(starts, k), "counts must not be negative");
    }
  }
  check_probabilities(r, r.get(root, "subgoal_transitions"), p.subgoal_counts, smoothing);

  const Node transitions = r.get(root, "transitions");
  if (r.size(transitions) != k_count) {
    r.fail(transitions, "expected one entry per subgoal (" + std::to_string(k_count) + "), found " +
                            std::to_string(r.size(transitions)));
  }
  for (std::size_t k = 0; k < k_count; ++k) {
    const Node item = r.at(transitions, k);
    r.check_keys(item, {"subgoal", "counts", "probabilities"});
    const Node index = r.get(item, "subgoal");
    if (r.count(index) != k) r.fail(index, "expected " + std::to_string(k) + " (entries in order)");
    Eigen::MatrixXd counts = read_counts(r, r.get(item, "counts"), p_count, p_count);
    check_probabilities(r, r.get(item, "probabilities"), counts, smoothing);
    p.transition_counts.push_back(std::move(counts));
  }
  p.global_counts = read_counts(r, r.get(root, "global_counts"), p_count, p_count);

  const Node edges = r.get(root, "edges");
  const std::size_t e_count = r.size(edges);
  std::tuple<std::size_t, std::string, std::size_t> previous_key;
  for (std::size_t i = 0; i < e_count; ++i) {
    const Node item = r.at(edges, i);
    // `arrival_offset`, `arrival_joints` (with `arrival_joints_sd`) and `openings` were added
    // within schema coteach-policy/2: without them, zero (the subgoal's mean), none and 0.
    r.check_keys(item, {"from", "primitive", "to", "count", "duration_mean", "duration_max"},
                 {"arrival_offset", "arrival_joints", "arrival_joints_sd", "openings"});
    SubgoalEdge e;
    for (auto [key, field] : {std::pair{"from", &e.from}, std::pair{"to", &e.to}}) {
      const Node n = r.get(item, key);
      *field = r.count(n);
      if (*field >= k_count) {
        r.fail(n, "must be a subgoal index below " + std::to_string(k_count));
      }
    }
    const Node code = r.get(item, "primitive");
    const std::string text_code = r.string(code);
    try {
      e.primitive = primitive_from_string(text_code, dof);
    } catch (const std::invalid_argument& ex) {
      r.fail(code, ex.what());
    }
    if (!p.primitive_index(e.primitive)) r.fail(code, "'" + text_code + "' is not a primitive");
    const Node count = r.get(item, "count");
    e.count = r.count(count);
    if (e.count == 0) r.fail(count, "must be at least 1");
    e.duration_mean = read_range(r, r.get(item, "duration_mean"), 0.0, false, kInf, true);
    const Node longest = r.get(item, "duration_max");
    e.duration_max = read_range(r, longest, 0.0, false, kInf, true);
    if (e.duration_max < e.duration_mean) r.fail(longest, "must be at least duration_mean");
    if (const auto offset = r.find(item, "arrival_offset")) {
      e.arrival_offset = r.vector(*offset, 4);
      if (!(e.arrival_offset.cwiseAbs().maxCoeff() <= 100.0)) {
        r.fail(*offset, "must be within 100 (m, rad) of the subgoal's mean");
      }
    }
    read_arrival_joints(r, item, dof, e);
    if (const auto openings = r.find(item, "openings")) {
      e.openings = r.count(*openings);
      if (e.openings > e.count) r.fail(*openings, "must be at most count");
    }
    std::tuple<std::size_t, std::string, std::size_t> key{e.from, text_code, e.to};
    if (i > 0 && !(previous_key < key)) {
      r.fail(item, "edges must be sorted by (from, primitive, to) without duplicates");
    }
    previous_key = std::move(key);
    p.edges.push_back(e);
  }
  return p;
}

InstructionPolicy load_policy(const std::filesystem::path& path, const RobotModel* expected_robot) {
  return parse_policy(read_text_file(path, InputKind::kPolicy), path.string(), expected_robot);
}

}  // namespace coteach::io
