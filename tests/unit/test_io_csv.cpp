// Demonstration CSV: optional columns, computed velocities and poses, comments and extra columns,
// every error naming file, line and column, and parsing speed on long recordings.
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "coteach/io/demo_csv.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace {

namespace fs = std::filesystem;
using coteach::Demonstration;
using coteach::RobotModel;
using coteach::io::InputError;

const RobotModel& excavator() {
  static const RobotModel robot =
      coteach::io::load_robot(fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml");
  return robot;
}

using coteach::test::TempDir;

Demonstration parse(const std::string& text, const std::string& name = "demo_007.csv") {
  std::istringstream in(text);
  return coteach::io::parse_demo_csv(in, name, excavator());
}

const std::string kHeader = "time,swing.pos,boom.pos,arm.pos,bucket.pos\n";
const std::string kRows =
    "0.00,0.0,0.1,-1.0,0.0\n"
    "0.04,0.1,0.2,-1.1,0.1\n"
    "0.08,0.3,0.2,-1.3,0.3\n"
    "0.13,0.6,0.1,-1.4,0.2\n";

void expect_error(const std::string& text, int line, const std::string& field,
                  const std::string& message_part) {
  SCOPED_TRACE(text);
  try {
    parse(text, "bad_demo.csv");
    ADD_FAILURE() << "expected InputError for field '" << field << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), "bad_demo.csv");
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(e.field(), field) << what;
    const std::string location =
        line > 0 ? "bad_demo.csv:" + std::to_string(line) + ": " : std::string("bad_demo.csv: ");
    EXPECT_EQ(what.rfind(location, 0), 0u) << what;
    if (!field.empty()) {
      EXPECT_NE(what.find("field '" + field + "'"), std::string::npos) << what;
    }
    EXPECT_NE(what.find(message_part), std::string::npos) << what;
  }
}

TEST(DemoCsv, PositionsOnlyComputesVelocitiesAndPoses) {
  const Demonstration d = parse(kHeader + kRows);
  EXPECT_EQ(d.name, "demo_007");
  ASSERT_EQ(d.size(), 4u);
  EXPECT_EQ(d.time[3], 0.13);
  ASSERT_EQ(d.position.rows(), 4);
  ASSERT_EQ(d.position.cols(), 4);
  EXPECT_EQ(d.position(2, 2), -1.3);
  const Eigen::MatrixXd v = coteach::central_differences(d.time, d.position);
  EXPECT_EQ(d.velocity, v);
  // Spot check the central difference itself: swing at sample 1 = (0.3 - 0.0) / 0.08.
  EXPECT_NEAR(d.velocity(1, 0), 0.3 / 0.08, 1e-12);
  EXPECT_NEAR(d.velocity(0, 0), 0.1 / 0.04, 1e-12);  // one-sided at the start
  EXPECT_EQ(d.pose, coteach::poses_from_positions(excavator(), d.position));
  EXPECT_TRUE(d.objects.empty());
}

TEST(DemoCsv, GivenVelocitiesAndPosesAreKept) {
  const std::string text =
      "time,swing.pos,boom.pos,arm.pos,bucket.pos,swing.vel,boom.vel,arm.vel,bucket.vel,"
      "ee.x,ee.y,ee.z,ee.pitch\n"
      "0,0,0,-1,0,1,2,3,4,0.5,0.1,0.2,-0.3\n"
      "1,0,0,-1,0,5,6,7,8,0.6,0.1,0.2,-0.3\n"
      "2,0,0,-1,0,9,10,11,12,0.7,0.1,0.2,-0.4\n";
  const Demonstration d = parse(text);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.velocity(1, 2), 7.0);
  EXPECT_EQ(d.velocity(2, 3), 12.0);
  EXPECT_EQ(d.pose(2, 0), 0.7);
  EXPECT_EQ(d.pose(2, 3), -0.4);
}

TEST(DemoCsv, CommentsBlankLinesExtraColumnsAndColumnOrderAreHandled) {
  const std::string text =
      "# recorded 2024-05-01, operator A\n"
      "\n"
      " bucket.pos , operator , time ,arm.pos,boom.pos,swing.pos,notes\r\n"
      "0.0,anna,0.00,-1.0,0.1,0.0,start\r\n"
      "# pause\n"
      "0.1,anna,0.04,-1.1,0.2,0.1,\r\n"
      "\n"
      "+0.3,anna,0.08, -1.3 ,0.2,0.3,x\n";
  const Demonstration d = parse(text);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.time[2], 0.08);
  EXPECT_EQ(d.position(2, 0), 0.3);   // swing
  EXPECT_EQ(d.position(2, 2), -1.3);  // arm
  EXPECT_EQ(d.position(2, 3), 0.3);   // bucket
}

TEST(DemoCsv, MissingAndPartialColumns) {
  expect_error(
      "time,swing.pos,boom.pos,bucket.pos\n"
      "0,0,0,0\n",
      1, "arm.pos", "missing required column");
  expect_error("# comment\n# another\nswing.pos,boom.pos,arm.pos,bucket.pos\n0,0,0,0\n", 3, "time",
               "missing required column");
  expect_error("time,swing.pos,boom.pos,arm.pos,bucket.pos,swing.vel,boom.vel,bucket.vel\n", 1,
               "arm.vel", "all or none");
  expect_error("time,swing.pos,boom.pos,arm.pos,bucket.pos,ee.x,ee.y,ee.pitch\n", 1, "ee.z",
               "all or none");
  expect_error("time,swing.pos,boom.pos,arm.pos,bucket.pos,time\n", 1, "time", "duplicate column");
  expect_error("# only a comment\n\n", 0, "", "no header");
}

