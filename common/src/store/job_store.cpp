#include "crane/store/job_store.h"

#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "crane/dispatch/store_records.h"
#include "crane/util/text.h"

namespace crane::store {
namespace {

constexpr const char* kSchemaVersion = "1";

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS jobs(
  id INTEGER PRIMARY KEY,
  job_id TEXT NOT NULL UNIQUE,
  crane_id TEXT NOT NULL,
  submitter TEXT NOT NULL DEFAULT '',
  state TEXT NOT NULL,
  reason_code TEXT NOT NULL DEFAULT '',
  reason_text TEXT NOT NULL DEFAULT '',
  target_position_m REAL,
  cable_travel_m REAL,
  cable_drop_m REAL,
  priority INTEGER NOT NULL DEFAULT 0,
  submitted_ns INTEGER,
  started_ns INTEGER,
  finished_ns INTEGER,
  plan_duration_s REAL,
  plan_peak_swing_rad REAL,
  final_position_m REAL,
  final_position_error_m REAL,
  max_swing_rad REAL,
  residual_swing_rad REAL,
  telemetry_samples INTEGER,
  request TEXT,
  final TEXT);
CREATE INDEX IF NOT EXISTS jobs_finished ON jobs(finished_ns);
CREATE INDEX IF NOT EXISTS jobs_submitted ON jobs(submitted_ns);
CREATE INDEX IF NOT EXISTS jobs_crane ON jobs(crane_id, submitted_ns);
CREATE INDEX IF NOT EXISTS jobs_state ON jobs(state, submitted_ns);
CREATE TABLE IF NOT EXISTS latches(crane_id TEXT PRIMARY KEY, since_ns INTEGER NOT NULL, set_by TEXT NOT NULL);
)sql";

Error store_error(const std::string& path, const std::string& what, sqlite3* db) {
  return Error{"job_store", "job store '" + path + "': " + what + (db ? std::string(": ") + sqlite3_errmsg(db) : "")};
}

/// A prepared statement, finalized on scope exit.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) { sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  bool ok() const { return stmt_ != nullptr; }
  sqlite3_stmt* get() const { return stmt_; }
  void text(int i, std::string_view s) {
    sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
  }
  void integer(int i, std::int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  /// NULL for 0 (a time not reached).
  void time(int i, std::int64_t ns) {
    if (ns == 0) {
      sqlite3_bind_null(stmt_, i);
    } else {
      sqlite3_bind_int64(stmt_, i, ns);
    }
  }
  /// NULL for a number that is not finite (SQLite has no NaN).
  void real(int i, double v) {
    if (std::isfinite(v)) {
      sqlite3_bind_double(stmt_, i, v);
    } else {
      sqlite3_bind_null(stmt_, i);
    }
  }
  int step() { return sqlite3_step(stmt_); }
  std::string column_text(int i) const {
    const auto* p = sqlite3_column_text(stmt_, i);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i)))
             : std::string();
  }
  std::int64_t column_int(int i) const { return sqlite3_column_int64(stmt_, i); }
  double column_real(int i) const { return sqlite3_column_double(stmt_, i); }
  bool column_null(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool exec(sqlite3* db, const char* sql) { return sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK; }

/// One row value from a single-column query, or "" (none / error).
std::string scalar(sqlite3* db, const char* sql) {
  Statement s(db, sql);
  if (!s.ok() || s.step() != SQLITE_ROW) return "";
  return s.column_text(0);
}

/// The file is an SQLite database with this store's schema (or empty / new), intact.
std::optional<Error> check_store(const std::string& path, sqlite3* db) {
  // Reading the schema is what first touches the file: "file is not a database" shows here.
  Statement tables(db, "SELECT name FROM sqlite_master WHERE type = 'table'");
  if (!tables.ok()) return store_error(path, "not an SQLite database, or corrupt", db);
  std::vector<std::string> names;
  int rc = SQLITE_ROW;
  while ((rc = tables.step()) == SQLITE_ROW) names.push_back(tables.column_text(0));
  if (rc != SQLITE_DONE) return store_error(path, "not an SQLite database, or corrupt", db);
  const std::string check = scalar(db, "PRAGMA quick_check");
  if (check != "ok") {
    return Error{"job_store", "job store '" + path + "': corrupt (PRAGMA quick_check: " +
                                  (check.empty() ? std::string(sqlite3_errmsg(db)) : check.substr(0, 200)) +
                                  "); move it aside to start with an empty store, or restore a backup"};
  }
  if (names.empty()) return std::nullopt;  // a new store
  const bool ours = std::count(names.begin(), names.end(), "meta") && std::count(names.begin(), names.end(), "jobs");
  if (!ours) return Error{"job_store", "job store '" + path + "': an SQLite file without the job store's tables"};
  const std::string version = scalar(db, "SELECT value FROM meta WHERE key = 'schema'");
  if (version != kSchemaVersion) {
    return Error{"job_store", "job store '" + path + "': schema version '" + version + "', this dispatcher reads '" +
                                  kSchemaVersion + "'"};
  }
  return std::nullopt;
}

/// Newest-first statement text of a history query.
std::string history_sql(const HistoryQuery& q) {
  std::string sql =
      "SELECT job_id, crane_id, submitter, state, reason_code, reason_text, target_position_m, submitted_ns, "
      "started_ns, finished_ns, plan_duration_s, final_position_m, final_position_error_m, max_swing_rad, "
      "residual_swing_rad, telemetry_samples FROM jobs WHERE 1";
  if (!q.state.empty()) sql += " AND state = ?1";
  if (!q.crane_id.empty()) sql += " AND crane_id = ?2";
  if (q.since_ns != 0) sql += " AND submitted_ns >= ?3";
  if (q.until_ns != 0) sql += " AND submitted_ns < ?4";
  return sql + " ORDER BY id DESC LIMIT ?5";
}

}  // namespace

