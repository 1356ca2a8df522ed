// The dispatcher's job-store records (crane/dispatch/store_records.h): what the core encodes,
// the store decodes, never throwing on anything a file may hold.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "crane/dispatch/store_records.h"

namespace crane::dispatch {
namespace {

JobRequest request(const std::string& id, double target = 0.5) {
  JobRequest r;
  r.job_id = id;
  r.crane_id = "a";
  r.target_position_m = target;
  r.cable_travel_m = 0.4;
  r.cable_drop_m = 0.4;
  r.submitter = "test";
  return r;
}

TEST(StoreRecords, RoundTripIncludingNonFiniteNumbers) {
  JobRequest r = request("rt", std::numeric_limits<double>::infinity());
  r.alpha_s_per_rad = std::numeric_limits<double>::quiet_NaN();
  JobStatus st;
  st.state = JobState::kCancelled;
  st.reason_code = "emergency_stop";
  st.reason_text = "é stop";
  st.outcome = {true, 0.4, 0.1, 0.02, 0.01, 0.3, 42, 0.004};
  st.plan = {true, 4.0, 0.05, 0.2, 4.25, 1.0, 3.0};
  const auto encoded = encode_final(r, st);
  ASSERT_TRUE(encoded.ok());
  const auto decoded = decode_record(encoded.value());
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  EXPECT_EQ(decoded->kind, StoreRecord::Kind::kFinal);
  EXPECT_TRUE(std::isinf(decoded->request.target_position_m));
  EXPECT_TRUE(std::isnan(decoded->request.alpha_s_per_rad));
  EXPECT_EQ(decoded->status.reason_text, "é stop");
  EXPECT_EQ(decoded->status.outcome.telemetry_samples, 42u);
  EXPECT_EQ(decoded->status.plan.tf2_s, 3.0);
}

TEST(StoreRecords, EncodingAndDecodingNeverThrow) {
  JobRequest r = request(std::string("\xff\xc3", 2));
  r.submitter = std::string("\x80\x00\x01", 3);
  EXPECT_TRUE(encode_accept(r, 1).ok());  // invalid UTF-8 replaced, not thrown on
  for (const char* bad : {"", "{", "[]", "null", R"({"e":"final"})", R"({"e":"start","job_id":7})",
                                R"({"e":"accept","request":{"job_id":"x\u0001"},"submitted_ns":1})",
                                R"({"e":"final","request":{},"state":99})", R"({"e":"estop","crane_id":""})",
                                "\xff\xfe",
                                // integers beyond their type: JSON reads the first as a float
                                R"({"e":"start","job_id":"j","started_ns":1700000000000009999999999999999999})",
                                R"({"e":"start","job_id":"j","started_ns":1.5e300})",
                                R"({"e":"reset","crane_id":"c","ns":18446744073709551615})"}) {
    const auto d = decode_record(bad);
    EXPECT_FALSE(d.ok()) << bad;
    if (!d.ok()) {
      EXPECT_EQ(d.error().code, "bad_record");
    }
  }
}

}  // namespace
}  // namespace crane::dispatch
