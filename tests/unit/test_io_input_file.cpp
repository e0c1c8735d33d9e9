// The input layer: only regular files are read (a FIFO or a device never blocks), each kind of
// file within its size limit, outputs that are inputs of the run are refused, messages stay
// bounded, YAML aliases and deep nesting are refused before a document is built.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "coteach/io/atomic_file.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/error.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/sim/excavator_sim.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using coteach::io::InputError;
using coteach::io::InputKind;
using coteach::test::TempDir;

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string error_of(const fs::path& p, InputKind kind) {
  try {
    coteach::io::read_input_file(p, kind);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(InputFile, FifoIsRefusedAtOnceWithoutBlocking) {
  TempDir dir;
  const fs::path fifo = dir.path() / "config.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  const std::string e = error_of(fifo, InputKind::kConfig);  // nobody writes: open would block
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  EXPECT_NE(e.find("config.yaml: is a FIFO"), std::string::npos) << e;
}

TEST(InputFile, DirectoriesAndDevicesAreRefused) {
  TempDir dir;
  EXPECT_NE(error_of(dir.path(), InputKind::kPolicy).find("is a directory"), std::string::npos);
  EXPECT_NE(error_of("/dev/zero", InputKind::kPolicy).find("is a character device"),
            std::string::npos);
  EXPECT_NE(error_of(dir.path() / "missing", InputKind::kPolicy).find("does not exist"),
            std::string::npos);
}

TEST(InputFile, SizeLimitPerKindNamesTheLimit) {
  TempDir dir;
  const fs::path f = dir.path() / "p.yaml";
  write(f, std::string(2048, 'x'));
  coteach::io::set_input_limits("policy=1K");
  const std::string e = error_of(f, InputKind::kPolicy);
  EXPECT_NE(e.find("2048 bytes, more than the limit of 1 KiB for policy files"), std::string::npos)
      << e;
  EXPECT_EQ(error_of(f, InputKind::kConfig), "");  // another kind, another limit
  coteach::io::set_input_limits("policy=4M");
  EXPECT_EQ(error_of(f, InputKind::kPolicy), "");
}

TEST(InputFile, MalformedLimitSettingIsBadInput) {
  EXPECT_THROW(coteach::io::set_input_limits("policy=0"), InputError);
  EXPECT_THROW(coteach::io::set_input_limits("policy"), InputError);
  EXPECT_THROW(coteach::io::set_input_limits("nosuch=1M"), InputError);
  EXPECT_EQ(coteach::io::input_limits().max_bytes[static_cast<int>(InputKind::kPolicy)],
            4u * 1024 * 1024);  // unchanged by the failed settings
}

TEST(InputFile, OutputThatIsAnInputIsRefusedHardLinksIncluded) {
  TempDir dir;
  const fs::path in = dir.path() / "manifest.yaml";
  write(in, "robot: r.yaml\n");
  coteach::io::read_input_file(in, InputKind::kManifest);
  const fs::path link = dir.path() / "link.yaml";
  fs::create_hard_link(in, link);
  const fs::path sym = dir.path() / "sym.yaml";
  fs::create_symlink(in, sym);
  for (const fs::path& out : {in, link, sym}) {
    try {
      coteach::io::refuse_overwriting_input(out, "--out");
      ADD_FAILURE() << out << " was not refused";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--out");
      EXPECT_NE(e.message().find("is the input file"), std::string::npos) << e.what();
    }
  }
  const fs::path other = dir.path() / "other.yaml";
  write(other, "x\n");
  EXPECT_NO_THROW(coteach::io::refuse_overwriting_input(other, "--out"));
  EXPECT_NO_THROW(coteach::io::refuse_overwriting_input(dir.path() / "new.yaml", "--out"));
  EXPECT_THROW(coteach::io::refuse_overwriting_input(dir.path(), "--out"), InputError);
}

TEST(InputFile, CharacterDeviceOutputIsWrittenToAndStaysADevice) {
  TempDir dir;
  const fs::path dev = dir.path() / "null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    GTEST_SKIP() << "cannot create a character device here (needs root)";
  }
  coteach::io::write_file_atomic(dev, "discarded\n");
  struct stat st {};
  ASSERT_EQ(::lstat(dev.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST(InputFile, ExcerptCutsLongTextSaysHowLongAndKeepsUtf8Whole) {
  EXPECT_EQ(coteach::io::excerpt("short"), "short");
  const std::string cut = coteach::io::excerpt(std::string(100000, 'y'), 10);
  EXPECT_EQ(cut, "yyyyyyyyyy… (100000 bytes)");
  // "é" is two bytes: a cut after 1 byte backs up to before it.
  EXPECT_EQ(coteach::io::excerpt("\xC3\xA9\xC3\xA9", 1).substr(0, 3), "…");
  EXPECT_EQ(coteach::io::excerpt("a\nb"), "a\\x0Ab");
  const InputError e("f.csv", 1, std::string(1 << 20, 'c'), std::string(1 << 20, 'm'));
  EXPECT_LT(std::string(e.what()).size(), 2000u);
}

TEST(InputFile, YamlAliasesAndDeepNestingAreRefused) {
  EXPECT_THROW(coteach::io::check_yaml_shape("a: &x [1, 2]\nb: *x\n", "a.yaml"), InputError);
  EXPECT_THROW(coteach::io::check_yaml_shape(std::string(1000, '[') + std::string(1000, ']'),
                                             "d.yaml"),
               InputError);
  EXPECT_NO_THROW(coteach::io::check_yaml_shape("a: {b: [1, 2, {c: d}]}\n", "ok.yaml"));
  try {
    coteach::io::check_yaml_shape("x: 1\ny: &anchor 2\n", "l.yaml");
    ADD_FAILURE() << "an anchor was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
  }
}

TEST(InputFile, CsvWithByteOrderMarkAndLongLines) {
  const coteach::RobotModel robot = coteach::sim::default_excavator();
  std::string csv = "\xEF\xBB\xBFtime";
  for (const auto& j : robot.joints) csv += "," + j.name + ".pos";
  csv += "\n";
  for (int i = 0; i < 4; ++i) {
    csv += std::to_string(i * 0.04);
    for (std::size_t j = 0; j < robot.dof(); ++j) csv += ",0.1";
    csv += "\n";
  }
  std::istringstream in(csv);
  EXPECT_EQ(coteach::io::parse_demo_csv(in, "bom.csv", robot).size(), 4u);
  std::istringstream long_line("time," + std::string(100000, 'x') + "\n");
  try {
    coteach::io::parse_demo_csv(long_line, "long.csv", robot);
    ADD_FAILURE() << "a 100 KB line was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(e.message().find("byte offset 0"), std::string::npos) << e.what();
  }
}

}  // namespace
