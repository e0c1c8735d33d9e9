// Ingest's journal (services/ingest/journal.*): revisions survive restarts and a torn line; a
// corrupt entry names file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../unit/temp_dir.hpp"
#include "coteach/io/error.hpp"
#include "journal.hpp"

namespace coteach {
namespace {

TEST(IngestJournal, KeepsRevisionsAcrossRestartsAndSurvivesATornLine) {
  test::TempDir tmp;
  const auto path = tmp.path() / "journal.jsonl";
  const std::vector<ingest::JournalDemo> demos{{"a", "a.csv", 10, std::string(64, '1')},
                                               {"b", "b.csv", 12, std::string(64, '2')}};
  {
    ingest::Journal j(path);
    EXPECT_EQ(j.revision("data"), 0u);
    j.record_announcement("data", 1, demos, 1.0);
    j.record_publication("data", 1, "a", 10, "announce", 1.5);
    j.record_announcement("data", 2, {demos[0]}, 2.0);
  }
  {
    std::ofstream(path, std::ios::app) << R"({"event":"publish","dataset":"da)";  // killed here
  }
  ingest::Journal j(path);
  EXPECT_EQ(j.revision("data"), 2u);
  ASSERT_EQ(j.announced("data").size(), 1u);
  EXPECT_EQ(j.announced("data")[0], demos[0]);
  EXPECT_EQ(j.published_count(), 1u);
  // The torn line is cut off: the next entry starts on a line of its own and reads back.
  j.record_publication("data", 2, "a", 10, "request", 3.0);
  EXPECT_EQ(ingest::Journal(path).published_count(), 2u);
}

TEST(IngestJournal, ACorruptEntryNamesFileAndLine) {
  test::TempDir tmp;
  const auto path = tmp.write("journal.jsonl",
                              "{\"event\":\"announce\",\"dataset\":\"d\",\"revision\":1,"
                              "\"demos\":[]}\nnot json\n{\"event\":\"publish\"}\n");
  try {
    ingest::Journal j(path);
    FAIL() << "corrupt journal accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.file(), path.string());
  }
  tmp.write("journal.jsonl", "{\"event\":\"publish\",\"dataset\":\"d\"}\n");
  try {
    ingest::Journal j(path);
    FAIL() << "entry without revision accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.field(), "revision");
  }
}

}  // namespace
}  // namespace coteach
