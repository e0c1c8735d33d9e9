// Policy files: byte-identical round trips, exact doubles, integrity (content hash, truncation),
// robot identity, and validation of every derived quantity.
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "coteach/io/error.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace {

namespace fs = std::filesystem;
using coteach::InstructionPolicy;
using coteach::RobotModel;
using coteach::io::InputError;

const RobotModel& loader() {
  static const RobotModel robot =
      coteach::io::load_robot(fs::path(COTEACH_SOURCE_DIR) / "config/robots/wheel_loader.yaml");
  return robot;
}

// 2 joints, 2 subgoals, 3 primitives, built by hand so that these tests do not depend on
// training. Values include ones that a short decimal cannot represent exactly.
InstructionPolicy make_policy() {
  InstructionPolicy p;
  p.robot_name = loader().name;
  p.robot_hash = coteach::io::robot_hash(loader());
  p.dof = 2;
  p.object_names = {"pile", "truck"};
  // A trained policy records the fit its model was made with (training's kAuto is resolved).
  p.params.segmentation.class_fit = coteach::ClassFit::kKMeans;
  p.segmentation.params = p.params.segmentation;
  for (int j = 0; j < 2; ++j) {
    coteach::JointClassModel m;
    m.classes[0] = {0.3 + j / 7.0, 0.01, 0.25};
    m.classes[1] = {1e-300, 1.0 / 3.0, 0.5};
    m.classes[2] = {-0.3, 0.02, 0.25};
    m.synthetic = {false, false, j == 1};
    m.iterations = 7 + j;
    p.segmentation.joints.push_back(m);
  }
  coteach::Subgoal a;
  a.object = 0;
  a.mean = coteach::ObjectState(0.1, -0.02, 0.05, 0.3);
  a.covariance = Eigen::Matrix4d::Identity() * 0.01;
  a.covariance(0, 1) = a.covariance(1, 0) = 0.001;
  a.members = 12;
  coteach::Subgoal b = a;
  b.object = 1;
  b.mean = coteach::ObjectState(-0.05, 0.0, 0.2, -1.0 / 3.0);
  b.members = 9;
  p.subgoals = {a, b};
  for (const char* code : {"12", "21", "22"}) {
    coteach::PrimitiveInfo info;
    info.code = coteach::primitive_from_string(code, 2);
    info.segments = 10 + std::strlen(code);
    info.samples = 250;
    info.velocity_mean = Eigen::Vector2d(0.25, -0.1);
    info.velocity_variance = Eigen::Vector2d(0.004, 0.1 + 0.2);
    p.primitives.push_back(info);
  }
  p.subgoal_counts.resize(2, 2);
  p.subgoal_counts << 0, 5, 3, 0;
  p.subgoal_start_counts = Eigen::Vector2d(4, 1);
  Eigen::MatrixXd t0(3, 3), t1(3, 3);
  t0 << 0, 4, 1, 2, 0, 0, 3, 3, 0;
  t1 << 0, 0, 2, 1, 0, 6, 0, 1, 0;
  p.transition_counts = {t0, t1};
  p.global_counts = t0 + t1;
  p.summary = {5, 1234, 40, 49.36};
  const auto edge = [](std::size_t from, const char* code, std::size_t to, std::size_t count,
                       double mean, double longest) {
    coteach::SubgoalEdge e;
    e.from = from;
    e.primitive = coteach::primitive_from_string(code, 2);
    e.to = to;
    e.count = count;
    e.duration_mean = mean;
    e.duration_max = longest;
    return e;
  };
  p.edges = {edge(0, "12", 1, 3, 1.25, 2.0), edge(1, "21", 0, 2, 0.5, 0.75)};
  p.edges[0].arrival_offset << 0.01, -0.02, 0.005, 0.125;
  p.edges[0].arrival_joints = Eigen::Vector2d(0.75, -0.5);
  p.edges[0].arrival_joints_sd = Eigen::Vector2d(0.0625, 0.125);
  p.edges[0].openings = 2;
  p.params.guidance.approach_time = 0.25;
  p.params.guidance.stay_mahalanobis2 = 20.0;
  p.params.guidance.restart_time = 4.5;
  return p;
}

