#pragma once
// SafePubSubType<T>: a fastddsgen PubSubType whose deserialize() never throws and never
// allocates more than its payload justifies. Participant::topic() registers every topic's type
// through it.
//
// Why: the generated deserialize() catches only fastcdr's NotEnoughMemoryException. A boolean
// byte other than 0 or 1 raises BadParamException, and a sequence<string<64>, 64> length is
// resized to whatever the payload claims (up to 2^32 elements) before a byte is read, raising
// std::bad_alloc or taking gigabytes. Fast DDS calls deserialize() on its receive thread to
// compute the key of a sample sent without a key hash, and on take(); an exception there ends
// the process, and a false return is ignored by take() (the partly filled sample is handed out).
//
// What it does, in order: a payload longer than the type's largest serialised size
// (m_typeSize, from the IDL bounds) is refused; a sequence length above its IDL bound is refused
// before anything is allocated (DispatcherStatus.emergency_stopped_cranes); the generated
// deserialize() runs with every exception it can raise caught by name. A refused payload
// leaves a default-constructed sample, which dds::validate() refuses (every topic's default
// sample has an empty id), so dds::Reader counts and logs it as an invalid sample.

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <cstdint>
#include <new>
#include <stdexcept>
#include <string>

#include "crane_dds/cranePubSubTypes.h"

namespace crane::dds {

namespace detail {

/// True when the sequence lengths in `payload` are within their IDL bounds, read without
/// allocating for them. Only types with a sequence of strings need it: fastcdr itself refuses a
/// sequence of structs longer than the bytes that remain.
template <typename Sample>
bool sequence_lengths_within_bounds(const eprosima::fastrtps::rtps::SerializedPayload_t&) {
  return true;
}

/// DispatcherStatus: dispatcher_id, stamp_ns, beat, jobs_active, jobs_queued, then the length of
/// emergency_stopped_cranes (at most 64). Mirrors the generated deserialize(); the unit test
/// SafeType.DispatcherStatusLayout fails if the IDL changes the order.
template <>
inline bool sequence_lengths_within_bounds<crane_dds::DispatcherStatus>(
    const eprosima::fastrtps::rtps::SerializedPayload_t& payload) {
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload.data), payload.length);
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.read_encapsulation();
  std::string dispatcher_id;  // fastcdr refuses a string longer than the bytes that remain
  std::int64_t stamp_ns = 0;
  std::uint64_t beat = 0;
  std::uint32_t jobs_active = 0, jobs_queued = 0, cranes = 0;
  cdr >> dispatcher_id >> stamp_ns >> beat >> jobs_active >> jobs_queued >> cranes;
  return cranes <= 64;
}

}  // namespace detail

template <typename Generated>
class SafePubSubType : public Generated {
 public:
  using type = typename Generated::type;

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = payload != nullptr && payload->length <= this->m_typeSize &&
           detail::sequence_lengths_within_bounds<type>(*payload) && Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      // BadParamException (a boolean byte other than 0 or 1), NotEnoughMemoryException (a
      // payload cut short) from the length check or the generated code.
      ok = false;
    } catch (const std::bad_alloc&) {
      ok = false;  // a length claiming more memory than there is
    } catch (const std::length_error&) {
      ok = false;  // a length beyond what a container can hold
    }
    if (!ok && data != nullptr) *static_cast<type*>(data) = type();
    return ok;
  }
};

}  // namespace crane::dds
