// Bench tests of the training pipeline as separate processes: ingest -> segmenter -> trainer ->
// policy server over loopback DDS, compared byte for byte with offline training (`coteach
// train`), recovering from kill -9 of the segmenter and of the trainer, and the trainer's publish
// gate holding back a stored version whose instructions cannot load the truck.
#include <gtest/gtest.h>

#include <csignal>
#include <map>

#include "bench_fixture.hpp"
#include "coteach/app/policy_store.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/policy_yaml.hpp"
#include "coteach/msg/DatasetPubSubTypes.h"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "coteach/wire/serving.hpp"
#include "policy_fixtures.hpp"

namespace coteach::test {
namespace {

constexpr const char* kCliExe = COTEACH_CLI_EXE;

enum PipelineDomain : int {
  kDomainPipelineOffline = 220,
  kDomainPipelineKillSegmenter = 221,
  kDomainPipelineKillTrainer = 222,
  kDomainPipelineWireRobot = 223,
  kDomainPipelineGate = 224,
};

class PipelineTest : public BenchTest {
 protected:
  /// `coteach train` on the manifest: the reference every DDS-trained policy must equal.
  std::string offline_policy(const fs::path& manifest, const std::string& name) {
    const fs::path out = dir_ / (name + ".yaml");
    ChildProcess cli(kCliExe, {"--log-level", "warn", "train", manifest.string(), "--out",
                               out.string()},
                     (dir_ / (name + ".log")).string());
    EXPECT_EQ(cli.wait_exit(60s), std::optional<int>(0)) << log_of(name);
    return read_file(out);
  }

  void launch_pipeline(const std::string& ingest_extra = "",
                       const std::string& trainer_extra = "") {
    launch(kIngestExe, write_config("ingest", "dataset_dir: data\nwatch_period_ms: 200\n" +
                                                  ingest_extra),
           "ingest");
    launch_segmenter();
    launch_trainer(trainer_extra);
  }
  ChildProcess& launch_segmenter() {
    return launch(kSegmenterExe,
                  write_config("segmenter", "request_period_ms: 300\nstatus_period_ms: 100\n"),
                  "segmenter");
  }
  ChildProcess& launch_trainer(const std::string& extra = "") {
    return launch(kTrainerExe, write_config("trainer", "model_store: store\n" + extra),
                  "trainer");
  }

  /// Waits (bounded) until the store holds `count` versions; returns their texts.
  std::vector<std::string> wait_store(std::size_t count, std::chrono::seconds timeout) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      const auto entries = app::scan_store(dir_ / "store");
      if (entries.size() >= count) {
        std::vector<std::string> out;
        for (const auto& e : entries) out.push_back(read_file(e.path));
        return out;
      }
      std::this_thread::sleep_for(50ms);
    }
    return {};
  }

  std::string logs() {
    return log_of("ingest") + log_of("segmenter") + log_of("trainer");
  }
};

