#include "crane/dds/topics.h"

#include <algorithm>
#include <cstdint>

namespace crane::dds {
namespace {

namespace fd = eprosima::fastdds::dds;

constexpr int kMaxInstances = 20000;  // jobs remembered per topic (job status is kept for all)

template <typename Qos>
void apply(Qos& qos, const TopicSpec& spec, int depth) {
  qos.reliability().kind = spec.reliable ? fd::RELIABLE_RELIABILITY_QOS : fd::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = spec.transient ? fd::TRANSIENT_LOCAL_DURABILITY_QOS : fd::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fd::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = depth;
  // Keyed topics: one instance per job or crane, without the default cap of 10 instances.
  // (Explicit numbers: Fast DDS 2.9 writers do not take LENGTH_UNLIMITED here.)
  qos.resource_limits().max_instances = kMaxInstances;
  qos.resource_limits().max_samples_per_instance = depth;
  qos.resource_limits().max_samples = kMaxInstances * depth;
  qos.resource_limits().allocated_samples = std::min(depth * 4, 64);
}

eprosima::fastrtps::Duration_t duration(double s) {
  const auto sec = static_cast<std::int32_t>(s);
  return eprosima::fastrtps::Duration_t(sec, static_cast<std::uint32_t>((s - sec) * 1e9));
}

template <typename Qos>
void apply_timing(Qos& qos, const EndpointTiming& timing, bool writer) {
  if (timing.deadline_s > 0.0) qos.deadline().period = duration(timing.deadline_s);
  if (timing.liveliness_s > 0.0) {
    qos.liveliness().kind = fd::AUTOMATIC_LIVELINESS_QOS;
    qos.liveliness().lease_duration = duration(timing.liveliness_s);
    if (writer) qos.liveliness().announcement_period = duration(timing.liveliness_s / 4.0);
  }
}

}  // namespace

fd::DataWriterQos writer_qos(const TopicSpec& spec, const EndpointTiming& timing) {
  fd::DataWriterQos qos = fd::DATAWRITER_QOS_DEFAULT;
  apply(qos, spec, spec.writer_depth);
  apply_timing(qos, timing, true);
  if (spec.large || spec.per_job) {
    // Each payload sized to its sample and freed with its change. In the preallocated modes the
    // writer's pool keeps every payload it ever allocated, each grown to the largest sample it
    // held (a plan's bound is ~296 kB, even a key-only unregistration gets one): with an
    // instance per job retired once done, crane_soak_bench's dispatcher grew by ~0.5 MB per
    // 1 000 jobs that way, and levels off at ~1.3 MB in this mode.
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  }
  if (spec.reliable) {
    // Resend quickly on loss; the default heartbeat period is 3 s.
    qos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100000000);
  }
  return qos;
}

fd::DataReaderQos reader_qos(const TopicSpec& spec, const EndpointTiming& timing) {
  fd::DataReaderQos qos = fd::DATAREADER_QOS_DEFAULT;
  apply(qos, spec, spec.reader_depth);
  apply_timing(qos, timing, false);
  if (spec.large) {
    // Not DYNAMIC_REUSABLE: in Fast DDS 2.9.1 a reader in that mode lost the samples written
    // after an unregister_instance (dds::Writer::write_once unregisters every plan), which an
    // integration test showed as the second job's plan never arriving.
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  }
  return qos;
}

}  // namespace crane::dds
