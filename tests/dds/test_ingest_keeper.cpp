// Ingest's dataset decisions (DatasetKeeper) on a temporary directory, without DDS: storing a
// checked recording, revisions kept across restarts, the publication queue, a manifest changed
// on disk.
#include <gtest/gtest.h>

#include <chrono>
#include <limits>
#include <set>

#include "../unit/temp_dir.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/io/text_file.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "coteach/sim/scripted_expert.hpp"
#include "dataset_keeper.hpp"

namespace coteach::ingest {
namespace {

namespace fs = std::filesystem;

class DatasetKeeperTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = sim::default_excavator();
    robot_file_ = tmp_.write("robot.yaml", io::robot_to_yaml(robot_));
    sim::SimOptions opts;
    opts.demos = 1;
    opts.cycles = 1;
    opts.seed = 5;
    demo_ = sim::simulate_truck_loading(robot_, opts).demos.front().demo;
  }
  DatasetOptions options(bool with_robot = true) const {
    return {dir(), "data", with_robot ? robot_file_ : fs::path(), dir() / "journal.jsonl"};
  }
  fs::path dir() const { return tmp_.path() / "data"; }
  wire::AssembledDemo recording(const std::string& id) const {
    return {"", "r1", id, true, "", demo_};
  }

  test::TempDir tmp_;
  RobotModel robot_;
  fs::path robot_file_;
  Demonstration demo_;
};

TEST_F(DatasetKeeperTest, ANewDatasetNeedsARobotAndHasNothingToServe) {
  EXPECT_THROW(DatasetKeeper k(options(false)), std::invalid_argument);
  DatasetKeeper k(options());
  EXPECT_TRUE(fs::exists(dir() / "robot.yaml"));  // the dataset's own copy
  EXPECT_EQ(k.revision(), 0u);
  EXPECT_EQ(k.data(), nullptr);
  EXPECT_FALSE(k.announceable());
  k.queue_all("announce");
  EXPECT_TRUE(k.queue().empty());
  EXPECT_FALSE(k.request("data", {}, "request s #1").has_value());
  // Another robot description than the dataset's copy is refused.
  RobotModel other = robot_;
  other.joints[0].max_velocity *= 2.0;
  const fs::path other_file = tmp_.write("other.yaml", io::robot_to_yaml(other));
  EXPECT_THROW(DatasetKeeper({dir(), "data", other_file, dir() / "journal.jsonl"}),
               std::invalid_argument);
}

TEST_F(DatasetKeeperTest, StoredRecordingsMakeRevisionsThatSurviveARestart) {
  {
    DatasetKeeper k(options());
    EXPECT_FALSE(k.store(recording("d1")).has_value());
    EXPECT_EQ(k.revision(), 1u);
    ASSERT_TRUE(k.announceable());
    ASSERT_EQ(k.queue().size(), 1u);
    EXPECT_EQ(k.queue().front().reason, "new revision");
    // The same demo id again never replaces the first file.
    EXPECT_FALSE(k.store(recording("d1")).has_value());
    EXPECT_EQ(k.revision(), 2u);
    EXPECT_TRUE(fs::exists(dir() / "r1_d1.csv"));
    EXPECT_TRUE(fs::exists(dir() / "r1_d1-1.csv"));
    ASSERT_EQ(k.listed().size(), 2u);
    EXPECT_EQ(k.listed()[1].file, "r1_d1-1.csv");
    EXPECT_EQ(k.listed()[1].samples, demo_.size());
    EXPECT_EQ(k.counters().at("recordings_stored"), 2u);
    EXPECT_EQ(k.counters().at("samples_stored"), 2 * demo_.size());
  }
  DatasetKeeper again(options(false));  // the robot now comes from the dataset
  EXPECT_EQ(again.revision(), 2u);      // the journal knows this demo list
  EXPECT_EQ(again.listed().size(), 2u);
}