// Demos in -> policy out: the served policy is byte-identical to offline training on the same
// files; a robot's recording is stored, becomes revision 2 and is trained into version 2.
TEST_F(PipelineTest, TrainsWhatOfflineTrainingGivesAndRecordsNewDemos) {
  open_participant(kDomainPipelineOffline);
  write_sim_dataset(dir_ / "data", robot_, 71);
  const std::string want_v1 = offline_policy(dir_ / "data" / "manifest.yaml", "offline1");
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 1024);
  const std::string robot_line = "robot: " + kRobotFile.string() + "\n";
  auto& server = launch(kPolicyServerExe, write_config("ps", robot_line), "ps");
  const auto t = Clock::now();
  launch_pipeline();
  auto got = wait_store(1, 60s);
  ASSERT_EQ(got.size(), 1u) << logs();
  std::printf("3 demos ingested, segmented, trained and stored after %.0f ms\n", ms_since(t));
  EXPECT_EQ(got[0], want_v1) << "DDS-trained policy differs from `coteach train`";
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                          20s))
      << log_of("ps");

  // A robot records one more demonstration: ingest stores it (nothing lost), announces revision
  // 2, and the trainer's version 2 equals offline training on the grown dataset. No
  // wait_for_readers: a simulator that records waits for its recorder by itself.
  auto& sim = launch(kSimExe,
                     write_config("sim", robot_line + "seed: 9\ndemos: 1\ncycles: 1\n"
                                                      "speed: 20\npublish_demos: true\n"),
                     "sim");
  got = wait_store(2, 90s);
  ASSERT_EQ(got.size(), 2u) << logs() << log_of("sim");
  EXPECT_EQ(got[0], want_v1);  // never overwritten
  const io::Dataset ds = io::load_dataset(dir_ / "data" / "manifest.yaml");
  ASSERT_EQ(ds.demos.size(), 4u);
  sim::SimOptions opts;
  opts.demos = 1;
  opts.cycles = 1;
  opts.seed = 9;
  const Demonstration recorded = sim::simulate_truck_loading(robot_, opts).demos[0].demo;
  EXPECT_EQ(ds.demos[3].size(), recorded.size());
  EXPECT_EQ(got[1], offline_policy(dir_ / "data" / "manifest.yaml", "offline2"));
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 2; },
                          20s))
      << log_of("ps");
  EXPECT_EQ(sim.stop(SIGTERM, 2s), std::optional<int>(0));
  EXPECT_EQ(server.stop(SIGTERM, 2s), std::optional<int>(0));
  for (auto& c : children_) {
    if (c->running()) {
      EXPECT_EQ(c->stop(SIGTERM, 2s), std::optional<int>(0)) << logs();
    }
  }
}

// kill -9 of the segmenter while the dataset streams in; the restarted segmenter asks ingest for
// the demos again (the journal shows it) and the policy equals an uninterrupted run's.
TEST_F(PipelineTest, SegmenterKilledMidDatasetGivesTheSamePolicy) {
  open_participant(kDomainPipelineKillSegmenter);
  write_sim_dataset(dir_ / "data", robot_, 72, 4);
  const std::string want = offline_policy(dir_ / "data" / "manifest.yaml", "offline");
  std::size_t total = 0;
  for (const auto& d : io::load_dataset(dir_ / "data" / "manifest.yaml").demos) total += d.size();
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 1024);
  // ~2.5 s of streaming, so the kill lands in the middle.
  launch(kIngestExe, write_config("ingest", "dataset_dir: data\npublish_rate: " +
                                                std::to_string(total / 2.5) + "\n"),
         "ingest");
  auto* segmenter = &launch_segmenter();
  launch_trainer();
  // The segmenter's own count (status every 100 ms): kill once it holds a quarter of the samples.
  std::uint64_t seen = 0;
  const auto mid = wait_status(
      status, "segmenter",
      [&](const msg::ServiceStatus& s) {
        for (const auto& c : s.counters()) {
          if (c.name() == "samples_received") seen = c.value();
        }
        return seen >= total / 4;
      },
      30s);
  ASSERT_TRUE(mid.has_value()) << logs();
  ASSERT_LT(seen, total) << "the segmenter already had every sample: not mid-dataset";
  ASSERT_TRUE(segmenter->running());
  ::kill(segmenter->pid(), SIGKILL);
  ASSERT_EQ(segmenter->wait_exit(5s), std::optional<int>(128 + SIGKILL));
  std::printf("segmenter killed after %llu of %zu samples\n",
              static_cast<unsigned long long>(seen), total);
  EXPECT_TRUE(app::scan_store(dir_ / "store").empty());
  launch_segmenter();
  const auto got = wait_store(1, 60s);
  ASSERT_EQ(got.size(), 1u) << logs();
  EXPECT_EQ(got[0], want) << "policy after the restart differs from `coteach train`";
  // No second version: once the trainer reports that it received the segments of all 4 demos
  // and trained once, nothing is left for it to train on.
  const auto settled = wait_status(
      status, "trainer",
      [](const msg::ServiceStatus& s) {
        return counter(s, "segment_messages") >= 4 && counter(s, "trainings") >= 1;
      },
      20s);
  ASSERT_TRUE(settled.has_value()) << logs();
  EXPECT_EQ(counter(*settled, "trainings"), 1u);
  EXPECT_EQ(counter(*settled, "versions_stored"), 1u);
  EXPECT_EQ(app::scan_store(dir_ / "store").size(), 1u);
  const std::string journal = read_file(dir_ / "data" / "journal.jsonl");
  EXPECT_NE(journal.find("\"reason\":\"request segmenter"), std::string::npos) << journal;
}