namespace {

/// A final row's record as the core takes it back.
Expected<dispatch::StoredJob> stored_final(const std::string& record) {
  auto decoded = dispatch::decode_record(record);
  if (!decoded) return decoded.error();
  if (decoded->kind != dispatch::StoreRecord::Kind::kFinal) return Error{"bad_record", "not a final record"};
  dispatch::StoredJob job;
  job.request = decoded->request;
  job.submitted_ns = decoded->status.submitted_ns;
  job.started_ns = decoded->status.started_ns;
  job.final = decoded->status;
  return job;
}

}  // namespace

std::string resolve_job_store(const std::string& configured) {
  if (const char* env = std::getenv("CRANE_JOB_STORE"); env != nullptr && *env != '\0') {
    return std::string(env) == "none" ? std::string() : std::string(env);
  }
  return configured;
}

Expected<std::unique_ptr<JobStore>> JobStore::open(const std::string& path, std::size_t recent_finals,
                                                   Restored* restored) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                                 nullptr);
  std::unique_ptr<JobStore> store(new JobStore(path, db));  // closes db on every return below
  if (rc != SQLITE_OK) return store_error(path, "cannot open", db);
  sqlite3_busy_timeout(db, 5000);  // cranectl history reading at the same moment
  if (auto bad = check_store(path, db)) return *bad;
  // WAL: readers (cranectl history) never block the writer; FULL: a commit is on disk.
  if (lower(scalar(db, "PRAGMA journal_mode = WAL")) != "wal") return store_error(path, "cannot enable WAL mode", db);
  if (!exec(db, "PRAGMA synchronous = FULL") || !exec(db, "PRAGMA foreign_keys = OFF")) {
    return store_error(path, "cannot set synchronous = FULL", db);
  }
  if (!exec(db, "BEGIN IMMEDIATE") || !exec(db, kSchema)) return store_error(path, "cannot create the schema", db);
  {
    Statement meta(db, "INSERT OR IGNORE INTO meta(key, value) VALUES ('schema', ?1), ('created_ns', ?2)");
    meta.text(1, kSchemaVersion);
    meta.text(2, std::to_string(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch())
                                    .count()));
    if (!meta.ok() || meta.step() != SQLITE_DONE || !exec(db, "COMMIT")) {
      return store_error(path, "cannot create the schema", db);
    }
  }
  ::chmod(path.c_str(), 0640);  // job history is plant data, not for every local user

  if (restored != nullptr) {
    Restored r;
    r.stored_jobs = static_cast<std::size_t>(std::atoll(scalar(db, "SELECT count(*) FROM jobs").c_str()));
    {
      Statement latches(db, "SELECT crane_id, since_ns, set_by FROM latches ORDER BY crane_id");
      if (!latches.ok()) return store_error(path, "cannot read the latches", db);
      while (latches.step() == SQLITE_ROW) {
        r.state.latches.push_back({latches.column_text(0), latches.column_int(1), latches.column_text(2)});
      }
    }
    const auto unreadable = [&](const std::string& job_id, const std::string& why) {
      if (r.unreadable++ == 0) r.unreadable_first = "job '" + text::printable(job_id, 64) + "': " + why;
    };
    // Live jobs, and the newest final ones, in arrival order.
    std::map<std::int64_t, dispatch::StoredJob> by_id;
    {
      Statement live(db, "SELECT id, request, job_id, started_ns FROM jobs WHERE final IS NULL ORDER BY id");
      if (!live.ok()) return store_error(path, "cannot read the live jobs", db);
      int step = SQLITE_ROW;
      while ((step = live.step()) == SQLITE_ROW) {
        ++r.live_jobs;
        auto accept = dispatch::decode_record(live.column_text(1));
        if (!accept || accept->kind != dispatch::StoreRecord::Kind::kAccept) {
          unreadable(live.column_text(2), accept ? "not an accept record" : accept.error().message);
          continue;
        }
        dispatch::StoredJob job;
        job.request = accept->request;
        job.submitted_ns = accept->ns;
        if (!live.column_null(3)) job.started_ns = live.column_int(3);
        by_id[live.column_int(0)] = std::move(job);
      }
      if (step != SQLITE_DONE) return store_error(path, "cannot read the live jobs", db);
    }
    if (recent_finals > 0) {
      Statement finals(db, "SELECT id, final, job_id FROM jobs WHERE final IS NOT NULL ORDER BY id DESC LIMIT ?1");
      if (!finals.ok()) return store_error(path, "cannot read the final jobs", db);
      finals.integer(1, static_cast<std::int64_t>(recent_finals));
      int step = SQLITE_ROW;
      while ((step = finals.step()) == SQLITE_ROW) {
        ++r.final_jobs;
        auto job = stored_final(finals.column_text(1));
        if (!job) {
          unreadable(finals.column_text(2), job.error().message);
          continue;
        }
        by_id[finals.column_int(0)] = std::move(job).value();
      }
      if (step != SQLITE_DONE) return store_error(path, "cannot read the final jobs", db);
    }
    for (auto& [id, job] : by_id) r.state.jobs.push_back(std::move(job));
    *restored = std::move(r);
  }
  return store;
}

