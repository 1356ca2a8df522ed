#pragma once
// Topic names and the QoS of every topic of the crane system, in one place. Both ends of a
// topic take their QoS from here, so a writer and a reader can never disagree (Fast DDS 2.9
// defaults differ between readers and writers). The same table is in idl/crane.idl.

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace crane::dds {

/// The QoS of one topic.
struct TopicSpec {
  const char* name;
  bool reliable;     ///< RELIABLE (true) or BEST_EFFORT
  bool transient;    ///< TRANSIENT_LOCAL (true) or VOLATILE
  int writer_depth;  ///< KEEP_LAST depth per instance on the writer
  int reader_depth;  ///< KEEP_LAST depth per instance on the reader
  bool large;        ///< samples of varying, possibly large size (payloads grow as needed)
  /// One instance per job, unregistered once the job is done with it (job status, plan requests,
  /// plans): the writer allocates each payload for its sample and frees it with the sample.
  bool per_job = false;
};

/// MES -> dispatcher. Reliable; transient-local so a request written before the dispatcher has
/// matched still arrives (the dispatcher is idempotent on the job id, so a repeat is harmless).
inline constexpr TopicSpec kJobRequestTopic{"crane/job_request", true, true, 1, 16, false};
/// dispatcher -> MES. Reliable, transient-local: an MES that starts late reads the current state
/// of every job. Every state change is kept (depth 8 per job), so none is lost to a slow reader.
inline constexpr TopicSpec kJobStatusTopic{"crane/job_status", true, true, 8, 8, false, true};
/// MES -> dispatcher and controller: cancel a job or emergency-stop a crane. Reliable, volatile
/// (an old stop must not hit a later job).
inline constexpr TopicSpec kStopCommandTopic{"crane/stop_command", true, false, 16, 16, false};
/// operator -> dispatcher and controller: release a crane's emergency-stop latch. A topic of its
/// own so that DDS Security grants it to the operator role alone. Reliable, volatile (an old
/// reset must not release a later emergency stop).
inline constexpr TopicSpec kResetCommandTopic{"crane/reset_command", true, false, 16, 16, false};
/// MES, operator or dispatcher -> dispatcher and simulator: a load attached to or released from a
/// hook (a transport order's confirmation). Reliable, volatile (an old confirmation must not
/// confirm a later order's step).
inline constexpr TopicSpec kLoadHandlingTopic{"crane/load_handling", true, false, 16, 16, false};
/// dispatcher -> planner. Reliable, volatile.
inline constexpr TopicSpec kPlanRequestTopic{"crane/plan_request", true, false, 4, 4, false, true};
/// planner -> dispatcher. Reliable, volatile; carries the sampled reference (large).
inline constexpr TopicSpec kPlanTopic{"crane/plan", true, false, 4, 4, true, true};
/// dispatcher -> controller: the plan to execute now. Reliable, volatile.
inline constexpr TopicSpec kExecuteTopic{"crane/execute", true, false, 4, 4, true, true};
/// controller -> dispatcher: progress and completion. Reliable, volatile.
inline constexpr TopicSpec kControllerStatusTopic{"crane/controller_status", true, false, 32, 64, false};
/// planner -> dispatcher: heartbeat (5 Hz). Best-effort, volatile, newest only.
inline constexpr TopicSpec kPlannerStatusTopic{"crane/planner_status", false, false, 1, 4, false};
/// dispatcher -> controllers (and any MES): heartbeat, 10 Hz. Best-effort, volatile, newest only;
/// its age is the controllers' supervision (controller.supervision_timeout_s).
inline constexpr TopicSpec kDispatcherStatusTopic{"crane/dispatcher_status", false, false, 1, 4, false};
/// simulator (crane) -> everyone. Best-effort, volatile, writer keeps only the newest: a slow
/// subscriber never slows the simulator or the control loop. Readers buffer a few samples.
inline constexpr TopicSpec kTelemetryTopic{"crane/telemetry", false, false, 1, 64, false};
/// simulator -> dispatcher (and any monitor): the same samples down-sampled to
/// simulator.monitor_rate_hz, so that a dispatcher of many cranes judges their moves without
/// taking every crane's full-rate stream. Same QoS as crane/telemetry.
inline constexpr TopicSpec kTelemetryMonitorTopic{"crane/telemetry_monitor", false, false, 1, 64, false};
/// controller -> simulator (crane drives). Best-effort, newest only: the next command follows
/// within one control period, a stale one is worthless.
inline constexpr TopicSpec kActuatorCommandTopic{"crane/actuator_command", false, false, 1, 4, false};

/// Per-endpoint timing QoS on top of a topic's table entry (0 = none / Fast DDS default).
///  - deadline_s: a writer offers to write each instance at least this often; a reader requests
///    it and is told (on_requested_deadline_missed) when an instance goes quiet longer. A reader's
///    request must not be shorter than the writer's offer, or they do not match.
///  - liveliness_s: AUTOMATIC liveliness lease of a writer (asserted by its participant every
///    liveliness_s / 4): a reader learns within about this long that a writer's process is gone,
///    instead of after the participant lease (20 s).
struct EndpointTiming {
  double deadline_s = 0.0;
  double liveliness_s = 0.0;
};

/// Liveliness lease of the writers whose loss the dispatcher must notice fast (planner,
/// controller status, telemetry) [s]. Below dispatcher.component_timeout_s (default 1 s).
inline constexpr double kComponentLivelinessS = 0.3;

eprosima::fastdds::dds::DataWriterQos writer_qos(const TopicSpec& spec, const EndpointTiming& timing = {});
eprosima::fastdds::dds::DataReaderQos reader_qos(const TopicSpec& spec, const EndpointTiming& timing = {});

}  // namespace crane::dds
