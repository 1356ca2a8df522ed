#pragma once
// Job-store operations on a thread of their own, so that the dispatcher's event loop (which also
// sends the 10 Hz heartbeat and every status) never waits for the disk.
//
// In:  submit(op) from any thread: an append of one record, a lookup of a job id, or a purge of
//      old final jobs; returns the op's sequence number (1, 2, ...).
// Out: on_done(Done) once the op has been performed (appends are committed when it is called),
//      on the writer thread, in submission order. Consecutive appends waiting together are
//      committed in one transaction (group commit). A lookup sees every append submitted before
//      it. The queue of waiting ops is unbounded (it holds what the dispatcher emitted during a
//      disk stall: a few records per job). The destructor performs every op already submitted,
//      then joins the thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "crane/store/job_store.h"
#include "crane/util/expected.h"

namespace crane::store {

struct Op {
  enum class Kind { kAppend, kLookup, kPurge };
  Kind kind = Kind::kAppend;
  std::string text;               ///< kAppend: the record; kLookup: the job id
  std::int64_t before_ns = 0;     ///< kPurge: final jobs that finished before this go
};

struct Done {
  std::uint64_t seq = 0;
  Op::Kind kind = Op::Kind::kAppend;
  std::optional<Error> error;
  std::string job_id;                ///< kLookup
  std::optional<dispatch::StoredJob> found;  ///< kLookup: the job, when it is final
  std::size_t purged = 0;            ///< kPurge
  std::uint64_t size_bytes = 0;      ///< the store's size after the op
};

class StoreWriter {
 public:
  StoreWriter(std::unique_ptr<Backend> store, std::function<void(const Done&)> on_done);
  ~StoreWriter();
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  std::uint64_t submit(Op op);

 private:
  void run();

  std::unique_ptr<Backend> store_;
  std::function<void(const Done&)> on_done_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::pair<std::uint64_t, Op>> pending_;
  std::uint64_t next_seq_ = 1;
  bool stopping_ = false;
  std::thread thread_;  // last: starts after everything it uses
};

}  // namespace crane::store