// kill -9 of the trainer while revision 2 of the dataset is on its way; the restarted trainer
// gets the durable announcement, model and segments and stores exactly the version an
// uninterrupted run stores. A restarted ingest keeps the revision (journal).
TEST_F(PipelineTest, TrainerKilledMidDatasetGivesTheSamePolicy) {
  open_participant(kDomainPipelineKillTrainer);
  write_sim_dataset(dir_ / "data", robot_, 73, 2);
  const std::string want_v1 = offline_policy(dir_ / "data" / "manifest.yaml", "offline1");
  dds::Reader<msg::DatasetAnnouncementPubSubType> announcements(
      *participant_, dds::topics::kDataset, 16);
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 1024);
  launch_pipeline();
  auto got = wait_store(1, 60s);
  ASSERT_EQ(got.size(), 1u) << logs();
  EXPECT_EQ(got[0], want_v1);

  // Revision 2: two more demos land in the dataset directory (as a site's file copy would).
  write_sim_dataset(dir_ / "more", robot_, 74, 2);
  io::Manifest m = io::load_manifest(dir_ / "data" / "manifest.yaml");
  std::vector<io::ManifestDemo> entries;
  for (auto d : m.demos) {
    d.file = d.file.filename();
    entries.push_back(d);
  }
  for (auto d : io::load_manifest(dir_ / "more" / "manifest.yaml").demos) {
    const fs::path name = "more_" + d.file.filename().string();
    fs::copy_file(d.file, dir_ / "data" / name);
    d.file = name;
    entries.push_back(d);
  }
  const std::string want_v2 = [&] {
    io::write_file_atomic(dir_ / "data" / "manifest.yaml",
                          io::manifest_to_yaml("robot.yaml", entries));
    return offline_policy(dir_ / "data" / "manifest.yaml", "offline2");
  }();
  ChildProcess* trainer = children_[2].get();
  bool announced = false;
  const auto until = Clock::now() + 20s;
  while (!announced && Clock::now() < until) {
    if (auto a = announcements.take(100ms)) announced = a->revision() == 2;
  }
  ASSERT_TRUE(announced) << logs();
  ::kill(trainer->pid(), SIGKILL);
  ASSERT_EQ(trainer->wait_exit(5s), std::optional<int>(128 + SIGKILL));
  EXPECT_EQ(app::scan_store(dir_ / "store").size(), 1u);
  launch_trainer();
  got = wait_store(2, 60s);
  ASSERT_EQ(got.size(), 2u) << logs();
  EXPECT_EQ(got[0], want_v1);
  EXPECT_EQ(got[1], want_v2) << "policy after the restart differs from `coteach train`";

  // Ingest restarted on the same files: same revision, nothing new stored.
  // The segmenter's status once it reports both revisions segmented (a status taken earlier
  // may predate its report of revision 2).
  const auto before = wait_status(
      status, "segmenter",
      [](const msg::ServiceStatus& s) { return counter(s, "datasets_segmented") >= 2; }, 10s);
  ASSERT_TRUE(before.has_value()) << logs();
  ChildProcess* ingest = children_[0].get();
  EXPECT_EQ(ingest->stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("ingest");
  launch(kIngestExe, write_config("ingest", "dataset_dir: data\n"), "ingest");
  std::optional<msg::DatasetAnnouncement> again;
  const auto until2 = Clock::now() + 20s;
  while (Clock::now() < until2) {
    if (auto a = announcements.take(100ms); a && a->producer() == "ingest") {
      again = a;
      if (log_of("ingest").find("announced dataset 'data' revision 2") != std::string::npos) break;
    }
  }
  EXPECT_NE(log_of("ingest").find("announced dataset 'data' revision 2"), std::string::npos)
      << log_of("ingest");
  // The restarted ingest streams the 4 demos again on start: wait until the segmenter has
  // received all of them (evidence the stream arrived), then for two more of its status
  // periods: it segments nothing new (same revision), so the trainer gets nothing to store.
  const std::uint64_t received = counter(*before, "demos_received");
  const auto restreamed = wait_status(
      status, "segmenter",
      [&](const msg::ServiceStatus& s) { return counter(s, "demos_received") >= received + 4; },
      30s);
  ASSERT_TRUE(restreamed.has_value()) << logs();
  std::optional<msg::ServiceStatus> later;
  for (int i = 0; i < 2; ++i) {
    later = wait_status(status, "segmenter", [](const auto&) { return true; }, 5s);
    ASSERT_TRUE(later.has_value()) << logs();
  }
  EXPECT_EQ(counter(*later, "datasets_segmented"), counter(*before, "datasets_segmented"))
      << logs();
  EXPECT_EQ(app::scan_store(dir_ / "store").size(), 2u) << logs();
}

