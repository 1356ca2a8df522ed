#pragma once
// The dispatcher's journal records: one JSON object per record, "e" the event. The framing and
// durability are crane::journal's; this is the payload.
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
#include <string>
#include <string_view>

#include "crane/dispatch/types.h"
#include "crane/util/expected.h"

namespace crane::dispatch {

struct JournalRecord {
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

Expected<JournalRecord> decode_record(std::string_view payload);

}  // namespace crane::dispatch
