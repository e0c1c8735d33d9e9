// Writing simulated datasets, and reading them back with the io loaders.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "coteach/io/demo_csv.hpp"
#include "coteach/io/manifest.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/dataset_writer.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "sim_fixtures.hpp"

namespace coteach::sim {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) out.push_back(line);
  return out;
}

class SimDatasetWriter : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(COTEACH_BINARY_DIR) / "test_output" / "sim_dataset_writer" / info->name();
    fs::remove_all(dir_);
  }
  fs::path dir_;
};

SimulatedDataset small_dataset() {
  SimOptions o;
  o.demos = 2;
  o.cycles = 2;
  return simulate_truck_loading(default_excavator(), o);
}

TEST_F(SimDatasetWriter, WritesAllFilesIntoANewDirectory) {
  const SimulatedDataset ds = small_dataset();
  const fs::path out = dir_ / "nested" / "data";
  write_dataset(out, ds, "../robot.yaml");
  for (const char* f : {"demo_000.csv", "demo_001.csv", "demo_000.labels.csv",
                        "demo_001.labels.csv", "manifest.yaml", "ground_truth.yaml"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  }
  // No temporary files left behind.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 6u);

  const auto csv = lines_of(read_text(out / "demo_000.csv"));
  ASSERT_EQ(csv.size(), ds.demos[0].demo.size() + 1);
  EXPECT_EQ(csv[0],
            "time,swing.pos,boom.pos,arm.pos,bucket.pos,swing.vel,boom.vel,arm.vel,bucket.vel,"
            "ee.x,ee.y,ee.z,ee.pitch");

  const auto labels = lines_of(read_text(out / "demo_001.labels.csv"));
  ASSERT_EQ(labels.size(), ds.demos[1].demo.size() + 1);
  EXPECT_EQ(labels[0], "time,primitive,phase");
  EXPECT_EQ(labels[1], "0,2222,lower_pile");
  for (std::size_t i = 0; i < ds.demos[1].demo.size(); i += 97) {
    const SimulatedDemo& sd = ds.demos[1];
    std::stringstream expected;
    char t[32];
    std::snprintf(t, sizeof t, "%.9g", sd.demo.time[i]);
    expected << t << "," << primitive_to_string(sd.true_primitive[i], 4) << ","
             << ds.phase_names[static_cast<std::size_t>(sd.phase[i])];
    EXPECT_EQ(labels[i + 1], expected.str());
  }

  const std::string gt = read_text(out / "ground_truth.yaml");
  EXPECT_NE(gt.find("phases: [\"lower_pile\", \"reach\", \"dig\", \"lift\", \"swing_to_truck\", "
                    "\"lower_truck\", \"dump\", \"raise\", \"swing_to_pile\"]"),
            std::string::npos);
  EXPECT_NE(gt.find("objects: [\"pile\", \"truck\"]"), std::string::npos);
  EXPECT_NE(gt.find("  - object: \"truck\"\n    phase: \"dump\"\n    mean: ["), std::string::npos);
  EXPECT_NE(gt.find("    count: 4\n"), std::string::npos);

  const std::string manifest = read_text(out / "manifest.yaml");
  EXPECT_EQ(manifest.rfind("robot: ", 0), 0u);
  EXPECT_NE(manifest.find("demo_001.csv"), std::string::npos);
}

TEST_F(SimDatasetWriter, ByteIdenticalForIdenticalDatasets) {
  write_dataset(dir_ / "a", small_dataset(), "robot.yaml");
  write_dataset(dir_ / "b", small_dataset(), "robot.yaml");
  for (const char* f :
       {"demo_000.csv", "demo_001.labels.csv", "manifest.yaml", "ground_truth.yaml"}) {
    EXPECT_EQ(read_text(dir_ / "a" / f), read_text(dir_ / "b" / f)) << f;
  }
  // Rewriting into an existing directory replaces the files.
  SimOptions o;
  o.demos = 2;
  o.cycles = 2;
  o.seed = 8;
  write_dataset(dir_ / "a", simulate_truck_loading(default_excavator(), o), "robot.yaml");
  EXPECT_NE(read_text(dir_ / "a" / "demo_000.csv"), read_text(dir_ / "b" / "demo_000.csv"));
}

TEST_F(SimDatasetWriter, LoadsBackThroughTheManifest) {
  const RobotModel robot = default_excavator();
  const SimulatedDataset ds = small_dataset();
  fs::create_directories(dir_);
  { std::ofstream(dir_ / "robot.yaml") << io::robot_to_yaml(robot); }
  write_dataset(dir_ / "data", ds, "../robot.yaml");
  const io::Dataset loaded = io::load_dataset(dir_ / "data" / "manifest.yaml");
  EXPECT_EQ(io::robot_hash(loaded.robot), io::robot_hash(robot));
  EXPECT_EQ(loaded.object_names, (std::vector<std::string>{"pile", "truck"}));
  ASSERT_EQ(loaded.demos.size(), ds.demos.size());
  for (std::size_t i = 0; i < ds.demos.size(); ++i) {
    const Demonstration& a = ds.demos[i].demo;
    const Demonstration& b = loaded.demos[i];
    ASSERT_EQ(b.size(), a.size());
    // 9 significant digits.
    EXPECT_LT((a.position - b.position).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((a.velocity - b.velocity).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((a.pose - b.pose).cwiseAbs().maxCoeff(), 1e-8);
    for (std::size_t k = 0; k < a.size(); ++k) ASSERT_NEAR(a.time[k], b.time[k], 1e-9);
    ASSERT_EQ(b.objects.size(), 2u);
    for (std::size_t o = 0; o < 2; ++o) {
      EXPECT_EQ(b.objects[o].name, a.objects[o].name);
      EXPECT_LT((b.objects[o].position - a.objects[o].position).norm(), 1e-12);
    }
  }
}

TEST_F(SimDatasetWriter, GenericDatasetsToo) {
  const RobotModel robot = test::six_joint_robot();
  GenericOptions o;
  o.demos = 1;
  o.cycles = 2;
  write_dataset(dir_, simulate_generic(robot, o), "six.yaml");
  const auto csv = lines_of(read_text(dir_ / "demo_000.csv"));
  EXPECT_EQ(csv[0].substr(0, 22), "time,j1.pos,j2.pos,j3.");
  const auto labels = lines_of(read_text(dir_ / "demo_000.labels.csv"));
  EXPECT_EQ(labels[1], "0,222222,leave_a");
}

// The robot built in code is the shipped default robot description.
TEST(SimDefaultRobot, MatchesTheConfigFile) {
  const fs::path file = fs::path(COTEACH_SOURCE_DIR) / "config" / "robots" / "excavator.yaml";
  const RobotModel loaded = io::load_robot(file);
  EXPECT_EQ(io::robot_to_yaml(loaded), io::robot_to_yaml(default_excavator()));
  // And the simulator treats both alike.
  SimOptions o;
  o.demos = 1;
  o.cycles = 1;
  EXPECT_EQ(simulate_truck_loading(loaded, o).demos[0].demo.position,
            simulate_truck_loading(default_excavator(), o).demos[0].demo.position);
}

}  // namespace
}  // namespace coteach::sim