// A policy trained with a subgoal arrival radius so large that no subgoal is ever left behind:
// the trainer stores it (the store keeps everything) but does not publish it, and its status
// says which threshold failed with the measured figure. The same store with the gate disabled
// publishes it, as before the gate.
TEST_F(PipelineTest, PolicyThatCannotTeachIsStoredButNotPublished) {
  open_participant(kDomainPipelineGate);
  write_sim_dataset(dir_ / "data", robot_, 75);
  std::ofstream(dir_ / "broken.yaml") << "guidance:\n  arrive_mahalanobis2: 1.0e6\n";
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 1024);
  dds::Reader<msg::PolicyModelPubSubType> models(*participant_, dds::topics::kPolicyModel, 16);
  auto& server = launch(kPolicyServerExe,
                        write_config("ps", "robot: " + kRobotFile.string() +
                                               "\nstatus_period_ms: 100\n"),
                        "ps");
  launch_pipeline("", "params: broken.yaml\nstatus_period_ms: 100\n");
  const auto got = wait_store(1, 60s);
  ASSERT_EQ(got.size(), 1u) << logs();
  const auto held = wait_status(
      status, "trainer",
      [](const msg::ServiceStatus& s) {
        return s.last_error().find("version 1 held back") != std::string::npos;
      },
      30s);
  ASSERT_TRUE(held.has_value()) << logs();
  std::printf("trainer status: %s\n", held->last_error().c_str());
  EXPECT_NE(held->last_error().find("completion 0.000 < 0.9"), std::string::npos)
      << held->last_error();
  EXPECT_NE(held->last_error().find("(rehearsal on 20 placements)"), std::string::npos)
      << held->last_error();
  EXPECT_EQ(held->state(), msg::SERVICE_DEGRADED);
  EXPECT_EQ(held->policy_version(), 0u);
  for (const auto& c : held->counters()) {
    if (c.name() == "versions_published") {
      EXPECT_EQ(c.value(), 0u);
    }
  }
  // The decision came before that status on the trainer's one thread: a published model would
  // have been written (durably) before it.
  EXPECT_FALSE(models.take(300ms).has_value()) << "a held-back version was published";
  const std::string trainer_log = log_of("trainer");
  EXPECT_NE(trainer_log.find("version 1 rehearsal: world excavator, 20 placements: completion "
                             "0.000 (0/60 cycles)"),
            std::string::npos)
      << trainer_log;
  EXPECT_TRUE(server.running());

  // The gate disabled: the stored version is published (republish_newest), the server serves it.
  ChildProcess* trainer = children_[3].get();
  EXPECT_EQ(trainer->stop(SIGTERM, 5s), std::optional<int>(0)) << log_of("trainer");
  launch_trainer("params: broken.yaml\npublish_gate: {enabled: false}\n");
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                          20s))
      << log_of("ps") << log_of("trainer");
  EXPECT_EQ(app::scan_store(dir_ / "store").size(), 1u);
  for (auto& c : children_) {
    if (c->running()) {
      EXPECT_EQ(c->stop(SIGTERM, 2s), std::optional<int>(0)) << logs();
    }
  }
}