void expect_same(const InstructionPolicy& a, const InstructionPolicy& b) {
  EXPECT_EQ(a.robot_name, b.robot_name);
  EXPECT_EQ(a.robot_hash, b.robot_hash);
  EXPECT_EQ(a.dof, b.dof);
  EXPECT_EQ(a.object_names, b.object_names);
  EXPECT_EQ(a.params.segmentation.eta, b.params.segmentation.eta);
  EXPECT_EQ(a.params.segmentation.min_duration, b.params.segmentation.min_duration);
  EXPECT_EQ(a.params.segmentation.min_motion_fraction, b.params.segmentation.min_motion_fraction);
  EXPECT_EQ(a.params.segmentation.max_iterations, b.params.segmentation.max_iterations);
  EXPECT_EQ(a.params.segmentation.class_fit, b.params.segmentation.class_fit);
  EXPECT_EQ(a.params.dpmirl.lambda, b.params.dpmirl.lambda);
  EXPECT_EQ(a.params.dpmirl.pitch_weight, b.params.dpmirl.pitch_weight);
  EXPECT_EQ(a.params.dpmirl.covariance_floor, b.params.dpmirl.covariance_floor);
  EXPECT_EQ(a.params.dpmirl.max_iterations, b.params.dpmirl.max_iterations);
  EXPECT_EQ(a.params.smoothing, b.params.smoothing);
  EXPECT_EQ(a.params.error_probability, b.params.error_probability);
  EXPECT_EQ(a.params.gate_mahalanobis2, b.params.gate_mahalanobis2);
  EXPECT_EQ(a.params.guidance.arrive_mahalanobis2, b.params.guidance.arrive_mahalanobis2);
  EXPECT_EQ(a.params.guidance.stay_mahalanobis2, b.params.guidance.stay_mahalanobis2);
  EXPECT_EQ(a.params.guidance.approach_time, b.params.guidance.approach_time);
  EXPECT_EQ(a.params.guidance.min_speed_fraction, b.params.guidance.min_speed_fraction);
  EXPECT_EQ(a.params.guidance.min_hold, b.params.guidance.min_hold);
  EXPECT_EQ(a.params.guidance.reversal_window, b.params.guidance.reversal_window);
  EXPECT_EQ(a.params.guidance.adopt_time, b.params.guidance.adopt_time);
  EXPECT_EQ(a.params.guidance.reaction_prior, b.params.guidance.reaction_prior);
  EXPECT_EQ(a.params.guidance.restart_time, b.params.guidance.restart_time);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t e = 0; e < a.edges.size(); ++e) {
    EXPECT_EQ(a.edges[e].from, b.edges[e].from);
    EXPECT_EQ(a.edges[e].primitive, b.edges[e].primitive);
    EXPECT_EQ(a.edges[e].to, b.edges[e].to);
    EXPECT_EQ(a.edges[e].count, b.edges[e].count);
    EXPECT_EQ(a.edges[e].duration_mean, b.edges[e].duration_mean);
    EXPECT_EQ(a.edges[e].duration_max, b.edges[e].duration_max);
    EXPECT_EQ(a.edges[e].arrival_offset, b.edges[e].arrival_offset);
    EXPECT_EQ(a.edges[e].arrival_joints, b.edges[e].arrival_joints);
    EXPECT_EQ(a.edges[e].arrival_joints_sd, b.edges[e].arrival_joints_sd);
    EXPECT_EQ(a.edges[e].openings, b.edges[e].openings);
  }
  EXPECT_EQ(b.edges[0].openings, 2u);
  EXPECT_EQ(b.edges[0].arrival_joints.size(), 2);
  EXPECT_EQ(b.edges[1].arrival_joints.size(), 0) << "none stays none";
  EXPECT_EQ(a.segmentation.params.eta, b.segmentation.params.eta);
  ASSERT_EQ(a.segmentation.joints.size(), b.segmentation.joints.size());
  for (std::size_t j = 0; j < a.segmentation.joints.size(); ++j) {
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_EQ(a.segmentation.joints[j].classes[c].mean, b.segmentation.joints[j].classes[c].mean);
      EXPECT_EQ(a.segmentation.joints[j].classes[c].variance,
                b.segmentation.joints[j].classes[c].variance);
      EXPECT_EQ(a.segmentation.joints[j].classes[c].weight,
                b.segmentation.joints[j].classes[c].weight);
    }
    EXPECT_EQ(a.segmentation.joints[j].synthetic, b.segmentation.joints[j].synthetic);
    EXPECT_EQ(a.segmentation.joints[j].iterations, b.segmentation.joints[j].iterations);
  }
  ASSERT_EQ(a.subgoals.size(), b.subgoals.size());
  for (std::size_t k = 0; k < a.subgoals.size(); ++k) {
    EXPECT_EQ(a.subgoals[k].object, b.subgoals[k].object);
    EXPECT_EQ(a.subgoals[k].mean, b.subgoals[k].mean);
    EXPECT_EQ(a.subgoals[k].covariance, b.subgoals[k].covariance);
    EXPECT_EQ(a.subgoals[k].members, b.subgoals[k].members);
  }
  ASSERT_EQ(a.primitives.size(), b.primitives.size());
  for (std::size_t i = 0; i < a.primitives.size(); ++i) {
    EXPECT_EQ(a.primitives[i].code, b.primitives[i].code);
    EXPECT_EQ(a.primitives[i].segments, b.primitives[i].segments);
    EXPECT_EQ(a.primitives[i].samples, b.primitives[i].samples);
    EXPECT_EQ(a.primitives[i].velocity_mean, b.primitives[i].velocity_mean);
    EXPECT_EQ(a.primitives[i].velocity_variance, b.primitives[i].velocity_variance);
  }
  EXPECT_EQ(a.subgoal_counts, b.subgoal_counts);
  EXPECT_EQ(a.subgoal_start_counts, b.subgoal_start_counts);
  ASSERT_EQ(a.transition_counts.size(), b.transition_counts.size());
  for (std::size_t k = 0; k < a.transition_counts.size(); ++k) {
    EXPECT_EQ(a.transition_counts[k], b.transition_counts[k]);
  }
  EXPECT_EQ(a.global_counts, b.global_counts);
  EXPECT_EQ(a.summary.demos, b.summary.demos);
  EXPECT_EQ(a.summary.samples, b.summary.samples);
  EXPECT_EQ(a.summary.segments, b.summary.segments);
  EXPECT_EQ(a.summary.duration, b.summary.duration);
}

