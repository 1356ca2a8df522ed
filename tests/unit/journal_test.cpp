// The dispatcher's job journal: durable appends, replay, torn and corrupt tails.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "crane/journal/journal.h"

namespace crane::journal {
namespace {

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("crane-journal-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "jobs.journal").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  void append_raw(const std::string& bytes) {
    std::ofstream out(path_, std::ios::binary | std::ios::app);
    out << bytes;
  }

  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(JournalTest, MissingFileIsAnEmptyJournal) {
  auto r = replay(path_);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->records.empty());
  EXPECT_TRUE(r->warnings.empty());
}

TEST_F(JournalTest, RecordsSurviveReopening) {
  {
    auto j = Journal::open(path_);
    ASSERT_TRUE(j.ok()) << j.error().message;
    EXPECT_FALSE(j.value().append("first"));
    EXPECT_FALSE(j.value().append(std::string("with\0nul", 8)));
    EXPECT_FALSE(j.value().append(""));
  }
  Replay replayed;
  auto j = Journal::open(path_, &replayed);
  ASSERT_TRUE(j.ok());
  ASSERT_EQ(replayed.records.size(), 3u);
  EXPECT_EQ(replayed.records[0], "first");
  EXPECT_EQ(replayed.records[1], std::string("with\0nul", 8));
  EXPECT_EQ(replayed.records[2], "");
  EXPECT_TRUE(replayed.warnings.empty());
}

TEST_F(JournalTest, TornLastRecordIsSkippedWithAWarningAndCutOff) {
  {
    auto j = Journal::open(path_);
    ASSERT_TRUE(j.ok());
    EXPECT_FALSE(j.value().append("complete"));
  }
  const std::string torn = frame("this record was cut by a crash");
  append_raw(torn.substr(0, torn.size() - 5));
  Replay replayed;
  auto j = Journal::open(path_, &replayed);
  ASSERT_TRUE(j.ok());
  ASSERT_EQ(replayed.records.size(), 1u);
  ASSERT_EQ(replayed.warnings.size(), 1u);
  EXPECT_NE(replayed.warnings[0].find("truncated record"), std::string::npos) << replayed.warnings[0];
  // New records go after the last good one, not after the garbage.
  EXPECT_FALSE(j.value().append("after restart"));
  auto again = replay(path_);
  ASSERT_EQ(again->records.size(), 2u);
  EXPECT_EQ(again->records[1], "after restart");
  EXPECT_TRUE(again->warnings.empty());
}

TEST_F(JournalTest, CorruptRecordIsDetectedByItsChecksum) {
  {
    auto j = Journal::open(path_);
    ASSERT_TRUE(j.ok());
    EXPECT_FALSE(j.value().append("good"));
    EXPECT_FALSE(j.value().append("flipped"));
  }
  std::fstream f(path_, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(-2, std::ios::end);
  f.put('X');
  f.close();
  auto r = replay(path_);
  ASSERT_EQ(r->records.size(), 1u);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("checksum mismatch"), std::string::npos);
}

TEST_F(JournalTest, GarbageAndHugeLengthsNeverCrash) {
  append_raw(std::string("CJR1\xff\xff\xff\x7f", 8) + "abcd");
  auto r = replay(path_);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->records.empty());
  EXPECT_EQ(r->warnings.size(), 1u);
  append_raw("random bytes that are not a journal at all");
  EXPECT_TRUE(replay(path_).ok());
}

TEST_F(JournalTest, RewriteReplacesTheContentAtomically) {
  auto j = Journal::open(path_);
  ASSERT_TRUE(j.ok());
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(j.value().append("old " + std::to_string(i)));
  EXPECT_FALSE(j.value().rewrite({"compacted a", "compacted b"}));
  EXPECT_FALSE(j.value().append("new"));
  auto r = replay(path_);
  ASSERT_EQ(r->records.size(), 3u);
  EXPECT_EQ(r->records[0], "compacted a");
  EXPECT_EQ(r->records[2], "new");
  EXPECT_FALSE(std::filesystem::exists(path_ + ".tmp"));
}

TEST(Crc32, KnownValue) { EXPECT_EQ(crc32("123456789"), 0xCBF43926u); }

}  // namespace
}  // namespace crane::journal