// Policies on the wire that the policy server must not serve: trained for another robot under
// this robot's name (hash and joint count differ), or for another robot name altogether.
TEST_F(PipelineTest, PolicyForAnotherRobotIsRejectedOnTheWire) {
  open_participant(kDomainPipelineWireRobot);
  const TrainedPolicy own = train_test_policy(robot_, 81);
  io::write_file_new(dir_ / "store" / app::store_file_name(1), own.text);
  const RobotModel loader =
      io::load_robot(fs::path(COTEACH_SOURCE_DIR) / "config/robots/wheel_loader.yaml");
  const TrainedPolicy other = train_test_policy(loader, 82);
  dds::Reader<msg::ServiceStatusPubSubType> status(*participant_, dds::topics::kStatus, 1024);
  dds::Writer<msg::PolicyModelPubSubType> models(*participant_, dds::topics::kPolicyModel);
  auto& server = launch(kPolicyServerExe,
                        write_config("ps", "robot: " + kRobotFile.string() +
                                               "\nmodel_store: store\nstatus_period_ms: 100\n"),
                        "ps");
  ASSERT_TRUE(wait_status(status, "ps", [](const auto& s) { return s.policy_version() == 1; },
                          20s))
      << log_of("ps");
  ASSERT_TRUE(models.wait_for_matched(1, 10s));
  auto message = [](const std::string& robot_name, std::uint64_t version,
                    const std::string& text) {
    return wire::policy_message(robot_name, version, text, "bench", 0.0);
  };
  // Same name as this robot, trained for the wheel loader: rejected, version 1 keeps serving.
  ASSERT_TRUE(models.write_reliably(message(robot_.name, 2, other.text), 5s));
  const auto rejected = wait_status(
      status, "ps",
      [](const auto& s) { return s.last_error().find("version 2") != std::string::npos; }, 10s);
  ASSERT_TRUE(rejected.has_value()) << log_of("ps");
  EXPECT_EQ(rejected->policy_version(), 1u);
  std::printf("rejected: %s\n", rejected->last_error().c_str());
  // Another robot's name: not this server's business, ignored; version 1 still serves. Evidence
  // that the server handled it: its count of policies received goes up by one.
  const std::uint64_t received = counter(*rejected, "policies_received");
  ASSERT_TRUE(models.write_reliably(message(loader.name, 3, other.text), 5s));
  const auto after = wait_status(
      status, "ps",
      [&](const msg::ServiceStatus& s) { return counter(s, "policies_received") > received; },
      10s);
  ASSERT_TRUE(after.has_value()) << log_of("ps");
  EXPECT_EQ(counter(*after, "policies_received"), received + 1);
  EXPECT_EQ(counter(*after, "policies_rejected"), counter(*rejected, "policies_rejected"));
  EXPECT_EQ(after->policy_version(), 1u);
  EXPECT_TRUE(server.running());
  EXPECT_EQ(server.stop(SIGTERM, 2s), std::optional<int>(0)) << log_of("ps");
}

}  // namespace
}  // namespace coteach::test
