#include "dataset_keeper.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "coteach/app/status.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/hash.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/text_file.hpp"

namespace coteach::ingest {
namespace {

namespace fs = std::filesystem;

/// The journal is in the dataset directory by default: that directory must exist first.
fs::path prepared_journal(const DatasetOptions& o) {
  fs::create_directories(o.dir);
  return o.journal;
}

}  // namespace

DatasetKeeper::DatasetKeeper(DatasetOptions options)
    : options_(std::move(options)), journal_(prepared_journal(options_)) {
  const fs::path robot_copy = options_.dir / "robot.yaml";
  if (!options_.robot.empty()) {
    robot_ = io::load_robot(options_.robot);
    // The dataset carries its own copy of the robot description, so it stays valid when moved.
    if (fs::exists(robot_copy)) {
      if (io::robot_hash(io::load_robot(robot_copy)) != io::robot_hash(*robot_)) {
        throw std::invalid_argument("robot: " + options_.robot.string() + " differs from " +
                                    robot_copy.string() + " of the existing dataset");
      }
    } else {
      io::write_file_new(robot_copy, io::read_text_file(options_.robot, io::InputKind::kRobot));
    }
  }
  load();
  if (!robot_) {
    throw std::invalid_argument("robot: required, " + options_.dir.string() +
                                " holds no dataset yet");
  }
}

void DatasetKeeper::load() {
  const fs::path manifest = options_.dir / "manifest.yaml";
  manifest_time_ = io::last_modified(manifest);
  if (!fs::exists(manifest)) return;
  io::Dataset ds = io::load_dataset(manifest);
  if (robot_ && io::robot_hash(ds.robot) != io::robot_hash(*robot_)) {
    throw std::invalid_argument("dataset " + manifest.string() +
                                " names a robot that differs from the configured one");
  }
  std::vector<JournalDemo> listed;
  std::set<std::string> ids;
  for (std::size_t i = 0; i < ds.demos.size(); ++i) {
    const fs::path file = ds.manifest.demos[i].file;
    JournalDemo d;
    d.id = ds.demos[i].name;
    if (!ids.insert(d.id).second) {
      throw io::InputError(manifest.string(), ds.manifest.demos[i].line, "file",
                           "a second demonstration named '" + d.id + "'");
    }
    d.file = fs::relative(file, options_.dir).string();
    d.samples = ds.demos[i].size();
    d.sha256 = io::sha256_hex(io::read_text_file(file, io::InputKind::kDemoCsv));
    listed.push_back(std::move(d));
  }
  entries_.clear();
  for (io::ManifestDemo e : ds.manifest.demos) {
    e.file = fs::relative(e.file, options_.dir);
    entries_.push_back(std::move(e));
  }
  if (!robot_) robot_ = ds.robot;
  data_ = std::move(ds);
  listed_ = std::move(listed);
  const std::uint64_t journaled = journal_.revision(options_.dataset);
  if (journaled > 0 && journal_.announced(options_.dataset) == listed_) {
    revision_ = journaled;
  } else {
    revision_ = journaled + 1;
    journal_.record_announcement(options_.dataset, revision_, listed_, app::wall_time());
  }
}

void DatasetKeeper::queue_all(const std::string& reason) {
  // A new revision supersedes whatever was being sent.
  queue_.clear();
  if (!data_) return;
  for (std::size_t i = 0; i < data_->demos.size(); ++i) queue_.push_back({i, reason, ++serial_});
}

std::optional<std::size_t> DatasetKeeper::request(const std::string& dataset,
                                                  const std::vector<std::string>& demo_ids,
                                                  const std::string& reason) {
  if (dataset != options_.dataset || !data_) return std::nullopt;
  ++counters_["requests"];
  std::size_t added = 0;
  for (std::size_t i = 0; i < data_->demos.size(); ++i) {
    const std::string& id = data_->demos[i].name;
    const bool asked =
        demo_ids.empty() || std::find(demo_ids.begin(), demo_ids.end(), id) != demo_ids.end();
    const bool queued = std::any_of(queue_.begin(), queue_.end(),
                                    [&](const PublishJob& j) { return j.demo == i; });
    if (asked && !queued) {
      queue_.push_back({i, reason, ++serial_});
      ++added;
    }
  }
  return added;
}

void DatasetKeeper::published(double stamp) {
  const PublishJob& job = queue_.front();
  const Demonstration& demo = data_->demos[job.demo];
  journal_.record_publication(options_.dataset, revision_, demo.name, demo.size(), job.reason,
                              stamp);
  ++counters_["demos_published"];
  counters_["samples_published"] += demo.size();
  spdlog::info("published demo '{}' ({} samples, revision {}, {})", demo.name, demo.size(),
               revision_, job.reason);
  queue_.pop_front();
}

std::optional<std::string> DatasetKeeper::store(const wire::AssembledDemo& a) {
  const std::string name = "recording '" + io::excerpt(a.demo_id) + "' of robot '" +
                           io::excerpt(a.robot_id) + "'";
  if (!a.complete) {
    ++counters_["recordings_rejected"];
    return name + " rejected: " + a.problem;
  }
  io::ManifestDemo entry;
  entry.objects = a.demo.objects;
  // Never replace a recording: a repeated demo id gets a numbered file.
  const std::string stem = wire::safe_file_stem(a.robot_id + "_" + a.demo_id);
  fs::path file = stem + ".csv";
  for (int n = 1; fs::exists(options_.dir / file); ++n) {
    file = stem + "-" + std::to_string(n) + ".csv";
  }
  io::write_demo_csv(options_.dir / file, a.demo, *robot_);
  entry.file = file;
  std::vector<io::ManifestDemo> entries = entries_;
  entries.push_back(entry);
  const std::string manifest_text = io::manifest_to_yaml("robot.yaml", entries);
  // What the dataset's own readers would reject (a non-finite or out-of-range value, task
  // objects other than the dataset's) must not reach the manifest: a manifest that no longer
  // loads would take every stored recording with it. The candidate is checked by those readers
  // first; only then does it replace the manifest.
  const fs::path candidate = options_.dir / ".manifest.yaml.candidate";
  try {
    io::write_file_atomic(candidate, manifest_text);
    (void)io::load_manifest(candidate);
    (void)io::load_demo_csv(options_.dir / file, *robot_);
  } catch (const io::InputError& e) {
    std::error_code ec;
    fs::remove(candidate, ec);
    fs::remove(options_.dir / file, ec);
    ++counters_["recordings_rejected"];
    return name + " rejected: " + e.what();
  }
  std::error_code ec;
  fs::remove(candidate, ec);
  io::write_file_atomic(options_.dir / "manifest.yaml", manifest_text);
  entries_ = std::move(entries);
  ++counters_["recordings_stored"];
  counters_["samples_stored"] += a.demo.size();
  spdlog::info("stored {} ({} samples) as {}; dataset has {} demos", name, a.demo.size(),
               file.string(), entries_.size());
  load();
  queue_all("new revision");
  return std::nullopt;
}

bool DatasetKeeper::reload_if_changed() {
  const auto t = io::last_modified(options_.dir / "manifest.yaml");
  if (!t || t == manifest_time_) return false;
  const std::uint64_t before = revision_;
  load();
  if (revision_ == before) return false;
  spdlog::info("manifest changed on disk: revision {}", revision_);
  queue_all("new revision");
  return true;
}

}  // namespace coteach::ingest