int line_of(const std::string& text, const std::string& needle) {
  const std::size_t pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// Recomputes the content hash, so that validation, not the integrity check, has to catch the edit.
std::string rehash(const std::string& text) {
  const std::size_t pos = text.rfind("content_hash:");
  const std::string body = text.substr(0, pos);
  return body + "content_hash: " + coteach::io::policy_content_hash(body) + "\n";
}

InputError expect_error(const std::string& text, int line, const std::string& field,
                        const std::string& message_part, const RobotModel* robot = nullptr) {
  try {
    coteach::io::parse_policy(text, "policy.yaml", robot);
    ADD_FAILURE() << "expected InputError for field '" << field << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), "policy.yaml");
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(e.field(), field) << what;
    const std::string prefix = "policy.yaml" + (line > 0 ? ":" + std::to_string(line) : "") + ": " +
                               (field.empty() ? "" : "field '" + field + "': ");
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    EXPECT_NE(what.find(message_part), std::string::npos) << what;
    return e;
  }
  return InputError("", 0, "", "");
}

using coteach::test::TempDir;

TEST(PolicyYaml, RoundTripIsByteIdenticalAndBitExact) {
  const InstructionPolicy p = make_policy();
  const std::string text = coteach::io::policy_to_yaml(p);
  EXPECT_EQ(text.rfind("schema: coteach-policy/2\n", 0), 0u);
  const InstructionPolicy q = coteach::io::parse_policy(text, "policy.yaml", &loader());
  expect_same(p, q);
  EXPECT_EQ(coteach::io::policy_to_yaml(q), text);
  EXPECT_EQ(coteach::io::policy_to_yaml(p), text);  // deterministic
}

