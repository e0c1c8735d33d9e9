#include "commands.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coteach/core/evaluation.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/core/inference.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/labels_csv.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/params_yaml.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/world.hpp"

namespace coteach::cli {
namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

std::string num(double v, int digits = 9) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}


/// The dataset's objects in the policy's order (matched by name), or an error naming the manifest.
std::vector<TaskObject> objects_for_policy(const io::Dataset& ds, std::size_t demo,
                                           const InstructionPolicy& policy) {
  std::string missing;
  std::optional<std::vector<TaskObject>> out =
      objects_in_policy_order(policy, ds.demos[demo].objects, &missing);
  if (!out) {
    throw io::InputError(ds.manifest.path.string(), ds.manifest.demos[demo].line,
                         "demos[" + std::to_string(demo) + "].objects",
                         "the policy needs object '" + missing + "', which this demo does not name");
  }
  if (ds.demos[demo].objects.size() != policy.object_names.size()) {
    throw io::InputError(ds.manifest.path.string(), ds.manifest.demos[demo].line,
                         "demos[" + std::to_string(demo) + "].objects",
                         "names " + std::to_string(ds.demos[demo].objects.size()) +
                             " objects, the policy knows " +
                             std::to_string(policy.object_names.size()));
  }
  return std::move(*out);
}

ordered_json vec_json(const Eigen::VectorXd& v) {
  ordered_json a = ordered_json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

/// Writes a simulated dataset with its robot description beside it and reports what was written.
void write_simulated(const fs::path& out, const sim::SimulatedDataset& ds,
                     const std::string& robot_text) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    throw io::InputError("command line", 0, "--out",
                         "'" + io::excerpt(out.string(), 256) + "' exists and is not a directory");
  }
  // None of the files about to be written may be an input of this run (e.g. --robot DIR/robot.yaml
  // is fine to re-read, but not to be replaced by another robot's text).
  for (const char* name : {"robot.yaml", "manifest.yaml", "ground_truth.yaml"}) {
    if (std::string(name) == "robot.yaml" && fs::exists(out / name, ec) &&
        io::read_text_file(out / name, io::InputKind::kRobot) == robot_text) {
      continue;  // rewritten with the same bytes: nothing is lost
    }
    io::refuse_overwriting_input(out / name, "--out");
  }
  for (const auto& d : ds.demos) {
    io::refuse_overwriting_input(out / (d.demo.name + ".csv"), "--out");
    io::refuse_overwriting_input(out / (d.demo.name + ".labels.csv"), "--out");
  }
  fs::create_directories(out);
  io::write_file_atomic(out / "robot.yaml", robot_text);
  sim::write_dataset(out, ds, "robot.yaml");
  std::size_t samples = 0;
  double duration = 0;
  for (const auto& d : ds.demos) {
    samples += d.demo.size();
    duration += d.demo.time.back() - d.demo.time.front();
  }
  std::cout << "simulated " << ds.demos.size() << " demonstrations, " << samples << " samples ("
            << num(duration, 4) << " s) -> " << (out / "manifest.yaml").string() << "\n";
}

/// `simulate --world NAME` for a world other than the reference excavator: its own robot and
/// expert. The shipped description config/robots/<world>.yaml is copied when it describes the
/// world's robot (it keeps its comments); otherwise the robot is written from the model.
int simulate_world(const SimulateArgs& args, const sim::SimOptions& opts) {
  if (!args.robot.empty()) {
    throw io::InputError("command line", 0, "--robot",
                         "applies to the excavator world only; world '" + args.world +
                             "' has its own robot");
  }
  const sim::World* world = nullptr;
  try {
    world = &sim::world(args.world);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("command line", 0, "--world", e.what());
  }
  spdlog::info("simulating {} demonstrations of {} cycles (seed {}) in world '{}'", args.demos,
               args.cycles, args.seed, world->name);
  const sim::SimulatedDataset ds = world->simulate(opts);
  std::string robot_text = io::robot_to_yaml(world->robot);
  const fs::path shipped = config_dir() / "robots" / (world->name + ".yaml");
  if (fs::exists(shipped) && io::robot_to_yaml(io::load_robot(shipped)) == robot_text) {
    robot_text = io::read_text_file(shipped, io::InputKind::kRobot);
  }
  write_simulated(args.out, ds, robot_text);
  return 0;
}

ordered_json mat_json(const Eigen::MatrixXd& m) {
  ordered_json a = ordered_json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) a.push_back(vec_json(m.row(r).transpose()));
  return a;
}

}  // namespace

