#include "coteach/io/manifest.hpp"
#include "coteach/io/text_file.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "coteach/io/demo_csv.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "yaml_util.hpp"

namespace coteach::io {
namespace {

namespace fs = std::filesystem;
using detail::Node;
using detail::Reader;

fs::path resolve(const fs::path& manifest, const std::string& relative) {
  const fs::path p(relative);
  return p.is_absolute() ? p : manifest.parent_path() / p;
}

std::string name_set(const std::vector<TaskObject>& objects) {
  std::string out = "{";
  for (std::size_t i = 0; i < objects.size(); ++i) out += (i ? ", " : "") + objects[i].name;
  return out + "}";
}

bool same_names(const std::vector<TaskObject>& a, const std::vector<TaskObject>& b) {
  if (a.size() != b.size()) return false;
  for (const TaskObject& x : a) {
    bool found = false;
    for (const TaskObject& y : b) found = found || x.name == y.name;
    if (!found) return false;
  }
  return true;
}

}  // namespace

Manifest load_manifest(const fs::path& path) {
  const std::string text = read_text_file(path, InputKind::kManifest);
  const Reader r(path.string());
  const Node root = r.parse(text);
  r.check_keys(root, {"robot", "demos"});

  Manifest manifest;
  manifest.path = path;
  const Node robot = r.get(root, "robot");
  manifest.robot_path = resolve(path, r.nonempty_string(robot));
  manifest.robot_line = robot.line;

  const Node demos = r.get(root, "demos");
  const std::size_t count = r.size(demos);
  if (count == 0) r.fail(demos, "a dataset needs at least one demo");
  for (std::size_t i = 0; i < count; ++i) {
    const Node item = r.at(demos, i);
    r.check_keys(item, {"file", "objects"});
    ManifestDemo demo;
    demo.line = item.line;
    const Node file = r.get(item, "file");
    demo.file = resolve(path, r.nonempty_string(file));
    for (std::size_t k = 0; k < manifest.demos.size(); ++k) {
      if (manifest.demos[k].file.lexically_normal() == demo.file.lexically_normal()) {
        r.fail(file, "same file as demos[" + std::to_string(k) + "]");
      }
    }

    const Node objects = r.get(item, "objects");
    const auto entries = r.entries(objects);
    if (entries.empty()) r.fail(objects, "a demo needs at least one task object");
    for (const auto& [name, value] : entries) {
      if (name.empty()) r.fail(value, "object names must not be empty");
      const std::vector<double> p = r.numbers(value, 3);
      for (std::size_t k = 0; k < 3; ++k) {
        // The same bound as recorded values: distances to objects stay finite when squared.
        if (!(std::abs(p[k]) <= kMaxCsvValue)) {
          r.fail(r.at(value, k), "|position| must be at most " +
                                     detail::format_double(kMaxCsvValue) + " m");
        }
      }
      demo.objects.push_back(TaskObject{name, Eigen::Vector3d(p[0], p[1], p[2])});
    }
    // The policy's subgoals are attached to objects by name, so every demo must be recorded
    // with the same objects (their positions may differ).
    if (i > 0 && !same_names(demo.objects, manifest.demos[0].objects)) {
      r.fail(objects, "names objects " + name_set(demo.objects) + ", but demos[0] names " +
                          name_set(manifest.demos[0].objects) +
                          "; every demo must name the same objects");
    }
    manifest.demos.push_back(std::move(demo));
  }
  return manifest;
}

Dataset load_dataset(const fs::path& manifest_path) {
  Dataset dataset;
  dataset.manifest = load_manifest(manifest_path);
  const Manifest& m = dataset.manifest;
  const std::string source = manifest_path.string();

  if (const std::string why = not_a_regular_file(m.robot_path); !why.empty()) {
    throw InputError(source, m.robot_line, "robot",
                     "robot description '" + excerpt(m.robot_path.string(), 256) + "' " + why);
  }
  dataset.robot = load_robot(m.robot_path);

  for (const TaskObject& o : m.demos.front().objects) dataset.object_names.push_back(o.name);

  for (std::size_t i = 0; i < m.demos.size(); ++i) {
    const ManifestDemo& entry = m.demos[i];
    if (const std::string why = not_a_regular_file(entry.file); !why.empty()) {
      throw InputError(source, entry.line, "demos[" + std::to_string(i) + "].file",
                       "demonstration file '" + excerpt(entry.file.string(), 256) + "' " + why);
    }
    Demonstration demo = load_demo_csv(entry.file, dataset.robot);
    for (const std::string& name : dataset.object_names) {
      for (const TaskObject& o : entry.objects) {
        if (o.name == name) demo.objects.push_back(o);
      }
    }
    dataset.demos.push_back(std::move(demo));
  }
  return dataset;
}

std::string manifest_to_yaml(const std::string& robot_relpath,
                             const std::vector<ManifestDemo>& demos) {
  using detail::yaml_string;
  std::string out = "robot: " + yaml_string(robot_relpath) + "\n";
  out += demos.empty() ? "demos: []\n" : "demos:\n";
  for (const ManifestDemo& d : demos) {
    out += "  - file: " + yaml_string(d.file.generic_string()) + "\n";
    out += "    objects: {";
    for (std::size_t k = 0; k < d.objects.size(); ++k) {
      if (k) out += ", ";
      out += yaml_string(d.objects[k].name) + ": " + detail::flow_vector(d.objects[k].position);
    }
    out += "}\n";
  }
  return out;
}

}  // namespace coteach::io