TEST(PolicyYaml, TextHasTheDocumentedLayout) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  for (const char* part :
       {"robot:\n  name: wheel-loader-1-14\n  hash: ", "  dof: 2\nobjects: [pile, truck]\n",
        "params:\n  segmentation:\n    eta: 0.5\n",
        "    covariance_floor: [1.0e-04, 1.0e-04, "
        "1.0e-04, 0.003]\n",
        "training:\n  demos: 5\n  samples: 1234\n  segments: 40\n  "
        "duration: 49.36\n",
        "        - {mean: 1.0e-300, variance: 0.3333333333333333, weight: "
        "0.5, synthetic: false}\n",
        "  - code: \"12\"\n",
        "subgoal_counts:\n  - [0.0, 5.0]\n  - "
        "[3.0, 0.0]\nsubgoal_start_counts: [4.0, 1.0]\nsubgoal_transitions:\n  - [0.0, 1.0]\n",
        "transitions:\n  - subgoal: 0\n    counts:\n      - [0.0, 4.0, 1.0]\n"}) {
    EXPECT_NE(text.find(part), std::string::npos) << part;
  }
  // The content hash is the last line and covers everything before it.
  const std::size_t pos = text.rfind("content_hash: ");
  ASSERT_NE(pos, std::string::npos);
  EXPECT_EQ(text.substr(pos),
            "content_hash: " + coteach::io::policy_content_hash(text.substr(0, pos)) + "\n");
}

// The one owner of "find the content_hash line": policy_text_hash, and parse_policy's result.
TEST(PolicyYaml, TheTextHashIsTheRecordedHash) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  const std::size_t pos = text.rfind("content_hash: ");
  const std::string recorded = text.substr(pos + 14, 64);
  EXPECT_EQ(coteach::io::policy_text_hash(text), recorded);
  std::string parsed;
  (void)coteach::io::parse_policy(text, "policy.yaml", &loader(), &parsed);
  EXPECT_EQ(parsed, recorded);
  // A text without the line: the hash of all of it (what a damaged offer is compared by).
  EXPECT_EQ(coteach::io::policy_text_hash(text.substr(0, pos)),
            coteach::io::policy_content_hash(text.substr(0, pos)));
  // A key that merely contains the words is not the hash line.
  const std::string tricky = "x_content_hash: 1\n" + text;
  EXPECT_EQ(coteach::io::policy_text_hash(tricky),
            coteach::io::policy_content_hash(tricky.substr(0, tricky.rfind("\ncontent_hash:") + 1)));
}

TEST(PolicyYaml, SaveAndLoadFile) {
  TempDir dir;
  const fs::path file = dir.path() / "policy.yaml";
  const InstructionPolicy p = make_policy();
  coteach::io::save_policy(file, p);
  expect_same(p, coteach::io::load_policy(file, &loader()));
  expect_same(p, coteach::io::load_policy(file));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(PolicyYaml, SaveRefusesAnInvalidPolicy) {
  TempDir dir;
  InstructionPolicy p = make_policy();
  p.primitives[1].velocity_variance(0) = 0.0;
  EXPECT_THROW(coteach::io::save_policy(dir.path() / "bad.yaml", p), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(PolicyYaml, TamperedNumberFailsTheContentHash) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  const std::string tampered = replace_once(text, "samples: 1234", "samples: 1235");
  const int last_line = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  expect_error(tampered, last_line, "content_hash", "content hash mismatch");
  // Also a change that keeps the file valid in every other respect.
  expect_error(replace_once(text, "members: 12", "members: 13"), last_line, "content_hash",
               "modified");
}

TEST(PolicyYaml, TruncatedFileFails) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  // Cut at a line boundary halfway: valid YAML, but no content hash.
  const std::size_t half = text.find('\n', text.size() / 2) + 1;
  expect_error(text.substr(0, half), 0, "content_hash", "truncated");
  // Every cut must fail with an InputError naming the file (YAML syntax, missing key or hash).
  for (std::size_t cut = 1; cut < text.size(); cut += 37) {
    try {
      coteach::io::parse_policy(text.substr(0, cut), "policy.yaml", nullptr);
      ADD_FAILURE() << "truncated at " << cut << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("policy.yaml", 0), 0u) << e.what();
    }
  }
  // Losing just the final newline is harmless; losing a hash digit is not.
  EXPECT_NO_THROW(coteach::io::parse_policy(text.substr(0, text.size() - 1), "p", nullptr));
  EXPECT_THROW(coteach::io::parse_policy(text.substr(0, text.size() - 2), "p", nullptr),
               InputError);
}

TEST(PolicyYaml, WrongRobotIsRejected) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  const RobotModel excavator =
      coteach::io::load_robot(fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml");
  expect_error(text, line_of(text, "  dof: 2"), "robot.dof",
               "policy was trained for robot 'wheel-loader-1-14' with 2 joints, but robot "
               "'excavator-1-14' has 4",
               &excavator);
  // Same joint count, different robot: only the hash tells them apart.
  RobotModel other = loader();
  other.name = "loader-b";
  other.joints[0].max_velocity = 0.45;
  expect_error(text, line_of(text, "  hash: "), "robot.hash",
               "policy was trained for robot 'wheel-loader-1-14' (hash " +
                   coteach::io::robot_hash(loader()) + "), not 'loader-b'",
               &other);
}