fs::path config_dir() {
  if (const char* env = std::getenv("COTEACH_CONFIG_DIR"); env && *env) return env;
  return COTEACH_DEFAULT_CONFIG_DIR;
}

void write_output(const fs::path& path, std::string_view content, const std::string& option) {
  io::refuse_overwriting_input(path, option);
  io::write_file_atomic(path, content);
}

PolicyParams resolve_params(const ParamOverrides& o) {
  PolicyParams p = o.config ? io::load_policy_params(*o.config) : PolicyParams{};
  if (o.eta) p.segmentation.eta = *o.eta;
  if (o.min_duration) p.segmentation.min_duration = *o.min_duration;
  if (o.lambda) p.dpmirl.lambda = *o.lambda;
  if (o.pitch_weight) p.dpmirl.pitch_weight = *o.pitch_weight;
  if (o.smoothing) p.smoothing = *o.smoothing;
  if (o.class_fit) {
    p.segmentation.class_fit = *o.class_fit == "em"       ? ClassFit::kEm
                               : *o.class_fit == "kmeans" ? ClassFit::kKMeans
                                                          : ClassFit::kAuto;
  }
  if (o.subgoals) {
    p.subgoal_method = *o.subgoals == "bnirl" ? SubgoalMethod::kBnirl : SubgoalMethod::kDpmirl;
  }
  try {
    io::validate_policy_params(p, "command line");
  } catch (const io::InputError& e) {
    // Name the flag that set the value (the file's values were checked when it was read).
    static const std::pair<const char*, const char*> kFlags[] = {
        {"segmentation.eta", "--eta"},           {"segmentation.min_duration", "--min-duration"},
        {"dpmirl.lambda", "--lambda"},           {"dpmirl.pitch_weight", "--pitch-weight"},
        {"smoothing", "--smoothing"}};
    for (const auto& [field, flag] : kFlags) {
      if (e.field() == field) throw io::InputError("command line", 0, flag, e.message());
    }
    throw;
  }
  return p;
}

int simulate(const SimulateArgs& args) {
  sim::SimOptions opts;
  opts.demos = args.demos;
  opts.seed = args.seed;
  opts.cycles = args.cycles;
  opts.position_noise = args.position_noise;
  opts.velocity_noise = args.velocity_noise;
  if (args.world != "excavator") return simulate_world(args, opts);
  const fs::path robot_path =
      args.robot.empty() ? config_dir() / "robots" / "excavator.yaml" : args.robot;
  const RobotModel robot = io::load_robot(robot_path);
  spdlog::info("simulating {} demonstrations of {} cycles (seed {}) with robot '{}'", args.demos,
               args.cycles, args.seed, robot.name);
  const sim::SimulatedDataset ds = sim::excavator_geometry(robot).has_value()
                                       ? sim::simulate_truck_loading(robot, opts)
                                       : sim::simulate_generic(robot, opts);
  // The dataset carries its own copy of the robot description: it stays valid when moved.
  write_simulated(args.out, ds, io::read_text_file(robot_path, io::InputKind::kRobot));
  return 0;
}

int segment(const fs::path& manifest, const fs::path& out, const ParamOverrides& o) {
  const PolicyParams params = resolve_params(o);
  const io::Dataset ds = io::load_dataset(manifest);
  io::refuse_overwriting_input(out, "--out");
  const SegmentationModel model = fit_segmentation(ds.robot, ds.demos, params.segmentation);
  std::string csv = "demo,start,end,primitive,ee.x,ee.y,ee.z,ee.pitch\n";
  std::map<std::string, std::size_t> vocab;
  std::size_t count = 0;
  for (std::size_t d = 0; d < ds.demos.size(); ++d) {
    for (const Segment& s : segment_demo(model, ds.demos[d], d)) {
      const std::string prim = primitive_to_string(s.primitive, ds.robot.dof());
      ++vocab[prim];
      ++count;
      csv += ds.demos[d].name + "," + num(s.start_time) + "," + num(s.end_time) + "," + prim;
      for (int k = 0; k < kPoseDim; ++k) csv += "," + num(s.start_pose[k]);
      csv += "\n";
    }
  }
  write_output(out, csv, "--out");
  std::cout << count << " segments, " << vocab.size() << " distinct primitives -> " << out.string()
            << "\n";
  return 0;
}

