// Dataset manifests: paths relative to the manifest, objects per demo in one order, and errors
// that point at the manifest line of the entry at fault.
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "coteach/io/error.hpp"
#include "coteach/io/manifest.hpp"

namespace {

namespace fs = std::filesystem;
using coteach::io::InputError;

const fs::path kExcavator = fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml";

// Every manifest test starts with the excavator description beside an empty data/ directory.
class TempDir : public coteach::test::TempDir {
 public:
  TempDir() {
    fs::create_directories(path() / "data");
    fs::copy_file(kExcavator, path() / "excavator.yaml");
  }
};

const std::string kCsv =
    "time,swing.pos,boom.pos,arm.pos,bucket.pos\n"
    "0.00,0.0,0.1,-1.0,0.0\n"
    "0.04,0.1,0.2,-1.1,0.1\n"
    "0.08,0.3,0.2,-1.3,0.3\n";

void write_demos(const TempDir& dir) {
  dir.write("data/demo_000.csv", kCsv);
  dir.write("data/demo_001.csv", kCsv);
}

InputError expect_error(const fs::path& manifest, int line, const std::string& field,
                        const std::string& message_part) {
  try {
    coteach::io::load_dataset(manifest);
    ADD_FAILURE() << "expected InputError for field '" << field << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(e.field(), field) << what;
    EXPECT_EQ(
        what.rfind(manifest.string() + ":" + std::to_string(line) + ": field '" + field + "': ", 0),
        0u)
        << what;
    EXPECT_NE(what.find(message_part), std::string::npos) << what;
    return e;
  }
  return InputError("", 0, "", "");
}

TEST(Manifest, LoadsDatasetWithRelativePathsAndObjectOrder) {
  TempDir dir;
  write_demos(dir);
  const fs::path manifest =
      dir.write("data/manifest.yaml",
                "# two demos\n"
                "robot: ../excavator.yaml\n"
                "demos:\n"
                "  - file: demo_000.csv\n"
                "    objects: {pile: [0.5, 0.0, 0.0], truck: [0.1, 0.45, 0.12]}\n"
                "  - file: demo_001.csv\n"
                "    objects:\n"
                "      truck: [0.2, -0.45, 0.12]\n"
                "      pile: [0.55, 0.05, 0.0]\n");
  const coteach::io::Dataset ds = coteach::io::load_dataset(manifest);
  EXPECT_EQ(ds.robot.name, "excavator-1-14");
  EXPECT_EQ(ds.manifest.robot_path, dir.path() / "data/../excavator.yaml");
  ASSERT_EQ(ds.demos.size(), 2u);
  EXPECT_EQ(ds.manifest.demos[0].line, 4);
  EXPECT_EQ(ds.manifest.demos[1].line, 6);
  EXPECT_EQ(ds.demos[0].name, "demo_000");
  EXPECT_EQ(ds.demos[1].name, "demo_001");
  EXPECT_EQ(ds.demos[1].size(), 3u);
  EXPECT_EQ(ds.object_names, (std::vector<std::string>{"pile", "truck"}));
  // The second demo lists truck first; it is stored in the first demo's order.
  ASSERT_EQ(ds.demos[1].objects.size(), 2u);
  EXPECT_EQ(ds.demos[1].objects[0].name, "pile");
  EXPECT_EQ(ds.demos[1].objects[0].position, Eigen::Vector3d(0.55, 0.05, 0.0));
  EXPECT_EQ(ds.demos[1].objects[1].name, "truck");
  EXPECT_EQ(ds.demos[1].objects[1].position, Eigen::Vector3d(0.2, -0.45, 0.12));
  EXPECT_EQ(ds.demos[0].objects[1].position, Eigen::Vector3d(0.1, 0.45, 0.12));
}

TEST(Manifest, AbsoluteRobotPath) {
  TempDir dir;
  write_demos(dir);
  const fs::path manifest = dir.write(
      "data/m.yaml", "robot: " + kExcavator.string() +
                         "\ndemos:\n  - {file: demo_000.csv, objects: {pile: [0.5, 0, 0]}}\n");
  const coteach::io::Dataset ds = coteach::io::load_dataset(manifest);
  EXPECT_EQ(ds.manifest.robot_path, kExcavator);
  EXPECT_EQ(ds.demos.size(), 1u);
}

TEST(Manifest, MissingCsvNamesManifestLineAndField) {
  TempDir dir;
  write_demos(dir);
  const fs::path manifest = dir.write("data/manifest.yaml",
                                      "robot: ../excavator.yaml\n"
                                      "demos:\n"
                                      "  - file: demo_000.csv\n"
                                      "    objects: {pile: [0.5, 0.0, 0.0]}\n"
                                      "  - file: demo_missing.csv\n"
                                      "    objects: {pile: [0.5, 0.0, 0.0]}\n");
  const InputError e = expect_error(manifest, 5, "demos[1].file", "does not exist");
  EXPECT_NE(std::string(e.what()).find("demo_missing.csv"), std::string::npos);
}

TEST(Manifest, MismatchedObjects) {
  TempDir dir;
  write_demos(dir);
  const fs::path manifest =
      dir.write("data/manifest.yaml",
                "robot: ../excavator.yaml\n"
                "demos:\n"
                "  - file: demo_000.csv\n"
                "    objects: {pile: [0.5, 0.0, 0.0], truck: [0, 0.4, 0.1]}\n"
                "  - file: demo_001.csv\n"
                "    objects: {pile: [0.5, 0.0, 0.0], trailer: [0, 0.4, 0]}\n");
  expect_error(manifest, 6, "demos[1].objects", "every demo must name the same objects");
  const fs::path fewer = dir.write("data/fewer.yaml",
                                   "robot: ../excavator.yaml\n"
                                   "demos:\n"
                                   "  - file: demo_000.csv\n"
                                   "    objects: {pile: [0.5, 0.0, 0.0], truck: [0, 0.4, 0.1]}\n"
                                   "  - file: demo_001.csv\n"
                                   "    objects:\n"
                                   "      pile: [0.5, 0.0, 0.0]\n");
  expect_error(fewer, 7, "demos[1].objects", "{pile}");
}

TEST(Manifest, BadEntries) {
  TempDir dir;
  write_demos(dir);
  const std::string head = "robot: ../excavator.yaml\ndemos:\n";
  expect_error(dir.write("data/a.yaml", "robot: ../excavator.yaml\ndemos: []\n"), 2, "demos",
               "at least one demo");
  expect_error(dir.write("data/b.yaml", head + "  - file: demo_000.csv\n    objects: {pile: "
                                               "[0.5, .nan, 0.0]}\n"),
               4, "demos[0].objects.pile[1]", "finite");
  expect_error(dir.write("data/c.yaml", head + "  - file: demo_000.csv\n    objects: {pile: "
                                               "[0.5, 0.0]}\n"),
               4, "demos[0].objects.pile", "3 numbers");
  expect_error(dir.write("data/d.yaml", head + "  - file: demo_000.csv\n    objects: {pile: "
                                               "[0.5, 0, 0]}\n    operator: anna\n"),
               5, "demos[0].operator", "unknown key");
  expect_error(dir.write("data/e.yaml", head + "  - file: demo_000.csv\n"), 3, "demos[0].objects",
               "missing");
  expect_error(dir.write("data/f.yaml",
                         "demos:\n  - {file: demo_000.csv, objects: {p: [0, 0, "
                         "0]}}\n"),
               1, "robot", "missing");
  expect_error(dir.write("data/g.yaml",
                         "robot: ../no_robot.yaml\ndemos:\n  - {file: "
                         "demo_000.csv, objects: {p: [0, 0, 0]}}\n"),
               1, "robot", "does not exist");
  expect_error(
      dir.write("data/h.yaml", head + "  - {file: demo_000.csv, objects: {p: [0, 0, 0]}}\n"
                                      "  - {file: ./demo_000.csv, objects: {p: [0, 0, 0]}}\n"),
      4, "demos[1].file", "same file as demos[0]");
  expect_error(dir.write("data/i.yaml", head + "  - {file: demo_000.csv, objects: {}}\n"), 3,
               "demos[0].objects", "at least one task object");
}

TEST(Manifest, CsvErrorsNameTheCsvFile) {
  TempDir dir;
  dir.write("data/demo_000.csv", kCsv + "0.08,0,0,0,0\n");
  const fs::path manifest =
      dir.write("data/m.yaml",
                "robot: ../excavator.yaml\ndemos:\n  - {file: demo_000.csv, objects: {p: "
                "[0, 0, 0]}}\n");
  try {
    coteach::io::load_dataset(manifest);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(fs::path(e.file()).filename(), "demo_000.csv");
    EXPECT_EQ(e.line(), 5);
    EXPECT_EQ(e.field(), "time");
  }
}

TEST(Manifest, MissingManifestFile) {
  try {
    coteach::io::load_manifest("/nonexistent/manifest.yaml");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/manifest.yaml");
  }
}

TEST(Manifest, WriterIsDeterministicAndReadsBack) {
  TempDir dir;
  write_demos(dir);
  std::vector<coteach::io::ManifestDemo> demos(2);
  demos[0].file = "demo_000.csv";
  demos[0].objects = {{"pile", Eigen::Vector3d(0.5, 0.0, 0.0)},
                      {"truck", Eigen::Vector3d(0.1, 0.45, 0.12)}};
  demos[1].file = "demo_001.csv";
  demos[1].objects = {{"pile", Eigen::Vector3d(0.5, -0.1, 0.0)},
                      {"truck", Eigen::Vector3d(1.0 / 3.0, 0.45, 0.12)}};
  const std::string text = coteach::io::manifest_to_yaml("../excavator.yaml", demos);
  EXPECT_EQ(text,
            "robot: \"../excavator.yaml\"\n"
            "demos:\n"
            "  - file: demo_000.csv\n"
            "    objects: {pile: [0.5, 0.0, 0.0], truck: [0.1, 0.45, 0.12]}\n"
            "  - file: demo_001.csv\n"
            "    objects: {pile: [0.5, -0.1, 0.0], truck: [0.3333333333333333, 0.45, 0.12]}\n");
  const fs::path manifest = dir.write("data/manifest.yaml", text);
  const coteach::io::Dataset ds = coteach::io::load_dataset(manifest);
  ASSERT_EQ(ds.demos.size(), 2u);
  EXPECT_EQ(ds.demos[1].objects[1].position.x(), 1.0 / 3.0);  // exact
  EXPECT_EQ(ds.manifest.demos[1].file, dir.path() / "data/demo_001.csv");
}

}  // namespace