TEST(DemoCsv, BadRows) {
  expect_error(kHeader + "0.00,0.0,0.1,-1.0,0.0\n0.04,0.1,0.2,-1.1\n", 3, "bucket.pos",
               "4 fields, but the header has 5");
  expect_error(kHeader + "0.00,0.0,0.1,-1.0,0.0,7\n", 2, "", "6 fields, but the header has 5");
  expect_error(kHeader + "# c\n0.00,0.0,0.1,-1.0,0.0\n0.04,0.1,abc,-1.1,0.1\n", 4, "boom.pos",
               "'abc' is not a number");
  expect_error(kHeader + "0.00,0.0,0.1,-1.0,0.0\n0.04,0.1,0.2,1.5e,0.1\n", 3, "arm.pos",
               "not a number");
  expect_error(kHeader + "0.00,0.0,0.1,-1.0,0.0\n0.04,0.1,,-1.1,0.1\n", 3, "boom.pos",
               "empty field");
  expect_error(kHeader + "0.00,nan,0.1,-1.0,0.0\n", 2, "swing.pos", "not finite");
  expect_error(kHeader + "0.00,0.0,0.1,-inf,0.0\n", 2, "arm.pos", "not finite");
  expect_error(kHeader + "0.00,0.0,0.1,1e999,0.0\n", 2, "arm.pos", "out of range");
}

TEST(DemoCsv, TimeMustIncreaseAndThreeSamplesAreNeeded) {
  expect_error(kHeader + "0.00,0,0,-1,0\n0.04,0,0,-1,0\n\n0.04,0,0,-1,0\n", 5, "time",
               "strictly increasing");
  expect_error(kHeader + "0.00,0,0,-1,0\n0.04,0,0,-1,0\n0.02,0,0,-1,0\n", 4, "time",
               "not greater than");
  expect_error(kHeader + "0.00,0,0,-1,0\n0.04,0,0,-1,0\n", 0, "time", "at least 3");
  expect_error(kHeader, 0, "time", "only 0 samples");
}

TEST(DemoCsv, WriteThenLoadRoundTripsWithNineDigits) {
  TempDir dir;
  Demonstration d = parse(kHeader + kRows);
  d.position(1, 1) = 0.123456789012345;
  const fs::path file = dir.path() / "round_trip.csv";
  coteach::io::write_demo_csv(file, d, excavator());
  const Demonstration back = coteach::io::load_demo_csv(file, excavator());
  EXPECT_EQ(back.name, "round_trip");
  ASSERT_EQ(back.size(), d.size());
  EXPECT_NEAR(back.position(1, 1), 0.123456789, 1e-15);
  for (Eigen::Index i = 0; i < d.position.rows(); ++i) {
    for (Eigen::Index j = 0; j < 4; ++j) {
      EXPECT_NEAR(back.velocity(i, j), d.velocity(i, j), 1e-8 * (1 + std::abs(d.velocity(i, j))));
      EXPECT_NEAR(back.pose(i, j), d.pose(i, j), 1e-8);
    }
  }
  // Deterministic bytes: writing the loaded copy gives the same file.
  std::ifstream a(file);
  std::stringstream first;
  first << a.rdbuf();
  EXPECT_EQ(first.str().substr(0, first.str().find('\n')),
            "time,swing.pos,boom.pos,arm.pos,bucket.pos,swing.vel,boom.vel,arm.vel,bucket.vel,"
            "ee.x,ee.y,ee.z,ee.pitch");
  const fs::path again = dir.path() / "again.csv";
  coteach::io::write_demo_csv(again, back, excavator());
  std::ifstream b(again);
  std::stringstream second;
  second << b.rdbuf();
  EXPECT_EQ(first.str(), second.str());
  // Only the two targets: no temporary files left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 2);
}

TEST(DemoCsv, WriteRejectsMismatchedMatrices) {
  TempDir dir;
  Demonstration d = parse(kHeader + kRows);
  d.velocity.resize(0, 0);
  EXPECT_THROW(coteach::io::write_demo_csv(dir.path() / "x.csv", d, excavator()),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.path() / "x.csv"));
}

TEST(DemoCsv, LoadNamesTheFile) {
  try {
    coteach::io::load_demo_csv("/nonexistent/dir/demo_1.csv", excavator());
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/demo_1.csv"), std::string::npos);
  }
}

// Speed is measured by bench_core (BM_SegmentFromCsv), not here.
TEST(DemoCsv, ParsesALongRecordingExactly) {
  TempDir dir;
  const fs::path file = dir.path() / "long.csv";
  {
    std::string text =
        "time,swing.pos,boom.pos,arm.pos,bucket.pos,swing.vel,boom.vel,arm.vel,"
        "bucket.vel\n";
    text.reserve(20'000'000);
    char line[256];
    for (int i = 0; i < 200'000; ++i) {
      const double t = 0.04 * i;
      const int n = std::snprintf(
          line, sizeof(line), "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", t, std::sin(t),
          0.5 * std::cos(t), -1.0 + 0.1 * std::sin(2 * t), 0.2 * std::cos(3 * t), std::cos(t),
          -0.5 * std::sin(t), 0.2 * std::cos(2 * t), -0.6 * std::sin(3 * t));
      text.append(line, static_cast<std::size_t>(n));
    }
    std::ofstream out(file, std::ios::binary);
    out << text;
  }
  const Demonstration d = coteach::io::load_demo_csv(file, excavator());
  ASSERT_EQ(d.size(), 200'000u);
  EXPECT_NEAR(d.velocity(150'000, 0), std::cos(0.04 * 150'000), 1e-8);
  EXPECT_NEAR(d.position(199'999, 3), 0.2 * std::cos(3 * 0.04 * 199'999), 1e-8);
  EXPECT_DOUBLE_EQ(d.time[123'456], std::stod("4938.24"));
}

}  // namespace
