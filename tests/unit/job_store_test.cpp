// crane::store::JobStore (the dispatcher's SQLite job store) and StoreWriter, on real files.

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "crane/dispatch/store_records.h"
#include "crane/store/job_store.h"
#include "crane/store/store_writer.h"

namespace crane::store {
namespace {

namespace fs = std::filesystem;
using dispatch::JobRequest;
using dispatch::JobState;
using dispatch::JobStatus;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;  // ns
constexpr std::int64_t kDay = 86'400'000'000'000;

JobRequest request(const std::string& id, const std::string& crane = "a") {
  JobRequest r;
  r.job_id = id;
  r.crane_id = crane;
  r.target_position_m = 0.5;
  r.cable_travel_m = 0.4;
  r.cable_drop_m = 0.4;
  r.submitter = "mes";
  return r;
}

std::string accept(const std::string& id, std::int64_t at, const std::string& crane = "a") {
  return dispatch::encode_accept(request(id, crane), at).value();
}

std::string final_record(const std::string& id, JobState state, std::int64_t finished, const std::string& crane = "a") {
  JobStatus st;
  st.job_id = id;
  st.crane_id = crane;
  st.state = state;
  st.reason_code = state == JobState::kFailed ? "tolerance" : "";
  st.submitted_ns = finished - 1'000'000'000;
  st.started_ns = finished - 500'000'000;
  st.finished_ns = finished;
  st.target_position_m = 0.5;
  st.plan = {true, 4.0, 0.05, 0.2, 4.25, 1.0, 3.0};
  st.outcome = {true, 0.5, 0.001, 0.02, 0.0005, 0.3, 400, 0.004};
  return dispatch::encode_final(request(id, crane), st).value();
}

class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("crane-store-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "jobs.sqlite").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<JobStore> open(Restored* restored = nullptr, std::size_t recent = 1000) {
    auto store = JobStore::open(path_, recent, restored);
    EXPECT_TRUE(store.ok()) << (store.ok() ? "" : store.error().message);
    return store.ok() ? std::move(store).value() : nullptr;
  }
  static void append(JobStore& store, const std::vector<std::string>& records) {
    std::vector<std::string_view> views(records.begin(), records.end());
    const auto error = store.append_all(views);
    ASSERT_FALSE(error.has_value()) << error->message;
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(JobStoreTest, ANewStoreIsAnSQLiteFileInWalModeWithTheSchema) {
  Restored restored;
  auto store = open(&restored);
  ASSERT_NE(store, nullptr);
  EXPECT_TRUE(restored.state.jobs.empty());
  EXPECT_TRUE(restored.state.latches.empty());
  EXPECT_EQ(restored.stored_jobs, 0u);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), "wal");
  sqlite3_finalize(s);
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT count(*) FROM jobs", -1, &s, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  sqlite3_finalize(s);
  sqlite3_close(db);
}

TEST_F(JobStoreTest, RestoreGivesLiveJobsLatchesAndTheNewestFinalsInArrivalOrder) {
  {
    auto store = open();
    ASSERT_NE(store, nullptr);
    append(*store, {accept("done", kT0), dispatch::encode_start("done", kT0 + 1).value(),
                    final_record("done", JobState::kSucceeded, kT0 + 2), accept("started", kT0 + 3),
                    dispatch::encode_start("started", kT0 + 4).value(), accept("queued", kT0 + 5),
                    final_record("rejected", JobState::kRejected, kT0 + 6),
                    dispatch::encode_emergency_stop("b", kT0 + 7, "operator").value()});
    append(*store, {dispatch::encode_emergency_stop("a", kT0 + 8, "x").value(),
                    dispatch::encode_reset("a", kT0 + 9).value()});
  }
  Restored restored;
  auto store = open(&restored);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(restored.stored_jobs, 4u);
  EXPECT_EQ(restored.live_jobs, 2u);
  EXPECT_EQ(restored.final_jobs, 2u);
  std::vector<std::string> kinds;
  for (const auto& l : restored.state.latches) kinds.push_back("estop:" + l.crane_id + ":" + l.by);
  for (const auto& j : restored.state.jobs) {
    kinds.push_back(j.final           ? "final:" + j.request.job_id
                    : j.started_ns != 0 ? "started:" + j.request.job_id
                                        : "accepted:" + j.request.job_id);
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"estop:b:operator", "final:done", "started:started", "accepted:queued",
                                             "final:rejected"}));
  EXPECT_EQ(restored.state.jobs[0].final->state, JobState::kSucceeded);
  EXPECT_EQ(restored.state.jobs[1].started_ns, kT0 + 4);
  EXPECT_EQ(restored.state.jobs[2].submitted_ns, kT0 + 5);
  EXPECT_EQ(restored.unreadable, 0u);
  // Only the newest finals come back when asked for fewer.
  store.reset();
  Restored fewer;
  auto again = open(&fewer, 1);
  ASSERT_NE(again, nullptr);
  EXPECT_EQ(fewer.final_jobs, 1u);
}