int train(const fs::path& manifest, const fs::path& out, const ParamOverrides& o) {
  const PolicyParams params = resolve_params(o);
  const io::Dataset ds = io::load_dataset(manifest);
  io::refuse_overwriting_input(out, "--out");
  spdlog::info("training on {} demonstrations", ds.demos.size());
  if (params.subgoal_method == SubgoalMethod::kBnirl) {
    const BnirlParams& b = params.bnirl;
    spdlog::info("subgoals: BNIRL (alpha {} /m, eta_crp {}, {} sweeps, burn-in {}, seed {})",
                 b.alpha, b.crp_concentration, b.iterations, b.burn_in, b.seed);
  }
  InstructionPolicy policy = train_policy(ds.robot, ds.demos, params);
  policy.robot_hash = io::robot_hash(ds.robot);
  spdlog::info("segmentation class fit: {}",
               describe_class_fit(policy.segmentation, params.segmentation.class_fit));
  for (std::size_t j = 0; j < policy.segmentation.dof(); ++j) {
    const JointClassModel& jm = policy.segmentation.joints[j];
    if (!jm.em_converged) {
      spdlog::warn("segmentation: EM on joint '{}' stopped unconverged after {} iterations (at "
                   "segmentation.max_iterations, or before a component held under one sample); "
                   "its last iterate is used",
                   ds.robot.joints[j].name, jm.em_iterations);
    }
  }
  io::refuse_overwriting_input(out, "--out");
  io::save_policy(out, policy);
  std::map<std::string, std::size_t> per_object;
  for (const auto& g : policy.subgoals) ++per_object[policy.object_names[g.object]];
  std::cout << "trained on " << policy.summary.demos << " demos, " << policy.summary.samples
            << " samples, " << policy.summary.segments << " segments\n"
            << "primitives found: " << policy.primitive_count() << "\n"
            << "subgoals: " << policy.subgoal_count() << " (";
  bool first = true;
  for (const auto& name : policy.object_names) {
    std::cout << (first ? "" : ", ") << name << " " << per_object[name];
    first = false;
  }
  std::cout << ")\npolicy written to " << out.string() << "\n";
  return 0;
}

int instruct(const fs::path& policy_path, const fs::path& manifest, const std::string& pattern,
             const std::optional<fs::path>& out) {
  const io::Dataset ds = io::load_dataset(manifest);
  const InstructionPolicy policy = io::load_policy(policy_path, &ds.robot);
  if (out) io::refuse_overwriting_input(*out, "--out");
  if (!ds.robot.find_pattern(pattern)) {
    throw io::InputError("command line", 0, "--pattern",
                         "robot '" + ds.robot.name + "' has no control pattern '" +
                             io::excerpt(pattern) + "'");
  }
  Instructor instructor(policy, ds.robot, pattern);
  const std::size_t dof = ds.robot.dof();
  std::string lines;
  std::size_t samples = 0, changes = 0, errors = 0;
  for (std::size_t d = 0; d < ds.demos.size(); ++d) {
    const Demonstration& demo = ds.demos[d];
    instructor.reset(objects_for_policy(ds, d, policy));
    bool prev_erroneous = false;
    for (std::size_t i = 0; i < demo.size(); ++i) {
      const Eigen::VectorXd q = demo.position.row(static_cast<Eigen::Index>(i)).transpose();
      const Eigen::VectorXd v = demo.velocity.row(static_cast<Eigen::Index>(i)).transpose();
      const Instruction& ins = instructor.step(demo.time[i], q.data(), v.data());
      ++samples;
      changes += ins.changed ? 1 : 0;
      // Count erroneous actions, not samples: the flag rises once per action.
      errors += ins.erroneous && (i == 0 || !prev_erroneous) ? 1 : 0;
      prev_erroneous = ins.erroneous;
      ordered_json j;
      j["demo"] = demo.name;
      j["time"] = demo.time[i];
      j["subgoal"] = ins.subgoal;
      j["in_region"] = ins.in_region;
      j["current"] = primitive_to_string(ins.current, dof);
      j["instructed"] = primitive_to_string(ins.instructed, dof);
      j["erroneous"] = ins.erroneous;
      j["matches"] = ins.operator_matches;
      j["confidence"] = ins.confidence;
      j["desired_velocity"] = vec_json(ins.desired_velocity);
      j["joystick"] = ins.joystick;
      lines += j.dump() + "\n";
    }
  }
  if (out) {
    write_output(*out, lines, "--out");
    std::cout << samples << " samples of " << ds.demos.size() << " demos answered: " << changes
              << " instruction changes, " << errors << " erroneous actions flagged -> "
              << out->string() << "\n";
  } else {
    std::cout << lines;
  }
  return 0;
}

