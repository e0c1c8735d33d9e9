// Atomic writes: readers never see a partial file, failures leave no temporary files behind, and
// write_file_new never replaces an existing file, even under concurrent writers.
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "coteach/io/atomic_file.hpp"

namespace {

namespace fs = std::filesystem;
using coteach::io::write_file_atomic;
using coteach::io::write_file_new;

using coteach::test::TempDir;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(AtomicFile, WritesAndReplacesWithoutLeftovers) {
  TempDir dir;
  const fs::path target = dir.path() / "model.yaml";
  write_file_atomic(target, "first\n");
  EXPECT_EQ(read(target), "first\n");
  write_file_atomic(target, "second, longer content\n");
  EXPECT_EQ(read(target), "second, longer content\n");
  write_file_atomic(target, "");
  EXPECT_EQ(read(target), "");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"model.yaml"});
}

TEST(AtomicFile, RelativePathInCurrentDirectory) {
  TempDir dir;
  const fs::path old = fs::current_path();
  fs::current_path(dir.path());
  write_file_atomic("plain.txt", "x");
  fs::current_path(old);
  EXPECT_EQ(read(dir.path() / "plain.txt"), "x");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"plain.txt"});
}

TEST(AtomicFile, MissingDirectoryFailsNamingThePath) {
  TempDir dir;
  const fs::path target = dir.path() / "no_such_dir" / "out.csv";
  try {
    write_file_atomic(target, "data");
    ADD_FAILURE() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicFile, TargetIsADirectory) {
  TempDir dir;
  fs::create_directory(dir.path() / "taken");
  EXPECT_THROW(write_file_atomic(dir.path() / "taken", "data"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(dir.path() / "taken"));
  EXPECT_EQ(dir.entries(), std::set<std::string>{"taken"});  // temporary file removed
}

TEST(AtomicFile, FailedWriteKeepsTheOldFile) {
  TempDir dir;
  const fs::path target = dir.path() / "policy.yaml";
  write_file_atomic(target, "old complete content\n");
  // A file size limit makes write() fail part way, like a full disk.
  struct rlimit old_limit {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old_limit;
  small.rlim_cur = 1000;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  bool threw = false;
  try {
    write_file_atomic(target, std::string(100000, 'x'));
  } catch (const std::runtime_error& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(threw);
  EXPECT_EQ(read(target), "old complete content\n");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"policy.yaml"});
}

TEST(AtomicFile, UnwritableDirectory) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores directory permissions";
  TempDir dir;
  const fs::path target = dir.path() / "out.txt";
  write_file_atomic(target, "kept");
  fs::permissions(dir.path(), fs::perms::owner_read | fs::perms::owner_exec);
  EXPECT_THROW(write_file_atomic(target, "new"), std::runtime_error);
  fs::permissions(dir.path(), fs::perms::owner_all, fs::perm_options::add);
  EXPECT_EQ(read(target), "kept");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"out.txt"});
}

TEST(AtomicFile, ConcurrentWritersLeaveOneCompleteVersion) {
  TempDir dir;
  const fs::path target = dir.path() / "shared.txt";
  std::vector<std::string> payloads;
  for (int i = 0; i < 8; ++i)
    payloads.push_back(std::string(20000 + i, static_cast<char>('a' + i)));
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&, i] {
      for (int k = 0; k < 10; ++k) write_file_atomic(target, payloads[static_cast<std::size_t>(i)]);
    });
  }
  for (auto& t : threads) t.join();
  const std::string content = read(target);
  bool complete = false;
  for (const auto& p : payloads) complete = complete || content == p;
  EXPECT_TRUE(complete);
  EXPECT_EQ(dir.entries(), std::set<std::string>{"shared.txt"});
}

TEST(AtomicFile, WriteNewRefusesToOverwrite) {
  TempDir dir;
  const fs::path target = dir.path() / "model-0001.yaml";
  write_file_new(target, "original");
  EXPECT_EQ(read(target), "original");
  try {
    write_file_new(target, "replacement");
    ADD_FAILURE() << "expected FileExistsError";
  } catch (const coteach::io::FileExistsError& e) {
    EXPECT_NE(std::string(e.what()).find(target.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("already exists"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read(target), "original");
  EXPECT_EQ(dir.entries(), std::set<std::string>{"model-0001.yaml"});
  EXPECT_THROW(write_file_new(dir.path() / "missing" / "x", "x"), std::runtime_error);
}

TEST(AtomicFile, WriteNewHasExactlyOneWinner) {
  TempDir dir;
  const fs::path target = dir.path() / "model.yaml";
  std::atomic<int> winners{0};
  std::atomic<int> losers{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&, i] {
      try {
        write_file_new(target, "writer " + std::to_string(i));
        ++winners;
      } catch (const coteach::io::FileExistsError&) {
        ++losers;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(winners.load(), 1);
  EXPECT_EQ(losers.load(), 7);
  EXPECT_EQ(read(target).rfind("writer ", 0), 0u);
  EXPECT_EQ(dir.entries(), std::set<std::string>{"model.yaml"});
}

}  // namespace