TEST_F(DatasetKeeperTest, RecordingsTheDatasetsReadersWouldRejectAreRefused) {
  DatasetKeeper k(options());
  wire::AssembledDemo torn = recording("torn");
  torn.complete = false;
  torn.problem = "END missing";
  const auto why = k.store(torn);
  ASSERT_TRUE(why.has_value());
  EXPECT_EQ(*why, "recording 'torn' of robot 'r1' rejected: END missing");
  wire::AssembledDemo nan = recording("nan");
  nan.demo.velocity(1, 0) = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(k.store(nan).has_value());
  EXPECT_EQ(k.counters().at("recordings_rejected"), 2u);
  // Nothing of them is left: no CSV, no candidate manifest, no manifest.
  std::set<std::string> left;
  for (const auto& e : fs::directory_iterator(dir())) left.insert(e.path().filename().string());
  EXPECT_EQ(left, (std::set<std::string>{"robot.yaml"}));  // the journal is written on use
  EXPECT_FALSE(fs::exists(dir() / "manifest.yaml"));
  EXPECT_FALSE(fs::exists(dir() / "r1_nan.csv"));
  EXPECT_EQ(k.revision(), 0u);
}

TEST_F(DatasetKeeperTest, RequestsQueueWhatIsAskedOnceAndPublicationIsJournaled) {
  DatasetKeeper k(options());
  ASSERT_FALSE(k.store(recording("a")).has_value());
  ASSERT_FALSE(k.store(recording("b")).has_value());
  k.queue_all("announce");
  ASSERT_EQ(k.queue().size(), 2u);
  const std::uint64_t first_serial = k.queue().front().serial;
  k.published(1.0);
  ASSERT_EQ(k.queue().size(), 1u);
  EXPECT_EQ(k.counters().at("demos_published"), 1u);
  EXPECT_EQ(k.counters().at("samples_published"), demo_.size());
  EXPECT_FALSE(k.request("other", {}, "request s #1").has_value());
  // "r1_b" is queued already; "r1_a" is queued again, as a new job.
  EXPECT_EQ(k.request("data", {"r1_a", "r1_b", "nope"}, "request s #2"), std::optional<std::size_t>(1));
  ASSERT_EQ(k.queue().size(), 2u);
  EXPECT_EQ(k.queue().back().reason, "request s #2");
  EXPECT_GT(k.queue().back().serial, first_serial);
  EXPECT_EQ(k.request("data", {}, "request s #3"), std::optional<std::size_t>(0));
  EXPECT_EQ(k.counters().at("requests"), 2u);
  k.published(2.0);
  k.published(3.0);
  EXPECT_TRUE(k.queue().empty());
  EXPECT_EQ(Journal(dir() / "journal.jsonl").published_count(), 3u);
}

TEST_F(DatasetKeeperTest, AManifestChangedOnDiskIsANewRevisionUnlessItCannotBeRead) {
  DatasetKeeper k(options());
  ASSERT_FALSE(k.store(recording("a")).has_value());
  ASSERT_FALSE(k.store(recording("b")).has_value());
  EXPECT_FALSE(k.reload_if_changed());  // unchanged
  const fs::path manifest = dir() / "manifest.yaml";
  const std::string text = io::read_text_file(manifest, io::InputKind::kManifest);
  auto touch = [&] {
    fs::last_write_time(manifest, fs::last_write_time(manifest) + std::chrono::seconds(1));
  };
  io::write_file_atomic(manifest, "not: [a manifest");
  touch();
  EXPECT_ANY_THROW(k.reload_if_changed());
  EXPECT_EQ(k.revision(), 2u);  // still serving revision 2
  // Back to a readable manifest with one demo less: a new revision, queued afresh.
  const std::string one = text.substr(0, text.find("r1_b"));
  io::write_file_atomic(manifest, one.substr(0, one.rfind('\n') + 1));
  touch();
  ASSERT_TRUE(k.reload_if_changed()) << one;
  EXPECT_EQ(k.revision(), 3u);
  EXPECT_EQ(k.listed().size(), 1u);
  ASSERT_EQ(k.queue().size(), 1u);
  EXPECT_EQ(k.queue().front().reason, "new revision");
}

}  // namespace
}  // namespace coteach::ingest