int evaluate(const fs::path& policy_path, const fs::path& manifest, bool json) {
  const io::Dataset ds = io::load_dataset(manifest);
  const InstructionPolicy policy = io::load_policy(policy_path, &ds.robot);
  std::vector<Demonstration> demos = ds.demos;
  for (std::size_t d = 0; d < demos.size(); ++d) demos[d].objects = objects_for_policy(ds, d, policy);
  const EvaluationResult r = evaluate_next_primitive(policy, ds.robot, demos);
  if (json) {
    ordered_json j;
    auto acc = [](const TopKAccuracy& a) {
      return ordered_json{{"boundaries", a.boundaries}, {"top1", a.top1_rate()},
                          {"top3", a.top3_rate()}};
    };
    j["demos"] = demos.size();
    j["policy"] = acc(r.policy);
    j["plan"] = acc(r.plan);
    j["baseline_no_subgoals"] = acc(r.baseline);
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "next-primitive accuracy on " << demos.size() << " held-out demos ("
              << r.policy.boundaries << " segment boundaries)\n"
              << "  subgoal policy:          top-1 " << num(100 * r.policy.top1_rate(), 3)
              << " %, top-3 " << num(100 * r.policy.top3_rate(), 3) << " %\n"
              << "  plan's next step:        top-1 " << num(100 * r.plan.top1_rate(), 3)
              << " %, top-3 " << num(100 * r.plan.top3_rate(), 3) << " %\n"
              << "  baseline (no subgoals):  top-1 " << num(100 * r.baseline.top1_rate(), 3)
              << " %, top-3 " << num(100 * r.baseline.top3_rate(), 3) << " %\n";
  }
  return 0;
}

