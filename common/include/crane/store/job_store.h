#pragma once
// The dispatcher's job store: one SQLite file (dispatcher.job_store) with one row per job and
// the cranes' emergency-stop latches. `sqlite3 FILE` opens it; `cranectl history` queries it.
//
// Durability: WAL mode, synchronous=FULL. append_all() applies the dispatcher core's records
// (crane/dispatch/store_records.h: accept, start, final, estop, reset) in one transaction and
// returns once it is committed, so a job whose accept record was appended is on disk.
//
// Schema (version 1):
//   jobs(id INTEGER PRIMARY KEY          arrival order
//        job_id TEXT UNIQUE, crane_id, submitter, state ('queued' until started, 'executing',
//        then the final state), reason_code, reason_text, target_position_m, cable_travel_m,
//        cable_drop_m, priority, submitted_ns, started_ns, finished_ns (UNIX-epoch ns; NULL
//        while not reached), plan_duration_s, plan_peak_swing_rad, final_position_m,
//        final_position_error_m, max_swing_rad, residual_swing_rad, telemetry_samples,
//        request (the accept record, JSON), final (the final record, JSON; NULL while live))
//   latches(crane_id TEXT PRIMARY KEY, since_ns, set_by)
//   meta(key TEXT PRIMARY KEY, value)     'schema' = '1', 'created_ns'
// Indexes: jobs(finished_ns), jobs(submitted_ns), jobs(crane_id, submitted_ns),
// jobs(state, submitted_ns).
//
// Opening checks the file: one that is not an SQLite database, fails `PRAGMA quick_check`, or
// is an SQLite file without this schema is an Error naming the file (the dispatcher stops: it
// never starts silently empty).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "crane/dispatch/store_records.h"
#include "crane/util/expected.h"

struct sqlite3;

namespace crane::store {

/// What a restarted dispatcher needs (DispatcherCore::restore), and what the store found.
struct Restored {
  dispatch::StoredState state;   ///< live jobs and the newest final ones, in arrival order; latches
  std::size_t live_jobs = 0;     ///< jobs not final (queued again or failed dispatcher_restarted)
  std::size_t final_jobs = 0;    ///< recent final jobs restored into the cache (statuses re-sent)
  std::size_t stored_jobs = 0;   ///< every job row in the store
  /// Rows whose stored record cannot be read (hand-edited, or written by a newer dispatcher):
  /// skipped; `unreadable_first` says which and why.
  std::size_t unreadable = 0;
  std::string unreadable_first;
};

/// One job as `cranectl history` shows it.
struct JobRow {
  std::string job_id, crane_id, submitter, state, reason_code, reason_text;
  double target_position_m = 0.0;
  std::int64_t submitted_ns = 0, started_ns = 0, finished_ns = 0;  ///< 0: not reached
  double plan_duration_s = 0.0;
  bool outcome = false;  ///< the move's outcome was measured
  double final_position_m = 0.0, final_position_error_m = 0.0, max_swing_rad = 0.0, residual_swing_rad = 0.0;
  std::int64_t telemetry_samples = 0;
};

struct HistoryQuery {
  std::string state;           ///< "" = any; else a JobState word (queued, executing, succeeded, ...)
  std::string crane_id;        ///< "" = any
  std::int64_t since_ns = 0;   ///< submitted at or after (0: no bound)
  std::int64_t until_ns = 0;   ///< submitted before (0: no bound)
  int limit = 100;             ///< newest first, at most this many
};

/// What the store writer's thread drives (JobStore, or a test's slow fake).
class Backend {
 public:
  virtual ~Backend() = default;
  /// Applies the records in one transaction; returns once committed (durable).
  virtual std::optional<Error> append_all(const std::vector<std::string_view>& records) = 0;
  /// The final state of `job_id` (nullopt: unknown, or not final). A final row whose record
  /// cannot be read is an Error (the id is known: it must not run again).
  virtual Expected<std::optional<dispatch::StoredJob>> lookup(const std::string& job_id) = 0;
  /// Deletes final jobs that finished before `before_ns`; returns how many.
  virtual Expected<std::size_t> purge(std::int64_t before_ns) = 0;
  virtual std::uint64_t size_bytes() const = 0;
};

class JobStore : public Backend {
 public:
  /// Opens (creating when missing) the store at `path` for the dispatcher, and fills `restored`
  /// with the live jobs, the latches and the `recent_finals` newest final jobs.
  static Expected<std::unique_ptr<JobStore>> open(const std::string& path, std::size_t recent_finals,
                                                  Restored* restored);
  /// Reads jobs from the store at `path` read-only (safe while a dispatcher writes it).
  static Expected<std::vector<JobRow>> history(const std::string& path, const HistoryQuery& query);

  ~JobStore() override;
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  std::optional<Error> append_all(const std::vector<std::string_view>& records) override;
  Expected<std::optional<dispatch::StoredJob>> lookup(const std::string& job_id) override;
  Expected<std::size_t> purge(std::int64_t before_ns) override;
  std::uint64_t size_bytes() const override;

  const std::string& path() const { return path_; }

 private:
  JobStore(std::string path, sqlite3* db) : path_(std::move(path)), db_(db) {}
  std::optional<Error> apply(std::string_view record);
  std::string path_;
  sqlite3* db_ = nullptr;
};

/// The path of a plant's job store: $CRANE_JOB_STORE when set (a path, or "none"), else
/// `configured` (dispatcher.job_store as loaded: a path, or "" for none).
std::string resolve_job_store(const std::string& configured);

}  // namespace crane::store