JobStore::~JobStore() { sqlite3_close_v2(db_); }

std::uint64_t JobStore::size_bytes() const {
  std::error_code ec;
  std::uint64_t total = 0;
  for (const char* suffix : {"", "-wal"}) {
    const auto n = std::filesystem::file_size(path_ + suffix, ec);
    if (!ec) total += n;
  }
  return total;
}

std::optional<Error> JobStore::append_all(const std::vector<std::string_view>& records) {
  if (!exec(db_, "BEGIN IMMEDIATE")) return store_error(path_, "cannot begin a transaction", db_);
  for (const auto& record : records) {
    if (auto error = apply(record)) {
      exec(db_, "ROLLBACK");
      return error;
    }
  }
  if (!exec(db_, "COMMIT")) {
    Error error = store_error(path_, "commit failed", db_);
    exec(db_, "ROLLBACK");
    return error;
  }
  return std::nullopt;
}

std::optional<Error> JobStore::apply(std::string_view payload) {
  using Kind = dispatch::StoreRecord::Kind;
  auto decoded = dispatch::decode_record(payload);
  // The core encodes what it appends: an undecodable record is a bug, not a disk problem.
  if (!decoded) return Error{"bad_record", "job store '" + path_ + "': " + decoded.error().message};
  const dispatch::StoreRecord& rec = decoded.value();
  auto done = [&](Statement& s) -> std::optional<Error> {
    if (!s.ok() || s.step() != SQLITE_DONE) return store_error(path_, "write failed", db_);
    return std::nullopt;
  };
  switch (rec.kind) {
    case Kind::kAccept: {
      Statement s(db_,
                  "INSERT INTO jobs(job_id, crane_id, submitter, state, target_position_m, cable_travel_m, "
                  "cable_drop_m, priority, submitted_ns, request) VALUES (?1, ?2, ?3, 'queued', ?4, ?5, ?6, ?7, ?8, ?9) "
                  "ON CONFLICT(job_id) DO NOTHING");
      s.text(1, rec.request.job_id);
      s.text(2, rec.request.crane_id);
      s.text(3, rec.request.submitter);
      s.real(4, rec.request.target_position_m);
      s.real(5, rec.request.cable_travel_m);
      s.real(6, rec.request.cable_drop_m);
      s.integer(7, rec.request.priority);
      s.time(8, rec.ns);
      s.text(9, payload);
      return done(s);
    }
    case Kind::kStart: {
      Statement s(db_, "UPDATE jobs SET state = 'executing', started_ns = ?2 WHERE job_id = ?1 AND final IS NULL");
      s.text(1, rec.job_id);
      s.time(2, rec.ns == 0 ? 1 : rec.ns);  // started, whatever the clock said
      return done(s);
    }
    case Kind::kFinal: {
      const dispatch::JobStatus& st = rec.status;
      const auto request = dispatch::encode_accept(rec.request, st.submitted_ns);
      Statement s(db_,
                  "INSERT INTO jobs(job_id, crane_id, submitter, state, reason_code, reason_text, target_position_m, "
                  "cable_travel_m, cable_drop_m, priority, submitted_ns, started_ns, finished_ns, plan_duration_s, "
                  "plan_peak_swing_rad, final_position_m, final_position_error_m, max_swing_rad, residual_swing_rad, "
                  "telemetry_samples, request, final) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, "
                  "?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22) "
                  "ON CONFLICT(job_id) DO UPDATE SET state = ?4, reason_code = ?5, reason_text = ?6, "
                  "started_ns = coalesce(?12, started_ns), finished_ns = ?13, plan_duration_s = ?14, "
                  "plan_peak_swing_rad = ?15, final_position_m = ?16, final_position_error_m = ?17, "
                  "max_swing_rad = ?18, residual_swing_rad = ?19, telemetry_samples = ?20, final = ?22 "
                  "WHERE final IS NULL");
      s.text(1, rec.request.job_id);
      s.text(2, rec.request.crane_id);
      s.text(3, rec.request.submitter);
      s.text(4, lower(dispatch::to_string(st.state)));
      s.text(5, st.reason_code);
      s.text(6, st.reason_text);
      s.real(7, rec.request.target_position_m);
      s.real(8, rec.request.cable_travel_m);
      s.real(9, rec.request.cable_drop_m);
      s.integer(10, rec.request.priority);
      s.time(11, st.submitted_ns);
      s.time(12, st.started_ns);
      s.time(13, st.finished_ns == 0 ? 1 : st.finished_ns);  // final rows always have a finish time
      if (st.plan.valid) {
        s.real(14, st.plan.duration_s);
        s.real(15, st.plan.peak_swing_rad);
      }
      if (st.outcome.valid) {
        s.real(16, st.outcome.final_position_m);
        s.real(17, st.outcome.final_position_error_m);
        s.real(18, st.outcome.max_swing_rad);
        s.real(19, st.outcome.residual_swing_rad);
        s.integer(20, st.outcome.telemetry_samples);
      }
      if (request) s.text(21, request.value());
      s.text(22, payload);
      return done(s);
    }
    case Kind::kEmergencyStop: {
      Statement s(db_, "INSERT OR REPLACE INTO latches(crane_id, since_ns, set_by) VALUES (?1, ?2, ?3)");
      s.text(1, rec.crane_id);
      s.integer(2, rec.ns);
      s.text(3, rec.by);
      return done(s);
    }
    case Kind::kReset: {
      Statement s(db_, "DELETE FROM latches WHERE crane_id = ?1");
      s.text(1, rec.crane_id);
      return done(s);
    }
  }
  return std::nullopt;
}