int inspect(const fs::path& policy_path, bool json) {
  const std::string text = io::read_text_file(policy_path, io::InputKind::kPolicy);
  std::string hash;
  const InstructionPolicy p = io::parse_policy(text, policy_path.string(), nullptr, &hash);
  const std::size_t dof = p.dof;
  ordered_json j;
  j["robot"] = {{"name", p.robot_name}, {"hash", p.robot_hash}, {"dof", dof}};
  j["content_hash"] = hash;
  j["objects"] = p.object_names;
  j["training"] = {{"demos", p.summary.demos},
                   {"samples", p.summary.samples},
                   {"segments", p.summary.segments},
                   {"duration_s", p.summary.duration}};
  ordered_json sg = ordered_json::array();
  for (const auto& g : p.subgoals) {
    sg.push_back({{"object", p.object_names[g.object]},
                  {"members", g.members},
                  {"mean", vec_json(g.mean)},
                  {"covariance", mat_json(g.covariance)}});
  }
  j["subgoals"] = sg;
  ordered_json pr = ordered_json::array();
  std::vector<std::string> names;
  for (const auto& info : p.primitives) {
    names.push_back(primitive_to_string(info.code, dof));
    pr.push_back({{"primitive", names.back()},
                  {"segments", info.segments},
                  {"samples", info.samples},
                  {"velocity_mean", vec_json(info.velocity_mean)},
                  {"velocity_variance", vec_json(info.velocity_variance)}});
  }
  j["primitives"] = pr;
  j["subgoal_transitions"] = mat_json(p.subgoal_transitions());
  ordered_json tr = ordered_json::array();
  for (std::size_t k = 0; k < p.subgoal_count(); ++k) tr.push_back(mat_json(p.primitive_transitions(k)));
  j["primitive_transitions"] = tr;
  if (json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "policy " << policy_path.string() << "\n  content hash " << hash << "\n  robot "
            << p.robot_name << " (" << dof << " joints, hash " << p.robot_hash.substr(0, 12)
            << ")\n  trained on " << p.summary.demos << " demos, " << p.summary.samples
            << " samples, " << p.summary.segments << " segments\n\nsubgoals (object frame: x y z "
            << "[m], pitch [rad]; sd = sqrt of the covariance diagonal):\n";
  for (std::size_t k = 0; k < p.subgoal_count(); ++k) {
    const auto& g = p.subgoals[k];
    std::cout << "  " << k << "  " << p.object_names[g.object] << "  members " << g.members
              << "  mean";
    for (int d = 0; d < 4; ++d) std::cout << " " << num(g.mean[d], 3);
    std::cout << "  sd";
    for (int d = 0; d < 4; ++d) std::cout << " " << num(std::sqrt(g.covariance(d, d)), 2);
    // The most frequent transition under this subgoal, as a reading aid.
    Eigen::Index r = 0, c = 0;
    const double m = p.transition_counts[k].maxCoeff(&r, &c);
    if (m > 0) std::cout << "  typical " << names[r] << "->" << names[c] << " (" << m << "x)";
    std::cout << "\n";
  }
  std::cout << "\nprimitives (digits in joint order; 1 = positive, 2 = still, 3 = negative):\n";
  for (std::size_t i = 0; i < p.primitive_count(); ++i) {
    std::cout << "  " << names[i] << "  segments " << p.primitives[i].segments << "  mean velocity [rad/s]";
    for (Eigen::Index d = 0; d < p.primitives[i].velocity_mean.size(); ++d) {
      std::cout << " " << num(p.primitives[i].velocity_mean[d], 2);
    }
    std::cout << "\n";
  }
  std::cout << "\nsubgoal transitions Pi (rows: from, columns: to):\n";
  const Eigen::MatrixXd pi = p.subgoal_transitions();
  for (Eigen::Index r2 = 0; r2 < pi.rows(); ++r2) {
    std::cout << "  ";
    for (Eigen::Index c2 = 0; c2 < pi.cols(); ++c2) std::cout << num(pi(r2, c2), 2) << " ";
    std::cout << "\n";
  }
  std::cout << "(per-subgoal primitive transitions: coteach inspect --json)\n";
  return 0;
}

int calibrate(const CalibrateArgs& args) {
  PolicyParams params = resolve_params(args.params);
  const io::Dataset ds = io::load_dataset(args.manifest);
  std::vector<std::vector<PrimitiveCode>> labels;
  for (std::size_t d = 0; d < ds.demos.size(); ++d) {
    const fs::path csv = ds.manifest.demos[d].file;
    const fs::path lab = csv.parent_path() / (csv.stem().string() + args.labels_suffix);
    labels.push_back(io::load_labels_csv(lab, ds.robot.dof(), ds.demos[d].time));
  }
  std::vector<double> etas = args.eta_grid, durations = args.duration_grid;
  // Default grid: eta 0.01, 0.02, 0.05 ... 0.95 by 0.05, 0.98, 0.99 (so that a best value near
  // either end of (0, 1) is seen as such, not clipped at 0.05 / 0.95); minimum duration 0 ...
  // 0.6 s by 0.04 s.
  if (etas.empty()) {
    etas = {0.01, 0.02};
    for (int i = 1; i <= 19; ++i) etas.push_back(i / 20.0);
    etas.push_back(0.98);
    etas.push_back(0.99);
  }
  if (durations.empty()) {
    for (int i = 0; i <= 15; ++i) durations.push_back(i / 25.0);
  }
  if (etas.size() > kMaxGridValues) {
    throw io::InputError("command line", 0, "--eta-grid",
                         std::to_string(etas.size()) + " values; at most " +
                             std::to_string(kMaxGridValues));
  }
  if (durations.size() > kMaxGridValues) {
    throw io::InputError("command line", 0, "--duration-grid",
                         std::to_string(durations.size()) + " values; at most " +
                             std::to_string(kMaxGridValues));
  }
  if (args.out) io::refuse_overwriting_input(*args.out, "--out");
  spdlog::info("calibrating on {} labelled demos: {} eta x {} durations", ds.demos.size(),
               etas.size(), durations.size());
  const CalibrationResult r = calibrate_segmentation(ds.robot, ds.demos, labels, params.segmentation,
                                                     etas, durations, args.tolerance);
  params.segmentation.eta = r.best.eta;
  params.segmentation.min_duration = r.best.min_duration;
  if (args.out) write_output(*args.out, io::policy_params_to_yaml(params), "--out");
  if (args.json) {
    ordered_json j;
    j["eta"] = r.best.eta;
    j["min_duration"] = r.best.min_duration;
    j["agreement_exact"] = r.best.agreement.exact_rate();
    j["agreement_tolerant"] = r.best.agreement.tolerant_rate();
    j["tolerance_samples"] = args.tolerance;
    ordered_json t = ordered_json::array();
    for (const auto& pt : r.table) {
      t.push_back({{"eta", pt.eta}, {"min_duration", pt.min_duration},
                   {"exact", pt.agreement.exact_rate()}, {"tolerant", pt.agreement.tolerant_rate()}});
    }
    j["table"] = t;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "best eta " << num(r.best.eta, 3) << ", min duration " << num(r.best.min_duration, 3)
              << " s: per-sample agreement " << num(100 * r.best.agreement.exact_rate(), 4)
              << " % exact, " << num(100 * r.best.agreement.tolerant_rate(), 4) << " % within "
              << args.tolerance << " samples of a labelled change\n";
    if (args.out) std::cout << "parameters written to " << args.out->string() << "\n";
  }
  return 0;
}

}  // namespace coteach::cli