TEST(PolicyYaml, ProbabilitiesMustSumToOneAndMatchTheCounts) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  // subgoal_transitions row 0 is [0.0, 1.0] (two subgoals: all mass on the other one).
  const std::string head = "subgoal_transitions:\n  - [0.0, 1.0]";
  std::string bad = rehash(replace_once(text, head, "subgoal_transitions:\n  - [0.0, 0.9]"));
  expect_error(bad, line_of(bad, "subgoal_transitions:") + 1, "subgoal_transitions[0]",
               "sums to 0.9, not 1");
  // Rows that sum to 1 but disagree with the smoothed counts. transitions[0].counts row 1 is
  // [2, 0, 0]: smoothed (2.1, 0.1) / 2.2.
  const InstructionPolicy p = make_policy();
  const Eigen::MatrixXd pi = p.primitive_transitions(0);
  // The second row under the first "probabilities:".
  const std::size_t first = text.find('\n', text.find("    probabilities:\n") + 19) + 1;
  const std::string second_row = text.substr(first, text.find('\n', first) - first);
  ASSERT_EQ(second_row.rfind("      - [", 0), 0u) << second_row;
  const std::string edited = rehash(replace_once(text, second_row, "      - [0.5, 0.0, 0.5]"));
  expect_error(edited, line_of(edited, "      - [0.5, 0.0, 0.5]"),
               "transitions[0].probabilities[1][0]", "does not match the smoothed counts");
  EXPECT_NEAR(pi(1, 0), 2.1 / 2.2, 1e-15);
}

// A coteach-policy/2 file written before `guidance.stay_mahalanobis2`, `guidance.restart_time`
// and the edges' `arrival_offset` and `arrival_joints` existed still loads: the stay radius and
// the restart time take their defaults (13.28, 3 s), every arrival offset is zero (the
// subgoal's mean) and no edge has joint arrivals.
TEST(PolicyYaml, FilesWithoutTheLaterOptionalKeysStillLoad) {
  std::string text = coteach::io::policy_to_yaml(make_policy());
  const std::size_t stay = text.find("    stay_mahalanobis2: ");
  ASSERT_NE(stay, std::string::npos);
  text.erase(stay, text.find('\n', stay) + 1 - stay);
  const std::size_t restart = text.find("    restart_time: ");
  ASSERT_NE(restart, std::string::npos);
  text.erase(restart, text.find('\n', restart) + 1 - restart);
  int erased = 0;  // arrival_offset and everything after it (joint arrivals, openings)
  for (std::size_t at; (at = text.find(", arrival_offset: [")) != std::string::npos; ++erased) {
    text.erase(at, text.find('}', at) - at);
  }
  EXPECT_EQ(erased, 2);
  const InstructionPolicy p = coteach::io::parse_policy(rehash(text), "old.yaml", nullptr);
  EXPECT_EQ(p.params.guidance.stay_mahalanobis2, 13.28);
  EXPECT_EQ(p.params.guidance.restart_time, 3.0);
  for (const coteach::SubgoalEdge& e : p.edges) {
    EXPECT_TRUE(e.arrival_offset.isZero()) << e.from;
    EXPECT_EQ(e.arrival_joints.size(), 0) << e.from;
    EXPECT_EQ(e.openings, 0u) << e.from;
  }
}

