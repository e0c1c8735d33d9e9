#include "coteach/sim/dataset_writer.hpp"

#include <charconv>
#include <stdexcept>
#include <system_error>

#include "coteach/core/primitive.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/manifest.hpp"

namespace coteach::sim {
namespace {

// "%.9g" as in the demonstration CSV, but through std::to_chars so that no locale can turn the
// decimal point into a comma.
void append_number(std::string& out, double v) {
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  out.append(buf, result.ptr);
}

// Double-quoted YAML scalar: always quoted so names such as "no" or "on" stay strings.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string flow_vector(const ObjectState& v) {
  std::string out = "[";
  for (int k = 0; k < 4; ++k) {
    if (k) out += ", ";
    append_number(out, v[k]);
  }
  return out + "]";
}

std::string flow_names(const std::vector<std::string>& names) {
  std::string out = "[";
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k) out += ", ";
    out += quoted(names[k]);
  }
  return out + "]";
}

std::string labels_csv(const SimulatedDataset& dataset, const SimulatedDemo& sd) {
  const std::size_t dof = dataset.robot.dof();
  std::string out = "time,primitive,phase\n";
  out.reserve(out.size() + sd.demo.size() * (16 + dof + 16));
  for (std::size_t i = 0; i < sd.demo.size(); ++i) {
    append_number(out, sd.demo.time[i]);
    out += ',';
    out += primitive_to_string(sd.true_primitive[i], dof);
    out += ',';
    out += dataset.phase_names.at(static_cast<std::size_t>(sd.phase[i]));
    out += '\n';
  }
  return out;
}

std::string ground_truth_yaml(const SimulatedDataset& dataset) {
  std::string out =
      "# Ground truth of a simulated dataset. subgoals: per phase, the mean true pose where the\n"
      "# phase starts, in the frame of the phase's object: x, y, z [m], pitch [rad].\n";
  out += "phases: " + flow_names(dataset.phase_names) + "\n";
  out += "objects: " + flow_names(dataset.object_names) + "\n";
  const auto subgoals = ground_truth_subgoals(dataset);
  out += subgoals.empty() ? "subgoals: []\n" : "subgoals:\n";
  for (const GroundTruthSubgoal& g : subgoals) {
    out += "  - object: " + quoted(g.object) + "\n";
    out += "    phase: " + quoted(g.phase) + "\n";
    out += "    mean: " + flow_vector(g.mean) + "\n";
    out += "    stddev: " + flow_vector(g.stddev) + "\n";
    out += "    count: " + std::to_string(g.count) + "\n";
  }
  return out;
}

}  // namespace

void write_dataset(const std::filesystem::path& dir, const SimulatedDataset& dataset,
                   const std::string& robot_relpath) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error("cannot create directory '" + dir.string() + "': " + ec.message());
  }
  std::vector<io::ManifestDemo> entries;
  entries.reserve(dataset.demos.size());
  for (const SimulatedDemo& sd : dataset.demos) {
    const std::string csv = sd.demo.name + ".csv";
    io::write_demo_csv(dir / csv, sd.demo, dataset.robot);
    io::write_file_atomic(dir / (sd.demo.name + ".labels.csv"), labels_csv(dataset, sd));
    io::ManifestDemo entry;
    entry.file = csv;
    entry.objects = sd.demo.objects;
    entries.push_back(std::move(entry));
  }
  io::write_file_atomic(dir / "ground_truth.yaml", ground_truth_yaml(dataset));
  // The manifest last: a reader that finds it finds every file it names.
  io::write_file_atomic(dir / "manifest.yaml", io::manifest_to_yaml(robot_relpath, entries));
}

}  // namespace coteach::sim
