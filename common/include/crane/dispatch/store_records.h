#pragma once
// What the dispatcher core keeps in its job store (crane/store/job_store.h).
//
// Out of the core: records, one JSON object per record, "e" the event, in StoreAppend effects.
// The store applies them to its rows and keeps the accept and final records as they are (the
// `request` and `final` columns):
//
//   {"e":"accept","request":{...},"submitted_ns":N}     a job was queued
//   {"e":"start","job_id":"...","started_ns":N}          a plan is about to be handed over
//   {"e":"final","request":{...},"state":S,...}          a job reached a final state
//   {"e":"estop","crane_id":"...","ns":N,"by":"..."}    a crane's emergency-stop latch was set
//   {"e":"reset","crane_id":"...","ns":N}                it was released
//
// Numbers that are not finite (a rejected request's NaN target) are stored as the strings "nan",
// "inf", "-inf" (JSON has no such numbers). Encoding never throws: text that is not valid UTF-8
// is replaced (U+FFFD) and an encoder failure is an Error. Decoding never throws: a record that
// is not JSON, lacks a field, has a field of the wrong type or an id that is not clean text is
// an Error with code "bad_record".

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "crane/dispatch/types.h"
#include "crane/util/expected.h"

namespace crane::dispatch {

struct StoreRecord {
  enum class Kind { kAccept, kStart, kFinal, kEmergencyStop, kReset };
  Kind kind = Kind::kAccept;
  JobRequest request;       ///< kAccept, kFinal
  JobStatus status;         ///< kFinal: the final status (state, reasons, times, plan, outcome)
  std::string job_id;       ///< kStart
  std::string crane_id;     ///< kEmergencyStop, kReset
  std::string by;           ///< kEmergencyStop
  std::int64_t ns = 0;      ///< kAccept: submitted; kStart: started; kEmergencyStop / kReset: when
};

Expected<std::string> encode_accept(const JobRequest& request, std::int64_t submitted_ns);
Expected<std::string> encode_start(const std::string& job_id, std::int64_t started_ns);
Expected<std::string> encode_final(const JobRequest& request, const JobStatus& status);
Expected<std::string> encode_emergency_stop(const std::string& crane_id, std::int64_t ns, const std::string& by);
Expected<std::string> encode_reset(const std::string& crane_id, std::int64_t ns);

Expected<StoreRecord> decode_record(std::string_view payload);

/// Into the core: what the store holds, typed (DispatcherCore::restore at start-up, on_lookup).
struct StoredJob {
  JobRequest request;
  std::int64_t submitted_ns = 0;
  std::int64_t started_ns = 0;    ///< 0: no start record (the plan was never handed over)
  std::optional<JobStatus> final; ///< the final status, once the job ended
};
/// A crane's emergency-stop latch as stored.
struct StoredLatch {
  std::string crane_id;
  std::int64_t since_ns = 0;
  std::string by;
};
/// What a restarted dispatcher gets back: the live jobs and the newest final ones in arrival
/// order, the latches set.
struct StoredState {
  std::vector<StoredJob> jobs;
  std::vector<StoredLatch> latches;
};

}  // namespace crane::dispatch
