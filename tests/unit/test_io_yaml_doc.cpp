// The YAML document tree the readers use (common/io/src/yaml_doc.*, built from libyaml events):
// kinds, 1-based lines, YAML's null scalars, and the refusals the readers rely on.
#include <gtest/gtest.h>

#include <string>

#include "coteach/io/error.hpp"
#include "yaml_doc.hpp"

using coteach::io::InputError;
using coteach::io::detail::load_yaml;
using coteach::io::detail::YamlNode;
using Kind = YamlNode::Kind;

namespace {

YamlNode load(const std::string& text, std::size_t depth = 64) {
  return load_yaml(text, "t.yaml", depth);
}

// The error load_yaml gives for `text`, checked to name the file.
InputError error_of(const std::string& text, std::size_t depth = 64) {
  try {
    load(text, depth);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.yaml");
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return InputError("", 0, "", "");
}

TEST(YamlDoc, KindsLinesAndOrder) {
  const YamlNode root = load("a: 1\nb:\n  - x\n  - [1, 2.5]\nc: {d: e}\n");
  ASSERT_EQ(root.kind, Kind::kMap);
  EXPECT_EQ(root.line, 1);
  ASSERT_EQ(root.size(), 3u);
  EXPECT_EQ(root.children[0].scalar, "a");
  EXPECT_EQ(root.children[1].scalar, "1");
  EXPECT_EQ(root.children[2].scalar, "b");
  const YamlNode& b = root.children[3];
  ASSERT_EQ(b.kind, Kind::kSequence);
  EXPECT_EQ(b.line, 3);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.children[0].scalar, "x");
  EXPECT_EQ(b.children[1].kind, Kind::kSequence);
  EXPECT_EQ(b.children[1].line, 4);
  EXPECT_EQ(b.children[1].children[1].scalar, "2.5");
  const YamlNode& c = root.children[5];
  ASSERT_EQ(c.kind, Kind::kMap);
  EXPECT_EQ(c.line, 5);
  EXPECT_EQ(c.children[1].scalar, "e");
}

TEST(YamlDoc, PlainNullsAreNullQuotedOnesAreText) {
  const YamlNode root =
      load("a: ~\nb: null\nc:\nd: NULL\ne: \"null\"\nf: 'Null'\ng: !!str null\nh: \"a\\tb\"\n");
  ASSERT_EQ(root.size(), 8u);
  for (int i : {0, 1, 2, 3}) {
    SCOPED_TRACE(root.children[2 * i].scalar);
    EXPECT_EQ(root.children[2 * i + 1].kind, Kind::kNull);
  }
  EXPECT_EQ(root.children[9].kind, Kind::kScalar);
  EXPECT_EQ(root.children[9].scalar, "null");
  EXPECT_EQ(root.children[11].scalar, "Null");
  EXPECT_EQ(root.children[13].kind, Kind::kScalar);
  EXPECT_EQ(root.children[15].scalar, "a\tb");
}

TEST(YamlDoc, EmptyStreamGivesANullRoot) {
  EXPECT_EQ(load("").kind, Kind::kNull);
  EXPECT_EQ(load("# only a comment\n").kind, Kind::kNull);
  EXPECT_EQ(load("---\n").kind, Kind::kNull);
}

TEST(YamlDoc, AnchorsAliasesAndDeepNestingAreRefusedAtTheirLine) {
  InputError e = error_of("x: 1\ny: &anchor 2\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(std::string(e.what()).find("anchors (&name) are not supported"), std::string::npos);
  e = error_of("x: 1\n\ny: *other\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("aliases (*name) are not supported"), std::string::npos);
  // Three levels pass a limit of three; the fourth opening is named.
  EXPECT_NO_THROW(load("a:\n  b:\n    - 1\n", 3));
  e = error_of("a:\n  b:\n    - [1]\n", 3);
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("nested more than 3 levels"), std::string::npos);
}

TEST(YamlDoc, SyntaxErrorsNameTheirLine) {
  InputError e = error_of("a: 1\nb: [1, 2\nc: 3\n");
  EXPECT_GE(e.line(), 2);
  EXPECT_LE(e.line(), 4);
  EXPECT_NE(std::string(e.what()).find("YAML syntax error"), std::string::npos);
  e = error_of("a: 1\n  b: 2\n");
  EXPECT_EQ(e.line(), 2);
}

TEST(YamlDoc, FirstDocumentIsKeptLaterOnesAreChecked) {
  const YamlNode root = load("a: 1\n---\nb: 2\n");
  ASSERT_EQ(root.kind, Kind::kMap);
  ASSERT_EQ(root.size(), 1u);
  EXPECT_EQ(root.children[0].scalar, "a");
  EXPECT_EQ(error_of("a: 1\n---\nb: &x 2\n").line(), 3);
}

}  // namespace