Expected<std::optional<dispatch::StoredJob>> JobStore::lookup(const std::string& job_id) {
  using Found = std::optional<dispatch::StoredJob>;
  Statement s(db_, "SELECT final FROM jobs WHERE job_id = ?1");
  if (!s.ok()) return store_error(path_, "lookup failed", db_);
  s.text(1, job_id);
  const int rc = s.step();
  if (rc == SQLITE_DONE) return Found();
  if (rc != SQLITE_ROW) return store_error(path_, "lookup failed", db_);
  if (s.column_null(0)) return Found();
  auto job = stored_final(s.column_text(0));
  if (!job) return Error{"job_store", "job store '" + path_ + "': job '" + job_id + "': " + job.error().message};
  if (job->request.job_id != job_id) {
    return Error{"job_store", "job store '" + path_ + "': the final record of job '" + job_id + "' names another job"};
  }
  return Found(std::move(job).value());
}

Expected<std::size_t> JobStore::purge(std::int64_t before_ns) {
  // In batches, so that a first purge of a large store does not hold the write lock for long.
  std::size_t total = 0;
  for (;;) {
    Statement s(db_,
                "DELETE FROM jobs WHERE id IN (SELECT id FROM jobs WHERE final IS NOT NULL AND finished_ns < ?1 "
                "LIMIT 5000)");
    if (!s.ok()) return store_error(path_, "purge failed", db_);
    s.integer(1, before_ns);
    if (s.step() != SQLITE_DONE) return store_error(path_, "purge failed", db_);
    const int n = sqlite3_changes(db_);
    total += static_cast<std::size_t>(n);
    if (n < 5000) break;
  }
  if (total > 0) exec(db_, "PRAGMA wal_checkpoint(PASSIVE)");
  return total;
}