TEST_F(JobStoreTest, LookupAnswersWithTheFinalRecordOnly) {
  auto store = open();
  ASSERT_NE(store, nullptr);
  const std::string done = final_record("done", JobState::kFailed, kT0);
  append(*store, {accept("done", kT0 - 10), done, accept("live", kT0)});
  auto found = store->lookup("done");
  ASSERT_TRUE(found.ok());
  ASSERT_TRUE(found.value().has_value());
  EXPECT_EQ(found.value()->request.job_id, "done");
  ASSERT_TRUE(found.value()->final.has_value());
  EXPECT_EQ(found.value()->final->state, JobState::kFailed);
  EXPECT_FALSE(store->lookup("live").value().has_value());
  EXPECT_FALSE(store->lookup("never").value().has_value());
  // A final record never changes once written (a late duplicate cannot rewrite history).
  append(*store, {final_record("done", JobState::kSucceeded, kT0 + 5)});
  EXPECT_EQ(store->lookup("done").value()->final->state, JobState::kFailed);
}

TEST_F(JobStoreTest, UnreadableRowsAreSkippedAndCounted) {
  {
    auto store = open();
    ASSERT_NE(store, nullptr);
    append(*store, {accept("good", kT0), accept("edited", kT0 + 1), final_record("old", JobState::kFailed, kT0 + 2)});
  }
  {  // someone edits the file by hand
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "UPDATE jobs SET request = 'not json at all' WHERE job_id = 'edited'", nullptr, nullptr,
                           nullptr),
              SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "UPDATE jobs SET final = '{}' WHERE job_id = 'old'", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  Restored restored;
  auto store = open(&restored);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(restored.unreadable, 2u);
  EXPECT_NE(restored.unreadable_first.find("'edited'"), std::string::npos) << restored.unreadable_first;
  ASSERT_EQ(restored.state.jobs.size(), 1u);
  EXPECT_EQ(restored.state.jobs[0].request.job_id, "good");
  // The id of an unreadable final row is known: a lookup says the store cannot tell, never "new".
  EXPECT_FALSE(store->lookup("old").ok());
}

TEST_F(JobStoreTest, PurgeDeletesFinalJobsOlderThanTheHorizonAndNothingLive) {
  auto store = open();
  ASSERT_NE(store, nullptr);
  append(*store, {final_record("ancient", JobState::kSucceeded, kT0 - 100 * kDay),
                  final_record("recent", JobState::kSucceeded, kT0 - 1 * kDay), accept("live", kT0 - 200 * kDay)});
  const auto purged = store->purge(kT0 - 90 * kDay);
  ASSERT_TRUE(purged.ok());
  EXPECT_EQ(purged.value(), 1u);
  EXPECT_FALSE(store->lookup("ancient").value().has_value());
  EXPECT_TRUE(store->lookup("recent").value().has_value());
  const auto rows = JobStore::history(path_, {});
  ASSERT_TRUE(rows.ok());
  EXPECT_EQ(rows.value().size(), 2u) << "the live job stays, however old";
}

