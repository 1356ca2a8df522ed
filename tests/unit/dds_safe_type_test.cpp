// dds::SafePubSubType: what Fast DDS deserialises off the wire never throws, never allocates
// beyond its payload, and a payload it refuses leaves a sample dds::validate() refuses.

#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "crane/dds/convert.h"
#include "crane/dds/safe_type.h"
#include "crane/dds/validate.h"

namespace crane::dds {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

template <typename PubSub>
SerializedPayload_t serialized(const typename PubSub::type& sample) {
  PubSub type;
  auto copy = sample;
  SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  EXPECT_TRUE(type.serialize(&copy, &payload));
  return payload;
}

SerializedPayload_t bytes(const std::vector<unsigned char>& data) {
  SerializedPayload_t payload(static_cast<std::uint32_t>(data.size()));
  std::memcpy(payload.data, data.data(), data.size());
  payload.length = static_cast<std::uint32_t>(data.size());
  return payload;
}

crane_dds::DispatcherStatus dispatcher_status(int stopped_cranes) {
  crane_dds::DispatcherStatus s;
  s.dispatcher_id("host-1");
  s.stamp_ns(wall_ns());
  s.beat(7);
  s.jobs_active(1);
  s.jobs_queued(2);
  for (int i = 0; i < stopped_cranes; ++i)
    s.emergency_stopped_cranes().push_back("crane-" + std::to_string(i));
  return s;
}

TEST(SafeType, ValidSamplesRoundTrip) {
  crane_dds::Telemetry t;
  t.crane_id("crane-1");
  t.sample_number(3);
  t.trolley_position_m(0.25);
  t.cable_length_m(0.4);
  t.braked(true);
  t.end_stop(-1);
  auto payload = serialized<crane_dds::TelemetryPubSubType>(t);
  SafePubSubType<crane_dds::TelemetryPubSubType> safe;
  crane_dds::Telemetry back;
  ASSERT_TRUE(safe.deserialize(&payload, &back));
  EXPECT_EQ(back, t);
}

TEST(SafeType, DispatcherStatusLayout) {
  // 64 stopped cranes (the bound) pass; the precheck reads the length where the generated code does.
  const auto full = dispatcher_status(64);
  auto payload = serialized<crane_dds::DispatcherStatusPubSubType>(full);
  SafePubSubType<crane_dds::DispatcherStatusPubSubType> safe;
  crane_dds::DispatcherStatus back;
  ASSERT_TRUE(safe.deserialize(&payload, &back));
  EXPECT_EQ(back, full);
  EXPECT_FALSE(validate(back));
  // 65 (written by a peer that ignores the bound) are refused before any is read.
  auto over = serialized<crane_dds::DispatcherStatusPubSubType>(dispatcher_status(65));
  EXPECT_FALSE(safe.deserialize(&over, &back));
  EXPECT_EQ(back, crane_dds::DispatcherStatus());
}

TEST(SafeType, AHugeSequenceLengthIsRefusedWithoutAllocating) {
  auto payload = serialized<crane_dds::DispatcherStatusPubSubType>(dispatcher_status(1));
  // The length of emergency_stopped_cranes is the 4 bytes before the first entry's length (8)
  // and "crane-0\0" (8): set it to 2^32 - 1. The generated code would resize to that.
  const std::size_t at = payload.length - 4 - 8 - 4;
  ASSERT_EQ(payload.data[at], 1);
  std::memset(payload.data + at, 0xff, 4);
  SafePubSubType<crane_dds::DispatcherStatusPubSubType> safe;
  crane_dds::DispatcherStatus back;
  EXPECT_FALSE(safe.deserialize(&payload, &back));
  EXPECT_TRUE(validate(back));  // the default sample is refused
}

TEST(SafeType, ABadBooleanIsRefusedNotThrown) {
  crane_dds::ActuatorCommand c;
  c.crane_id("crane-1");
  c.command_number(1);
  c.hoist_cable_m(0.4);
  c.brake(true);
  auto payload = serialized<crane_dds::ActuatorCommandPubSubType>(c);
  // The brake's byte: the one that differs from the same command without the brake.
  crane_dds::ActuatorCommand released = c;
  released.brake(false);
  const auto other = serialized<crane_dds::ActuatorCommandPubSubType>(released);
  ASSERT_EQ(other.length, payload.length);
  std::uint32_t at = 0;
  while (at < payload.length && payload.data[at] == other.data[at]) ++at;
  ASSERT_LT(at, payload.length);
  ASSERT_EQ(payload.data[at], 1);
  payload.data[at] = 2;
  crane_dds::ActuatorCommand back;
  {
    crane_dds::ActuatorCommandPubSubType generated;
    EXPECT_THROW(generated.deserialize(&payload, &back), eprosima::fastcdr::exception::Exception);
  }
  SafePubSubType<crane_dds::ActuatorCommandPubSubType> safe;
  EXPECT_FALSE(safe.deserialize(&payload, &back));
  EXPECT_EQ(back, crane_dds::ActuatorCommand());
  EXPECT_TRUE(validate(back));
}

TEST(SafeType, CutAndOversizePayloadsAreRefused) {
  crane_dds::JobRequest r;
  r.job_id("job-1");
  r.crane_id("crane-1");
  r.cable_travel_m(0.4);
  r.cable_drop_m(0.4);
  auto payload = serialized<crane_dds::JobRequestPubSubType>(r);
  SafePubSubType<crane_dds::JobRequestPubSubType> safe;
  crane_dds::JobRequest back;
  back.job_id("left-over");
  payload.length -= 3;  // cut short
  EXPECT_FALSE(safe.deserialize(&payload, &back));
  EXPECT_EQ(back, crane_dds::JobRequest());  // nothing half-filled is left behind
  // A 100 kB id: longer than any JobRequest can be, refused before it is read.
  std::vector<unsigned char> big = {0x00, 0x01, 0x00, 0x00};
  const std::uint32_t n = 100000;
  big.insert(big.end(), {static_cast<unsigned char>(n & 0xff), static_cast<unsigned char>((n >> 8) & 0xff),
                         static_cast<unsigned char>((n >> 16) & 0xff), 0});
  big.resize(big.size() + n, 'j');
  auto huge = bytes(big);
  EXPECT_FALSE(safe.deserialize(&huge, &back));
  EXPECT_FALSE(safe.deserialize(nullptr, &back));
}

TEST(SafeType, EveryTopicsDefaultSampleIsInvalid) {
  // What a refused payload leaves behind must never pass as a sample.
  EXPECT_TRUE(validate(crane_dds::JobRequest()));
  EXPECT_TRUE(validate(crane_dds::JobStatus()));
  EXPECT_TRUE(validate(crane_dds::StopCommand()));
  EXPECT_TRUE(validate(crane_dds::PlanRequest()));
  EXPECT_TRUE(validate(crane_dds::Plan()));
  EXPECT_TRUE(validate(crane_dds::Telemetry()));
  EXPECT_TRUE(validate(crane_dds::ActuatorCommand()));
  EXPECT_TRUE(validate(crane_dds::ControllerStatus()));
  EXPECT_TRUE(validate(crane_dds::PlannerStatus()));
  EXPECT_TRUE(validate(crane_dds::DispatcherStatus()));
}

}  // namespace
}  // namespace crane::dds