// `class_fit` was added within coteach-policy/2: a file without it was fitted by k-means and
// loads so (whatever the training default is now); `em` round-trips; other values are refused.
TEST(PolicyYaml, ClassFitIsOptionalAndKMeansWhenAbsent) {
  InstructionPolicy em = make_policy();
  em.params.segmentation.class_fit = coteach::ClassFit::kEm;
  em.segmentation.params.class_fit = coteach::ClassFit::kEm;
  const std::string text = coteach::io::policy_to_yaml(em);
  ASSERT_NE(text.find("    max_iterations: 200\n    class_fit: em\n"), std::string::npos);
  const InstructionPolicy back = coteach::io::parse_policy(text, "em.yaml", nullptr);
  EXPECT_EQ(back.params.segmentation.class_fit, coteach::ClassFit::kEm);
  EXPECT_EQ(back.segmentation.params.class_fit, coteach::ClassFit::kEm);
  EXPECT_EQ(coteach::io::policy_to_yaml(back), text);
  const std::string old = rehash(replace_once(text, "    class_fit: em\n", ""));
  const InstructionPolicy o = coteach::io::parse_policy(old, "old.yaml", nullptr);
  EXPECT_EQ(o.params.segmentation.class_fit, coteach::ClassFit::kKMeans);
  EXPECT_EQ(o.segmentation.params.class_fit, coteach::ClassFit::kKMeans);
  const std::string bad = rehash(replace_once(text, "class_fit: em", "class_fit: gmm"));
  expect_error(bad, line_of(text, "    class_fit: em"), "params.segmentation.class_fit",
               "must be 'kmeans' or 'em'");
  // `auto` is a training request: a policy names the fit its model was made with.
  const std::string unresolved = rehash(replace_once(text, "class_fit: em", "class_fit: auto"));
  expect_error(unresolved, line_of(text, "    class_fit: em"), "params.segmentation.class_fit",
               "'auto' is resolved when the policy is trained");
}

// In a training config the key is optional like every other: absent, the default applies.
TEST(PolicyYaml, TrainingConfigReadsClassFit) {
  using coteach::io::parse_policy_params;
  EXPECT_EQ(parse_policy_params("segmentation:\n  class_fit: em\n", "c.yaml").segmentation.class_fit,
            coteach::ClassFit::kEm);
  EXPECT_EQ(
      parse_policy_params("segmentation:\n  class_fit: kmeans\n", "c.yaml").segmentation.class_fit,
      coteach::ClassFit::kKMeans);
  EXPECT_EQ(parse_policy_params("segmentation:\n  class_fit: auto\n", "c.yaml")
                .segmentation.class_fit,
            coteach::ClassFit::kAuto);
  EXPECT_EQ(parse_policy_params("segmentation:\n  eta: 0.4\n", "c.yaml").segmentation.class_fit,
            coteach::ClassFit::kAuto);  // the training default
  EXPECT_THROW(parse_policy_params("segmentation:\n  class_fit: 3\n", "c.yaml"),
               coteach::io::InputError);
  // The complete file a calibration writes names it.
  coteach::PolicyParams p;
  p.segmentation.class_fit = coteach::ClassFit::kEm;
  const std::string text = coteach::io::policy_params_to_yaml(p);
  EXPECT_NE(text.find("  class_fit: em\n"), std::string::npos);
  EXPECT_EQ(parse_policy_params(text, "c.yaml").segmentation.class_fit, coteach::ClassFit::kEm);
}

