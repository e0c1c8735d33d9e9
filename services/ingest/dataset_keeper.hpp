#pragma once
// What ingest decides about its dataset directory (docs/formats.md): the robot description it
// carries, the manifest's current revision (journaled, so revisions stay monotonic across
// restarts), which demonstrations are queued for publication and why, and whether a received
// recording may be stored. Pure C++ (no DDS): the node turns its decisions into messages. One
// thread.
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coteach/wire/demo_stream.hpp"
#include "coteach/io/manifest.hpp"
#include "journal.hpp"

namespace coteach::ingest {

struct DatasetOptions {
  std::filesystem::path dir;      ///< CSVs, robot.yaml and manifest.yaml
  std::string dataset;            ///< name in the journal and on the wire
  std::filesystem::path robot;    ///< robot description; required for a new dataset
  std::filesystem::path journal;  ///< the journal file
};

/// One demonstration to publish.
struct PublishJob {
  std::size_t demo = 0;     ///< index into data().demos
  std::string reason;       ///< "announce", "new revision" or "request <requester> #n"
  std::uint64_t serial = 0; ///< unique per job: a new job, even of the same demo, starts over
};

class DatasetKeeper {
 public:
  using Counters = std::map<std::string, std::uint64_t>;

  /// Opens the journal (creating the directory), copies the robot description into a new
  /// dataset (or checks it against an existing one's) and reads the manifest if there is one.
  /// Throws (std::invalid_argument, io::InputError) on a robot that differs or is missing, or
  /// an unreadable dataset.
  explicit DatasetKeeper(DatasetOptions options);

  const RobotModel& robot() const { return *robot_; }
  /// nullptr until the dataset has a manifest.
  const io::Dataset* data() const { return data_ ? &*data_ : nullptr; }
  const std::vector<JournalDemo>& listed() const { return listed_; }  ///< current revision's
  std::uint64_t revision() const { return revision_; }
  const std::string& name() const { return options_.dataset; }
  /// There is something to announce (a dataset with demos).
  bool announceable() const { return data_ && !listed_.empty(); }

  /// Queues every demo of the current revision; what was queued (or being sent) is dropped.
  void queue_all(const std::string& reason);
  /// A consumer's request: queues the demos it asks for (all when demo_ids is empty) that are
  /// not queued yet. nullopt when it is not for this dataset (or there is none yet); else the
  /// number queued.
  std::optional<std::size_t> request(const std::string& dataset,
                                     const std::vector<std::string>& demo_ids,
                                     const std::string& reason);
  const std::deque<PublishJob>& queue() const { return queue_; }
  /// The front job was published in full: journals it and takes it off the queue.
  void published(double stamp);

  /// Stores a recording (robot id + demo id name its file, never replacing one): an incomplete
  /// one, or one the dataset's own readers would reject, is refused and returns why; stored, it
  /// makes a new revision, which is queued ("new revision"). Throws on failing file I/O.
  std::optional<std::string> store(const wire::AssembledDemo& recording);

  /// Re-reads the manifest when it changed on disk since it was last read; true when that made
  /// a new revision (queued). Throws when the changed manifest cannot be read (the current
  /// revision is kept).
  bool reload_if_changed();

  /// recordings_stored / _rejected, samples_stored, requests, demos_published,
  /// samples_published.
  const Counters& counters() const { return counters_; }

 private:
  void load();

  DatasetOptions options_;
  Journal journal_;
  std::optional<RobotModel> robot_;
  std::optional<io::Dataset> data_;
  std::vector<JournalDemo> listed_;        // current revision's demos
  std::vector<io::ManifestDemo> entries_;  // manifest entries, relative file names
  std::optional<std::filesystem::file_time_type> manifest_time_;
  std::uint64_t revision_ = 0;
  std::deque<PublishJob> queue_;
  std::uint64_t serial_ = 0;
  Counters counters_;
};

}  // namespace coteach::ingest