Expected<std::vector<JobRow>> JobStore::history(const std::string& path, const HistoryQuery& query) {
  if (!std::filesystem::exists(path)) return Error{"job_store", "job store '" + path + "': no such file"};
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  std::unique_ptr<sqlite3, int (*)(sqlite3*)> closer(db, &sqlite3_close_v2);
  if (rc != SQLITE_OK) return store_error(path, "cannot open read-only", db);
  sqlite3_busy_timeout(db, 5000);
  if (auto bad = check_store(path, db)) return *bad;
  Statement s(db, history_sql(query).c_str());
  if (!s.ok()) return store_error(path, "query failed", db);
  if (!query.state.empty()) s.text(1, lower(query.state));
  if (!query.crane_id.empty()) s.text(2, query.crane_id);
  if (query.since_ns != 0) s.integer(3, query.since_ns);
  if (query.until_ns != 0) s.integer(4, query.until_ns);
  s.integer(5, query.limit);
  std::vector<JobRow> rows;
  int step = SQLITE_ROW;
  while ((step = s.step()) == SQLITE_ROW) {
    JobRow row;
    row.job_id = s.column_text(0);
    row.crane_id = s.column_text(1);
    row.submitter = s.column_text(2);
    row.state = s.column_text(3);
    row.reason_code = s.column_text(4);
    row.reason_text = s.column_text(5);
    row.target_position_m = s.column_real(6);
    row.submitted_ns = s.column_int(7);
    row.started_ns = s.column_int(8);
    row.finished_ns = s.column_int(9);
    row.plan_duration_s = s.column_real(10);
    row.outcome = !s.column_null(11);
    row.final_position_m = s.column_real(11);
    row.final_position_error_m = s.column_real(12);
    row.max_swing_rad = s.column_real(13);
    row.residual_swing_rad = s.column_real(14);
    row.telemetry_samples = s.column_int(15);
    rows.push_back(std::move(row));
  }
  if (step != SQLITE_DONE) return store_error(path, "query failed", db);
  return rows;
}

}  // namespace crane::store
