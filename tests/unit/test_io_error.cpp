// The error message format users see, and the hash that identifies robots and policies.
#include <gtest/gtest.h>

#include <string>

#include "coteach/io/error.hpp"
#include "coteach/io/hash.hpp"

namespace {

using coteach::io::InputError;

TEST(InputError, MessageNamesFileLineAndField) {
  const InputError e("robot.yaml", 12, "joints[2].max_velocity", "must be greater than 0");
  EXPECT_STREQ(e.what(), "robot.yaml:12: field 'joints[2].max_velocity': must be greater than 0");
  EXPECT_EQ(e.file(), "robot.yaml");
  EXPECT_EQ(e.line(), 12);
  EXPECT_EQ(e.field(), "joints[2].max_velocity");
  EXPECT_EQ(e.message(), "must be greater than 0");
}

TEST(InputError, EmptyPartsAreLeftOut) {
  EXPECT_STREQ(InputError("demo.csv", 0, "time", "only 2 samples").what(),
               "demo.csv: field 'time': only 2 samples");
  EXPECT_STREQ(InputError("demo.csv", 7, "", "5 fields").what(), "demo.csv:7: 5 fields");
  EXPECT_STREQ(InputError("demo.csv", 0, "", "cannot open file").what(),
               "demo.csv: cannot open file");
  EXPECT_STREQ(InputError("", 3, "x", "bad").what(), "line 3: field 'x': bad");
  EXPECT_STREQ(InputError("", 0, "", "bad").what(), "bad");
}

TEST(InputError, IsARuntimeError) {
  try {
    throw InputError("f", 1, "g", "m");
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "f:1: field 'g': m");
  }
}

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(coteach::io::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(coteach::io::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(coteach::io::sha256_hex(std::string("a\0b", 3)).size(), 64u);
  EXPECT_NE(coteach::io::sha256_hex(std::string("a\0b", 3)), coteach::io::sha256_hex("a"));
}

}  // namespace