TEST_F(JobStoreTest, ACorruptStoreIsRefusedWithItsFileName) {
  {
    auto store = open();
    ASSERT_NE(store, nullptr);
    std::vector<std::string> records;
    for (int i = 0; i < 2000; ++i) records.push_back(final_record("j" + std::to_string(i), JobState::kSucceeded, kT0 + i));
    append(*store, records);
  }
  // Checkpointed into the main file by the close; now damage pages in its middle.
  const auto size = fs::file_size(path_);
  ASSERT_GT(size, 3 * 4096u);
  {
    std::fstream f(path_, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    const std::string garbage(8192, '\x5a');
    f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  const auto damaged = JobStore::open(path_, 1000, nullptr);
  ASSERT_FALSE(damaged.ok());
  EXPECT_NE(damaged.error().message.find(path_), std::string::npos) << damaged.error().message;
  EXPECT_NE(damaged.error().message.find("corrupt"), std::string::npos) << damaged.error().message;

  // Not a database at all, and an SQLite file of something else.
  const std::string text = (dir_ / "text.sqlite").string();
  std::ofstream(text) << "this is a log file, not a job store\n";
  const auto not_db = JobStore::open(text, 1000, nullptr);
  ASSERT_FALSE(not_db.ok());
  EXPECT_NE(not_db.error().message.find(text), std::string::npos) << not_db.error().message;
  const std::string other = (dir_ / "other.sqlite").string();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  const auto foreign = JobStore::open(other, 1000, nullptr);
  ASSERT_FALSE(foreign.ok());
  EXPECT_NE(foreign.error().message.find("without the job store's tables"), std::string::npos);
}

TEST_F(JobStoreTest, HistoryFiltersNewestFirstAndReadsWhileTheDispatcherWrites) {
  auto store = open();
  ASSERT_NE(store, nullptr);
  append(*store, {final_record("a1", JobState::kSucceeded, kT0 + 1 * kDay, "a"),
                  final_record("a2", JobState::kFailed, kT0 + 2 * kDay, "a"),
                  final_record("b1", JobState::kFailed, kT0 + 3 * kDay, "b"), accept("b2", kT0 + 4 * kDay, "b")});
  auto ids = [&](const HistoryQuery& q) {
    std::vector<std::string> out;
    auto rows = JobStore::history(path_, q);
    EXPECT_TRUE(rows.ok()) << (rows.ok() ? "" : rows.error().message);
    if (rows.ok()) {
      for (const auto& r : rows.value()) out.push_back(r.job_id);
    }
    return out;
  };
  EXPECT_EQ(ids({}), (std::vector<std::string>{"b2", "b1", "a2", "a1"}));
  EXPECT_EQ(ids({"failed", "", 0, 0, 100}), (std::vector<std::string>{"b1", "a2"}));
  EXPECT_EQ(ids({"FAILED", "a", 0, 0, 100}), (std::vector<std::string>{"a2"}));
  EXPECT_EQ(ids({"", "", kT0 + 2 * kDay - 2'000'000'000, kT0 + 4 * kDay - 2'000'000'000, 100}),
            (std::vector<std::string>{"b1", "a2"}));
  EXPECT_EQ(ids({"", "", 0, 0, 1}), (std::vector<std::string>{"b2"}));
  const auto rows = JobStore::history(path_, {"succeeded", "", 0, 0, 10});
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows.value().size(), 1u);
  EXPECT_TRUE(rows.value()[0].outcome);
  EXPECT_DOUBLE_EQ(rows.value()[0].residual_swing_rad, 0.0005);
  EXPECT_EQ(rows.value()[0].telemetry_samples, 400);
  EXPECT_FALSE(JobStore::history((dir_ / "missing.sqlite").string(), {}).ok());
}

TEST_F(JobStoreTest, TheWriterCommitsInOrderAndALookupSeesEveryEarlierAppend) {
  auto opened = JobStore::open(path_, 1000, nullptr);
  ASSERT_TRUE(opened.ok());
  std::mutex m;
  std::condition_variable cv;
  std::vector<Done> done;
  {
    StoreWriter writer(std::move(opened).value(), [&](const Done& d) {
      std::lock_guard lock(m);
      done.push_back(d);
      cv.notify_all();
    });
    for (int i = 0; i < 50; ++i) writer.submit(Op{Op::Kind::kAppend, accept("j" + std::to_string(i), kT0 + i)});
    writer.submit(Op{Op::Kind::kAppend, final_record("j7", JobState::kSucceeded, kT0 + 100)});
    writer.submit(Op{Op::Kind::kLookup, "j7"});
    writer.submit(Op{Op::Kind::kLookup, "j8"});
    writer.submit(Op{Op::Kind::kPurge, "", kT0 + 1000});
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10), [&] { return done.size() == 54; }));
  }
  for (std::size_t i = 0; i < done.size(); ++i) {
    EXPECT_EQ(done[i].seq, i + 1);
    EXPECT_FALSE(done[i].error.has_value()) << done[i].error->message;
  }
  EXPECT_EQ(done[51].job_id, "j7");
  EXPECT_TRUE(done[51].found.has_value());
  EXPECT_FALSE(done[52].found.has_value());
  EXPECT_EQ(done[53].purged, 1u);
}

TEST(JobStorePath, TheEnvironmentOverridesThePlantFile) {
  ::unsetenv("CRANE_JOB_STORE");
  EXPECT_EQ(resolve_job_store("/plant/jobs.sqlite"), "/plant/jobs.sqlite");
  ::setenv("CRANE_JOB_STORE", "/tmp/other.sqlite", 1);
  EXPECT_EQ(resolve_job_store("/plant/jobs.sqlite"), "/tmp/other.sqlite");
  ::setenv("CRANE_JOB_STORE", "none", 1);
  EXPECT_EQ(resolve_job_store("/plant/jobs.sqlite"), "");
  ::unsetenv("CRANE_JOB_STORE");
}

}  // namespace
}  // namespace crane::store