TEST(PolicyYaml, ValidationNamesLineAndField) {
  const std::string text = coteach::io::policy_to_yaml(make_policy());
  struct Case {
    std::string from, to, field, message;
  };
  const Case cases[] = {
      {"schema: coteach-policy/2", "schema: coteach-policy/1", "schema", "retrain"},
      {"  - {from: 0, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "  - {from: 2, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "edges[0].from", "below 2"},
      {"  - {from: 0, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "  - {from: 0, primitive: \"11\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "edges[0].primitive", "not a primitive"},
      {"  - {from: 0, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "  - {from: 0, primitive: \"12\", to: 1, count: 0, duration_mean: 1.25, duration_max: 2.0,", "edges[0].count", "at least 1"},
      {"  - {from: 0, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "  - {from: 0, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 0.5,", "edges[0].duration_max",
       "at least duration_mean"},
      {"  - {from: 0, primitive: \"12\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "  - {from: 1, primitive: \"21\", to: 1, count: 3, duration_mean: 1.25, duration_max: 2.0,", "edges[1]", "sorted"},
      {"arrival_offset: [0.01, -0.02, 0.005, 0.125]", "arrival_offset: [0.01, -0.02, 1.0e9, 0.125]", "edges[0].arrival_offset", "within 100"},
      {", arrival_joints_sd: [0.0625, 0.125]", "", "edges[0].arrival_joints", "come together"},
      {"arrival_joints_sd: [0.0625, 0.125]", "arrival_joints_sd: [0.0625, -0.125]", "edges[0].arrival_joints_sd", "from 0 to 100"},
      {"arrival_joints: [0.75, -0.5]", "arrival_joints: [0.75]", "edges[0].arrival_joints", "expected 2 numbers"},
      {"openings: 2", "openings: 4", "edges[0].openings", "at most count"},
      {"openings: 2", "openings: -2", "edges[0].openings", "must not be negative"},
      {"training:\n", "extra: 1\ntraining:\n", "extra", "unknown key"},
      {"  smoothing: 0.1", "  smoothing: .nan", "params.smoothing", "finite"},
      {"  smoothing: 0.1", "  smoothing: -0.1", "params.smoothing", "must be in"},
      {"    eta: 0.5", "    eta: 1.5", "params.segmentation.eta", "must be in (0.0, 1.0)"},
      {"  demos: 5", "  demos: -5", "training.demos", "must not be negative"},
      {"  demos: 5", "  demos: five", "training.demos", "expected an integer"},
      {"  dof: 2", "  dof: 3", "segmentation.joints", "expected 3 joints"},
      {"objects: [pile, truck]", "objects: [pile, pile]", "objects[1]", "duplicate object"},
      {"  - object: truck", "  - object: crane", "subgoals[1].object", "not one of"},
      {"      - [0.01, 0.001, 0.0, 0.0]", "      - [0.01, 0.002, 0.0, 0.0]",
       "subgoals[0].covariance[0][1]", "not symmetric"},
      {"      - [0.01, 0.001, 0.0, 0.0]", "      - [0.0, 0.001, 0.0, 0.0]",
       "subgoals[0].covariance[0][0]", "diagonal"},
      {"  - code: \"12\"", "  - code: \"14\"", "primitives[0].code", "digit '4'"},
      {"  - code: \"21\"", "  - code: \"12\"", "primitives[1].code", "duplicate primitive"},
      {"  - code: \"22\"", "  - code: \"11\"", "primitives[2].code", "sorted"},
      {"  - code: \"12\"", "  - code: \"122\"", "primitives[0].code", "3 digits"},
      {"    velocity_variance: [0.004, 0.30000000000000004]", "    velocity_variance: [0.004, 0.0]",
       "primitives[0].velocity_variance[1]", "> 0"},
      {"    velocity_mean: [0.25, -0.1]", "    velocity_mean: [0.25]",
       "primitives[0].velocity_mean", "expected 2 numbers"},
      {"subgoal_counts:\n  - [0.0, 5.0]", "subgoal_counts:\n  - [0.0, -5.0]",
       "subgoal_counts[0][1]", "negative"},
      {"subgoal_start_counts: [4.0, 1.0]", "subgoal_start_counts: [4.0]", "subgoal_start_counts",
       "expected 2 numbers"},
      {"global_counts:\n  - [0.0, 4.0, 3.0]", "global_counts:\n  - [0.0, 4.0]", "global_counts[0]",
       "expected 3 columns"},
      {"  - subgoal: 1", "  - subgoal: 0", "transitions[1].subgoal", "expected 1"},
      {"        - {mean: -0.3, variance: 0.02, weight: 0.25, synthetic: false}",
       "        - {mean: -0.3, variance: 0.02, weight: 0.25, synthetic: maybe}",
       "segmentation.joints[0].classes[2].synthetic", "true or false"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.to);
    const std::string bad = rehash(replace_once(text, c.from, c.to));
    // The edit starts on the line where `from` was.
    int line = line_of(text, c.from);
    if (c.field == "segmentation.joints") line = line_of(bad, "    - classes:");
    if (c.field.find("counts[0]") != std::string::npos || c.field == "edges[1]") line += 1;
    expect_error(bad, line, c.field, c.message);
  }
  // A missing key is reported at its parent mapping.
  const std::string missing = rehash(replace_once(text, "  gate_mahalanobis2: 100.0\n", ""));
  expect_error(missing, line_of(missing, "  segmentation:\n    eta"), "params.gate_mahalanobis2",
               "missing required key");
}

TEST(PolicyYaml, NotAPolicyAndSyntaxErrors) {
  const std::string robot_text = coteach::io::robot_to_yaml(loader());
  expect_error(robot_text, 1, "schema", "not a coteach policy");
  expect_error("schema: coteach-policy/2\nrobot: {name: x\n", 3, "", "YAML syntax error");
  expect_error("", 0, "", "empty");
  try {
    coteach::io::load_policy("/nonexistent/policy.yaml");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/policy.yaml");
  }
}

}  // namespace
