// crane_hostile_peer: a stranger on the crane system's DDS bus that publishes hostile samples.
//
//   crane_hostile_peer --case NAME [--case NAME ...] [--hold-s S] [--job-id ID] [--crane ID]
//                      [--plan-times TF1,TF2,TOTAL,CRUISE] [--plan-ramp T,K] [--plan-path X0,Y0,X1,Y1,VY]
//                      [--profile FILE]
//                      [--min-readers TOPIC=N ...] [--match-timeout-s S] [--ack-timeout-s S]
//                      [--security-dir DIR --identity ROLE]
//   crane_hostile_peer --list
//
// What goes in: the case names (see kCases below, or --list), the DDS domain in $CRANE_DOMAIN_ID
// (default 0) and a Fast DDS XML profile (--profile, else $FASTRTPS_DEFAULT_PROFILES_FILE, else the
// repository's configs/loopback-profile.xml): the peer refuses to run on Fast DDS's built-in
// transports, which multicast on every interface.
// What comes out: for each case, the samples written on the case's topic, once the topic has as
// many matched readers as the system's services read it with (TopicInfo::min_readers; more with
// --min-readers, e.g. "telemetry=3" when an MES and a recorder read it too), or a timeout. A reliable topic's
// samples are written once and waited on until every matched reader acknowledged them; a
// best-effort topic's are repeated for a short while (a reader may match a little after the writer
// did). With --hold-s the writers (and, on a transient-local topic, their samples) stay on the bus
// that long, or until SIGTERM / SIGINT: a restarted reader is handed the samples again. One line
// per step on stdout.
// Exit codes: 0 done; 2 no reader matched in time; 3 samples not acknowledged in time; 4 usage;
// 5 DDS could not be set up (or the profile left the built-in transports on); 6 refused by DDS
// Security (with --security-dir: the participant was not admitted, or its access control refused
// a writer the case needs).
// With --security-dir the peer joins a secured bus as ROLE (crane/dds/security.h: the files are
// checked first), to show what a holder of that identity can and cannot do.
//
// Why it does not link crane_idl: the generated types are bounded (fastddsgen 2.3 maps string<N>
// to fixed_string<N>, which truncates; sequences check their bound on serialisation), so they can
// not say what a hostile peer says. Every topic type here is a hand-written TopicDataType
// registered under the generated type's name ("crane_dds::JobRequest", ...): Fast DDS 2.9 matches
// endpoints of types without a TypeObject on the type name and the topic kind (keyed). A sample is
// its fields serialised with fastcdr in the IDL's order (plain CDR, the encapsulation header
// first, alignment from the end of it: what the generated code writes), with strings and
// sequences of any length and any bytes, and its key is computed the generated way (the key
// field in big-endian CDR, MD5).

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/utils/md5.h>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "crane/dds/security.h"

#ifndef CRANE_HOSTILE_DEFAULT_PROFILE
#define CRANE_HOSTILE_DEFAULT_PROFILE ""
#endif

namespace crane::hostile {
namespace {

namespace fd = eprosima::fastdds::dds;
using eprosima::fastcdr::Cdr;
using eprosima::fastcdr::FastBuffer;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

enum ExitCode : int { kDone = 0, kNoReader = 2, kNotAcknowledged = 3, kUsage = 4, kDdsError = 5, kRefused = 6 };

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kHugeBytes = 100 * 1000;  // a 100 kB string
/// Sample numbers of the peer's telemetry and commands start here, so that a recorder can tell
/// them from the crane's own (the simulator would need centuries to get there).
constexpr std::uint64_t kPeerCounterBase = 7000000000000ULL;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

double mono_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
void say(const std::string& line) { std::cout << "crane_hostile_peer: " << line << std::endl; }

// ------------------------------------------------------------------------- raw samples

/// One serialised sample (encapsulation header and body) and the value of its key field.
struct RawSample {
  std::vector<char> payload;
  std::string key;
  std::string what;  ///< for the log
};

/// Serialises fields in order, as the generated serialize() does (DDS_CDR, host endianness).
class Builder {
 public:
  Builder() : cdr_(buffer_, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR) { cdr_.serialize_encapsulation(); }
  Builder& str(const std::string& s) {
    cdr_ << s;  // uint32 length including the terminating NUL, the bytes, the NUL
    return *this;
  }
  Builder& f64(double v) {
    cdr_ << v;
    return *this;
  }
  Builder& i32(std::int32_t v) {
    cdr_ << v;
    return *this;
  }
  Builder& u32(std::uint32_t v) {
    cdr_ << v;
    return *this;
  }
  Builder& i64(std::int64_t v) {
    cdr_ << v;
    return *this;
  }
  Builder& u64(std::uint64_t v) {
    cdr_ << v;
    return *this;
  }
  Builder& boolean(bool v) {
    cdr_ << v;
    return *this;
  }
  RawSample done(std::string key, std::string what) {
    RawSample s;
    const auto n = cdr_.getSerializedDataLength();
    s.payload.assign(buffer_.getBuffer(), buffer_.getBuffer() + n);
    s.key = std::move(key);
    s.what = std::move(what);
    return s;
  }

 private:
  FastBuffer buffer_;  // grows as needed
  Cdr cdr_;
};

/// A TopicDataType under the generated type's name whose samples are RawSample.
class RawType : public fd::TopicDataType {
 public:
  RawType(const std::string& name, std::uint32_t max_size) {
    setName(name.c_str());
    m_typeSize = max_size;
    m_isGetKeyDefined = true;  // every crane topic is keyed
    auto_fill_type_object(false);
    auto_fill_type_information(false);
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto* s = static_cast<const RawSample*>(data);
    if (payload->max_size < s->payload.size()) return false;
    std::memcpy(payload->data, s->payload.data(), s->payload.size());
    payload->length = static_cast<std::uint32_t>(s->payload.size());
    payload->encapsulation = s->payload.size() > 1 && s->payload[1] == 1 ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(SerializedPayload_t*, void*) override { return false; }  // a writer only
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<const RawSample*>(data)->payload.size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  /// As the generated getKey(): the key string in big-endian CDR, MD5 (the key's largest CDR
  /// size, 4 + 64 bytes, is above 16, so the generated code always hashes).
  bool getKey(void* data, InstanceHandle_t* handle, bool) override {
    const auto* s = static_cast<const RawSample*>(data);
    std::vector<char> key(s->key.size() + 16);
    FastBuffer buffer(key.data(), key.size());
    Cdr ser(buffer, Cdr::BIG_ENDIANNESS);
    ser << s->key;
    MD5 md5;
    md5.init();
    md5.update(reinterpret_cast<const unsigned char*>(key.data()),
               static_cast<MD5::size_type>(ser.getSerializedDataLength()));
    md5.finalize();
    for (int i = 0; i < 16; ++i) handle->value[i] = md5.digest[i];
    return true;
  }
};

// ------------------------------------------------------------------------- the topics

/// A topic as the system defines it (services/dds_common/include/crane/dds/topics.h and
/// idl/crane.idl), with the timing QoS the services' readers request (a writer must offer at
/// least as much or it does not match) and the number of readers of it the system has.
struct TopicInfo {
  const char* name;
  const char* type;
  bool reliable;
  bool transient;
  int depth;            ///< writer KEEP_LAST depth
  std::uint32_t max_size;  ///< m_typeSize: room for 100 kB strings (and 100 000 plan samples)
  double liveliness_s;  ///< AUTOMATIC lease offered (the dispatcher's readers request 1 s)
  double deadline_s;    ///< deadline offered (the controller / simulator readers request one)
  int min_readers;      ///< the services that read it (the writer waits for as many)
};

constexpr std::uint32_t kMiB = 1024 * 1024;
const std::map<std::string, TopicInfo>& topics() {
  static const std::map<std::string, TopicInfo> t{
      {"job_request", {"crane/job_request", "crane_dds::JobRequest", true, true, 1, kMiB, 0, 0, 1}},
      {"stop_command", {"crane/stop_command", "crane_dds::StopCommand", true, false, 16, kMiB, 0, 0, 2}},
      {"reset_command", {"crane/reset_command", "crane_dds::ResetCommand", true, false, 16, kMiB, 0, 0, 2}},
      {"plan_request", {"crane/plan_request", "crane_dds::PlanRequest", true, false, 4, kMiB, 0, 0, 1}},
      {"plan", {"crane/plan", "crane_dds::Plan", true, false, 4, 16 * kMiB, 0.3, 0, 1}},
      {"execute", {"crane/execute", "crane_dds::Plan", true, false, 4, 16 * kMiB, 0, 0, 1}},
      {"controller_status",
       {"crane/controller_status", "crane_dds::ControllerStatus", true, false, 32, kMiB, 0.3, 0, 1}},
      {"planner_status", {"crane/planner_status", "crane_dds::PlannerStatus", false, false, 1, kMiB, 0, 0, 1}},
      {"dispatcher_status",
       {"crane/dispatcher_status", "crane_dds::DispatcherStatus", false, false, 1, kMiB, 0, 0.05, 1}},
      {"telemetry", {"crane/telemetry", "crane_dds::Telemetry", false, false, 1, kMiB, 0.3, 0.05, 2}},
      {"telemetry_monitor",
       {"crane/telemetry_monitor", "crane_dds::Telemetry", false, false, 1, kMiB, 0.3, 0.05, 1}},
      {"actuator_command",
       {"crane/actuator_command", "crane_dds::ActuatorCommand", false, false, 1, kMiB, 0, 0.05, 1}},
  };
  return t;
}

eprosima::fastrtps::Duration_t duration(double s) {
  const auto sec = static_cast<std::int32_t>(s);
  return eprosima::fastrtps::Duration_t(sec, static_cast<std::uint32_t>((s - sec) * 1e9));
}

/// The writer QoS of services/dds_common/src/topics.cpp, plus the timing offers above.
fd::DataWriterQos writer_qos(const TopicInfo& t) {
  fd::DataWriterQos qos = fd::DATAWRITER_QOS_DEFAULT;
  qos.reliability().kind = t.reliable ? fd::RELIABLE_RELIABILITY_QOS : fd::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = t.transient ? fd::TRANSIENT_LOCAL_DURABILITY_QOS : fd::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fd::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = t.depth;
  qos.resource_limits().max_instances = 20000;
  qos.resource_limits().max_samples_per_instance = t.depth;
  qos.resource_limits().max_samples = 20000 * t.depth;
  qos.resource_limits().allocated_samples = std::min(t.depth * 4, 64);
  // Payloads of any size, allocated as they come (m_typeSize is large: nothing preallocated).
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  // Fragments of large samples are sent from the publisher's thread.
  qos.publish_mode().kind = fd::ASYNCHRONOUS_PUBLISH_MODE;
  if (t.reliable) qos.reliable_writer_qos().times.heartbeatPeriod = duration(0.1);
  if (t.liveliness_s > 0) {
    qos.liveliness().kind = fd::AUTOMATIC_LIVELINESS_QOS;
    qos.liveliness().lease_duration = duration(t.liveliness_s);
    qos.liveliness().announcement_period = duration(t.liveliness_s / 4.0);
  }
  if (t.deadline_s > 0) qos.deadline().period = duration(t.deadline_s);
  return qos;
}

/// Counts matched readers.
class MatchListener : public fd::DataWriterListener {
 public:
  void on_publication_matched(fd::DataWriter*, const fd::PublicationMatchedStatus& info) override {
    {
      std::lock_guard lock(mutex_);
      count_ = info.current_count;
      total_ = info.total_count;
    }
    changed_.notify_all();
  }
  bool wait_for(int n, double timeout_s) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return count_ >= n; });
  }
  int count() const {
    std::lock_guard lock(mutex_);
    return count_;
  }
  int total() const {
    std::lock_guard lock(mutex_);
    return total_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  int count_ = 0, total_ = 0;
};

// ------------------------------------------------------------------------- the samples

struct Options {
  std::vector<std::string> cases;
  double hold_s = 0.0;
  std::string job_id;  ///< the job a case refers to (a running job's id), when it needs one
  std::string crane = "lab-crane";
  // The hostile plan's stage times and cruise speed as plan::make_trajectory computes them for
  // its ramps (given by the test, so that the plan passes the DDS checks and reaches the
  // controller's own); the defaults are its values for the lab crane's 0.4 m cable and g = 9.81.
  double tf1_s = 0.5, tf2_s = 11.244740895, total_s = 11.744740895, cruise_mps = 0.266791385236;
  // The plan through a region (execute_through_region_supervised): its ramps (T, k: the test gives
  // a swing-free plan's), its straight path in the plane and the bridge's speed limit.
  double ramp_s = 0.5, ramp_k = 4000.0;
  double path_x0 = 0.0, path_y0 = 0.0, path_x1 = 0.0, path_y1 = 1.2, bridge_vmax = 0.2;
  std::string profile;
  std::string security_dir;  ///< "": unsecured
  std::string identity = "mes";
  std::map<std::string, int> min_readers;  ///< per topic key ("telemetry"), over TopicInfo's
  double match_timeout_s = 15.0;
  double ack_timeout_s = 15.0;
};

std::string huge(const std::string& prefix, char fill = 'x') { return prefix + std::string(kHugeBytes, fill); }

RawSample job_request(const std::string& id, const std::string& crane, double target, double vmax,
                      std::int32_t priority, const std::string& what, double target_y = 0.0) {
  return Builder()
      .str(id)
      .str(crane)
      .f64(target)  // target_position_m
      .f64(0.4)     // cable_travel_m
      .f64(0.4)     // cable_drop_m
      .f64(vmax)    // max_speed_mps
      .f64(5.0)     // alpha_s_per_rad
      .i32(priority)
      .str("crane_hostile_peer")
      .f64(0.0)       // payload_mass_kg: the plant model's
      .f64(target_y)  // target_bridge_position_m (interface version 6)
      .str("")        // from_location (interface version 7): not an order
      .str("")        // to_location
      .f64(0.0)       // load_height_m: the crane's
      .done(id, what);
}

RawSample stop_command(const std::string& crane, std::uint32_t kind, const std::string& job, const std::string& what) {
  return Builder().str(crane).u32(kind).str(job).str("crane_hostile_peer").i64(wall_ns()).done(crane, what);
}

RawSample reset_command(const std::string& crane, const std::string& identity, const std::string& person,
                        const std::string& what) {
  return Builder().str(crane).str(identity).str(person).i64(wall_ns()).done(crane, what);
}

RawSample plan_request(const std::string& id, const std::string& crane, double start, double target, double cable,
                       double vmax, const std::string& what) {
  return Builder()
      .str(id)
      .str(crane)
      .f64(start)
      .f64(target)
      .f64(cable)  // cable_start_m
      .f64(cable)  // cable_travel_m
      .f64(cable)  // cable_end_m
      .f64(vmax)
      .f64(5.0)  // alpha
      .i32(1)    // attempt
      .f64(1.025)  // payload_mass_kg
      .f64(0.0)    // start_bridge_position_m
      .f64(0.0)    // target_bridge_position_m
      .f64(0.0)    // bridge_speed_max_mps: no bridge
      .f64(0.0)    // load_height_m (interface version 7)
      .f64(0.0)    // pendulum_offset_m
      .done(id, what);
}

struct PlanFields {
  std::string job_id, crane_id;
  double start = 0, target = 0, cable = 0.4, vmax = 0.3;
  /// A plan along a path in the plane (a crane with a bridge): the bridge's ends and speed limit.
  bool along_path = false;
  double start_y = 0, target_y = 0, bridge_vmax = 0;
  double ramp_s = 1.0, k = 0.0, direction = 1.0;
  double objective = 0, duration = 0, peak_swing = 0, cruise = 0, tf1 = 0, tf2 = 0;
  std::size_t samples = 0;  ///< points of the sampled reference
};

void ramp(Builder& b, const PlanFields& p) {
  b.f64(p.ramp_s).f64(p.k).f64(p.direction).f64(p.cable).f64(p.cable).f64(9.81);
}

RawSample plan(const PlanFields& p, const std::string& what) {
  Builder b;
  b.str(p.job_id).str(p.crane_id).boolean(true).str("").str("");
  b.f64(p.start).f64(p.target).f64(p.cable).f64(p.cable).f64(p.cable).f64(p.vmax).f64(5.0);
  ramp(b, p);  // accel
  ramp(b, p);  // decel
  b.f64(p.objective).f64(p.duration).f64(p.peak_swing).f64(p.cruise).f64(p.tf1).f64(p.tf2);
  b.i32(1)       // evaluations
      .f64(0.01)  // planning_time_s
      .f64(p.samples > 1 ? p.duration / static_cast<double>(p.samples - 1) : 0.01);  // sample_period_s
  b.u32(static_cast<std::uint32_t>(p.samples));
  const double dt = p.samples > 1 ? p.duration / static_cast<double>(p.samples - 1) : 0.0;
  for (std::size_t i = 0; i < p.samples; ++i) {
    // time, x, xd, xdd, theta, thetad, cable, cabled, cabledd, then y, yd, ydd, theta_y, its rate
    b.f64(dt * static_cast<double>(i)).f64(p.start).f64(0).f64(0).f64(0).f64(0).f64(p.cable).f64(0).f64(0);
    b.f64(0).f64(0).f64(0).f64(0).f64(0);
  }
  b.f64(1.025);  // payload_mass_kg
  b.boolean(p.along_path).f64(p.start_y).f64(p.target_y).f64(p.bridge_vmax);  // along_path, bridge ends, its Vmax
  b.f64(0.0).f64(0.0).u32(0);  // load_height_m, pendulum_offset_m, no legs (interface version 7)
  return b.done(p.job_id, what);
}

RawSample telemetry(const std::string& crane, std::uint64_t n, double x, double swing, const std::string& what,
                    double bridge = 0.0) {
  return Builder()
      .str(crane)
      .u64(kPeerCounterBase + n)  // sample_number
      .i64(wall_ns())
      .f64(1.0 + 0.002 * static_cast<double>(n))  // time_s
      .f64(x)                                      // trolley_position_m
      .f64(0.0)                                    // trolley_speed_mps
      .f64(0.4)                                    // cable_length_m
      .f64(0.0)                                    // cable_speed_mps
      .f64(swing)                                  // swing_rad
      .f64(0.0)                                    // swing_rate_radps
      .f64(0.0)                                    // applied_force_n
      .boolean(false)                              // braked
      .i32(0)                                      // end_stop
      .f64(bridge)                                 // bridge_position_m (interface version 6)
      .f64(0.0)                                    // bridge_speed_mps
      .f64(0.0)                                    // swing_y_rad
      .f64(0.0)                                    // swing_y_rate_radps
      .f64(0.0)                                    // bridge_force_n
      .i32(0)                                      // bridge_end_stop
      .done(crane, what);
}

RawSample actuator(const std::string& crane, std::uint64_t n, double force, const std::string& what,
                    double bridge_force = 0.0) {
  return Builder()
      .str(crane)
      .u64(kPeerCounterBase + n)  // command_number
      .i64(wall_ns())
      .f64(force)  // trolley_force_n
      .f64(0.4)    // hoist_cable_m
      .f64(0.0)    // hoist_cable_speed_mps
      .f64(0.0)    // hoist_cable_accel_mps2
      .boolean(false)
      .f64(bridge_force)  // bridge_force_n (interface version 6)
      .done(crane, what);
}

struct ControllerFields {
  std::string crane, job;
  std::uint32_t state = 1;  // CONTROLLER_TRACKING
  double number = 0.0;      // every double field
};

RawSample controller_status(const ControllerFields& c, const std::string& what) {
  const double x = c.number;
  return Builder()
      .str(c.crane)
      .str(c.job)
      .u32(c.state)
      .i64(wall_ns())
      .f64(x)  // move_time_s
      .f64(x)  // move_duration_s
      .f64(x)  // settle_s
      .f64(x)  // tracking_error_m
      .f64(x)  // max_tracking_error_m
      .f64(std::isfinite(x) ? 1000.0 : x)  // rate_hz
      .u32(0)                              // late_ticks
      .boolean(true)                       // supervised
      .f64(x)                              // max_swing_rad
      .f64(x)                              // residual_swing_rad
      .str(c.job)                          // last_job_id
      .u32(3)                              // last_job_end: MOVE_END_ABANDONED
      .f64(x)                              // last_job_end_position_m
      .boolean(false)                      // trolley_at_rest
      .u32(0)                              // refusals
      .str("")
      .str("")
      .str("")
      .f64(x)  // last_job_end_bridge_position_m (interface version 6)
      .done(c.crane, what);
}

RawSample planner_status(const std::string& id, std::int64_t stamp, std::uint64_t beat, const std::string& job,
                         const std::string& what) {
  return Builder().str(id).i64(stamp).u64(beat).str(job).done(id, what);
}

/// `cranes` strings in emergency_stopped_cranes; `claimed` (when set) is the length written
/// instead of the real one: a length claim with nothing behind it.
RawSample dispatcher_status(const std::string& id, std::uint64_t beat, const std::vector<std::string>& cranes,
                            const std::string& what, std::int64_t claimed = -1) {
  Builder b;
  b.str(id).i64(wall_ns()).u64(beat).u32(0).u32(0);
  b.u32(claimed >= 0 ? static_cast<std::uint32_t>(claimed) : static_cast<std::uint32_t>(cranes.size()));
  for (const auto& c : cranes) b.str(c);
  return b.done(id, what);
}

// ------------------------------------------------------------------------- the cases

/// How a case's samples go out.
struct Case {
  const char* name;
  const char* topic;
  const char* description;
  /// Best-effort: write the samples every 1 / rate_hz for repeat_s (0: once).
  double rate_hz;
  double repeat_s;
  /// The samples of one round (`round` counts from 0).
  std::function<std::vector<RawSample>(const Options&, int round)> samples;
};

std::string peer_id() { return "hostile-peer-" + std::to_string(getpid()); }

/// The stranger's plan: 0 -> 3 m on a 1 m rail, T = 0.5 s ramps with k = 4000 (a peak swing of
/// 0.98 rad, the sign condition broken; plan::make_trajectory gives tf2 = 11.24 s, 11.74 s in all
/// and 0.267 m/s of cruise for a 0.4 m cable): consistent in itself when --plan-times gives what
/// make_trajectory computes, so it passes the DDS checks and reaches the controller's own.
RawSample beyond_rail_plan(const Options& o, const std::string& id) {
  PlanFields p;
  p.job_id = id;
  p.crane_id = o.crane;
  p.start = 0.0;
  p.target = 3.0;
  p.cable = 0.4;
  p.vmax = 3.0;
  p.ramp_s = 0.5;
  p.k = 4000.0;
  p.peak_swing = p.k * std::pow(p.ramp_s, 6) / 64.0;
  p.tf1 = o.tf1_s;
  p.tf2 = o.tf2_s;
  p.duration = o.total_s;
  p.cruise = o.cruise_mps;
  p.objective = p.duration + 5.0 * p.peak_swing;
  return plan(p, "plan '" + id + "' 0 -> 3 m, T 0.5 s, k 4000");
}

/// A well-formed swing-free plan along a straight path in the plane (the test's ramps and times,
/// --plan-ramp, --plan-times, --plan-path) whose load passes through a blocked region of the
/// plant: every check of the controller but the floor's passes.
RawSample through_region_plan(const Options& o, const std::string& id) {
  PlanFields p;
  p.job_id = id;
  p.crane_id = o.crane;
  p.start = o.path_x0;
  p.target = o.path_x1;
  p.along_path = true;
  p.start_y = o.path_y0;
  p.target_y = o.path_y1;
  p.bridge_vmax = o.bridge_vmax;
  p.cable = 0.4;
  p.vmax = 0.3;
  p.ramp_s = o.ramp_s;
  p.k = o.ramp_k;
  p.peak_swing = p.k * std::pow(p.ramp_s, 6) / 64.0;
  p.tf1 = o.tf1_s;
  p.tf2 = o.tf2_s;
  p.duration = o.total_s;
  p.cruise = o.cruise_mps;
  p.objective = p.duration + 5.0 * p.peak_swing;
  return plan(p, "plan '" + id + "' through a blocked region, (" + std::to_string(o.path_x0) + ", " +
                     std::to_string(o.path_y0) + ") -> (" + std::to_string(o.path_x1) + ", " +
                     std::to_string(o.path_y1) + ") m");
}

std::string id_or(const Options& o, const std::string& fallback) { return o.job_id.empty() ? fallback : o.job_id; }

const std::vector<Case>& cases() {
  static const std::vector<Case> c{
      // crane/job_request -> dispatcher (echoable ids are rejected, the others dropped)
      {"job_request_invalid_utf8_id", "job_request", "job id bytes 'bad\\xff\\xfeid'", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request("bad\xff\xfeid", o.crane, 0.5, 0.3, 0, "job id not UTF-8")};
       }},
      {"job_request_invalid_utf8_crane", "job_request", "job 'hostile-utf8-crane', crane id not UTF-8", 0, 0,
       [](const Options&, int) {
         return std::vector{job_request("hostile-utf8-crane", "lab\xff\xfe" "crane", 0.5, 0.3, 0, "crane id not UTF-8")};
       }},
      {"job_request_huge_id", "job_request", "a 100 kB job id", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request(huge("hostile-huge-"), o.crane, 0.5, 0.3, 0, "100 kB job id")};
       }},
      {"job_request_control_chars_id", "job_request", "job id 'ctl\\t\\x01\\x7fid'", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request("ctl\t\x01\x7fid", o.crane, 0.5, 0.3, 0, "control characters in the job id")};
       }},
      {"job_request_nan_target", "job_request", "job 'hostile-nan-target', target NaN", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request("hostile-nan-target", o.crane, kNaN, 0.3, 0, "NaN target")};
       }},
      {"job_request_nan_bridge_target", "job_request", "job 'hostile-nan-bridge', bridge target NaN", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request("hostile-nan-bridge", o.crane, 0.5, 0.3, 0, "NaN bridge target", kNaN)};
       }},
      {"job_request_inf_speed", "job_request", "job 'hostile-inf-speed', max speed +inf", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request("hostile-inf-speed", o.crane, 0.5, kInf, 0, "infinite speed limit")};
       }},
      {"job_request_huge_priority", "job_request", "job 'hostile-huge-priority', priority 2^31 - 1", 0, 0,
       [](const Options& o, int) {
         return std::vector{job_request("hostile-huge-priority", o.crane, 0.5, 0.3,
                                        std::numeric_limits<std::int32_t>::max(), "priority 2^31 - 1")};
       }},
      // crane/stop_command -> dispatcher, controller
      {"stop_command_huge_job_id", "stop_command", "cancel of a 100 kB job id starting with --job-id", 0, 0,
       [](const Options& o, int) {
         return std::vector{stop_command(o.crane, 0 /*STOP_CANCEL_JOB*/, huge(o.job_id), "cancel, 100 kB job id")};
       }},
      {"stop_command_bad_kind", "stop_command", "stop kind 77 for --job-id", 0, 0,
       [](const Options& o, int) { return std::vector{stop_command(o.crane, 77, o.job_id, "kind 77")}; }},
      {"stop_command_invalid_utf8_crane", "stop_command", "emergency stop of crane '<crane>\\xff'", 0, 0,
       [](const Options& o, int) {
         return std::vector{stop_command(o.crane + "\xff", 1 /*STOP_EMERGENCY*/, "", "emergency stop, crane id not UTF-8")};
       }},
      // crane/reset_command -> dispatcher, controller
      {"reset_command_invalid_utf8_crane", "reset_command", "reset of crane '<crane>\\xff'", 0, 0,
       [](const Options& o, int) {
         return std::vector{reset_command(o.crane + "\xff", "operator", "hostile", "reset, crane id not UTF-8")};
       }},
      {"reset_command_huge_person", "reset_command", "reset of --crane naming a 100 kB person", 0, 0,
       [](const Options& o, int) {
         return std::vector{reset_command(o.crane, "operator", huge("person"), "reset, 100 kB person")};
       }},
      {"reset_command", "reset_command", "a well-formed reset of --crane (what only an operator may send)", 0, 0,
       [](const Options& o, int) {
         return std::vector{reset_command(o.crane, "mes", "crane_hostile_peer", "reset by a peer")};
       }},
      // crane/plan_request -> planner
      {"plan_request_huge_id", "plan_request", "plan request with a 100 kB job id", 0, 0,
       [](const Options& o, int) {
         return std::vector{plan_request(huge("hostile-plan-huge-"), o.crane, 0.0, 0.5, 0.4, 0.3, "100 kB job id")};
       }},
      {"plan_request_nan", "plan_request", "plan request 'hostile-plan-nan', NaN start, cable, speed", 0, 0,
       [](const Options& o, int) {
         return std::vector{plan_request("hostile-plan-nan", o.crane, kNaN, 0.5, kNaN, kNaN, "NaN fields")};
       }},
      // crane/plan -> dispatcher
      {"plan_huge_samples", "plan", "plan for --job-id with 8192 samples (twice the bound)", 0, 0,
       [](const Options& o, int) {
         PlanFields p;
         p.job_id = id_or(o, "hostile-plan-samples");
         p.crane_id = o.crane;
         p.start = 0.0;
         p.target = 0.9;
         p.ramp_s = 1.0;
         p.k = 0.01;
         p.duration = 5.0;
         p.tf1 = 1.0;
         p.tf2 = 4.0;
         p.cruise = 0.3;
         p.objective = 5.0;
         p.samples = 8192;
         return std::vector{plan(p, "8192 samples")};
       }},
      // crane/execute -> controller
      {"execute_beyond_rail", "execute", "a stranger's plan 'hostile-beyond-rail' 0 -> 3 m", 0, 0,
       [](const Options& o, int) { return std::vector{beyond_rail_plan(o, id_or(o, "hostile-beyond-rail"))}; }},
      // (execute_beyond_rail_supervised is run by run_supervised_execute: heartbeats first)
      // crane/actuator_command -> simulator
      {"actuator_nan_force", "actuator_command", "commands with a NaN trolley force, 200 Hz for 0.5 s", 200, 0.5,
       [](const Options& o, int round) {
         return std::vector{actuator(o.crane, static_cast<std::uint64_t>(round) + 1, kNaN, "NaN force")};
       }},
      {"actuator_huge_force", "actuator_command", "commands with a 1e9 N trolley force, 200 Hz for 0.5 s", 200, 0.5,
       [](const Options& o, int round) {
         return std::vector{actuator(o.crane, static_cast<std::uint64_t>(round) + 1, 1e9, "1e9 N force")};
       }},
      {"actuator_nan_bridge_force", "actuator_command", "commands with a NaN bridge force, 200 Hz for 0.5 s", 200,
       0.5,
       [](const Options& o, int round) {
         return std::vector{
             actuator(o.crane, static_cast<std::uint64_t>(round) + 1, 0.0, "NaN bridge force", kNaN)};
       }},
      // crane/telemetry -> controller, MES; crane/telemetry_monitor -> dispatcher
      {"telemetry_nan", "telemetry", "telemetry with NaN position and swing, 500 Hz for 0.5 s", 500, 0.5,
       [](const Options& o, int round) {
         return std::vector{telemetry(o.crane, static_cast<std::uint64_t>(round) + 1, kNaN, kNaN, "NaN position, swing")};
       }},
      {"telemetry_nan_bridge", "telemetry", "telemetry with a NaN bridge position, 500 Hz for 0.5 s", 500, 0.5,
       [](const Options& o, int round) {
         return std::vector{
             telemetry(o.crane, static_cast<std::uint64_t>(round) + 1, 0.0, 0.0, "NaN bridge position", kNaN)};
       }},
      {"telemetry_monitor_nan", "telemetry_monitor", "monitor telemetry with NaN position and swing, 50 Hz for 0.5 s",
       50, 0.5,
       [](const Options& o, int round) {
         return std::vector{telemetry(o.crane, static_cast<std::uint64_t>(round) + 1, kNaN, kNaN, "NaN position, swing")};
       }},
      // crane/controller_status -> dispatcher, MES
      {"controller_status_garbage", "controller_status", "NaN fields, a 100 kB job id, state 99, a bad crane id", 0,
       0,
       [](const Options& o, int) {
         const std::string job = id_or(o, "hostile-controller");
         return std::vector{
             controller_status({o.crane, job, 1, kNaN}, "NaN fields"),
             controller_status({o.crane, huge(job), 6 /*FAULT*/, 0.0}, "100 kB job id, FAULT"),
             controller_status({o.crane, job, 99, 0.0}, "state 99"),
             controller_status({o.crane + "\xfe", job, 6, 0.0}, "crane id not UTF-8, FAULT"),
         };
       }},
      // crane/planner_status -> dispatcher
      {"planner_status_garbage", "planner_status", "bad planner ids, beat 0, a control character, stamp -1", 20, 0.5,
       [](const Options&, int round) {
         const auto beat = static_cast<std::uint64_t>(round) + 1;
         return std::vector{
             planner_status("planner\xff", wall_ns(), beat, "", "planner id not UTF-8"),
             planner_status(huge("hostile-planner-"), wall_ns(), beat, "", "100 kB planner id"),
             planner_status("hostile-planner", wall_ns(), 0, "\x01", "beat 0, control character in the job id"),
             planner_status("hostile-planner-2", -1, beat, "", "stamp -1 ns"),
         };
       }},
      // crane/dispatcher_status -> controller, MES
      {"dispatcher_status_garbage", "dispatcher_status",
       "huge beat with a bad id, a 100 kB id, beat 0, a 2^32 - 1 length claim, 65 stopped cranes", 20, 0.5,
       [](const Options& o, int round) {
         const auto beat = static_cast<std::uint64_t>(round) + 1;
         return std::vector{
             dispatcher_status("dispatcher\xff\xfe", std::numeric_limits<std::uint64_t>::max(), {},
                               "huge beat, id not UTF-8"),
             dispatcher_status(huge("hostile-dispatcher-"), beat, {}, "100 kB id"),
             dispatcher_status("hostile-dispatcher", 0, {}, "beat 0"),
             dispatcher_status("hostile-dispatcher-2", beat, {}, "emergency_stopped_cranes length 2^32 - 1",
                               0xFFFFFFFFLL),
             dispatcher_status("hostile-dispatcher-3", beat, std::vector<std::string>(65, o.crane),
                               "65 emergency-stopped cranes"),
         };
       }},
  };
  return c;
}

const char* kSupervisedExecute = "execute_beyond_rail_supervised";
const char* kSupervisedThroughRegion = "execute_through_region_supervised";
const char* kAllJobRequests = "job_request_all";

// ------------------------------------------------------------------------- the peer

class Peer {
 public:
  explicit Peer(Options o) : options_(std::move(o)) {}
  ~Peer() {
    for (auto& [name, w] : writers_) {
      w.writer->set_listener(nullptr);
      publisher_->delete_datawriter(w.writer);
    }
    writers_.clear();
    if (participant_ != nullptr) {
      if (publisher_ != nullptr) participant_->delete_publisher(publisher_);
      for (auto& [name, t] : topics_) participant_->delete_topic(t);
      fd::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    }
  }

  int init() {
    auto* factory = fd::DomainParticipantFactory::get_instance();
    std::string profile = options_.profile;
    const char* env_profile = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    if (profile.empty() && (env_profile == nullptr || *env_profile == '\0')) profile = CRANE_HOSTILE_DEFAULT_PROFILE;
    // Loaded before the first participant: Fast DDS 2.9 fixes PARTICIPANT_QOS_DEFAULT then.
    if (!profile.empty() && factory->load_XML_profiles_file(profile) != ReturnCode_t::RETCODE_OK) {
      say("cannot load the profile " + profile);
      return kDdsError;
    }
    int domain = 0;
    if (const char* env = std::getenv("CRANE_DOMAIN_ID"); env != nullptr && *env != '\0') domain = std::atoi(env);
    factory->load_profiles();
    fd::DomainParticipantQos qos;
    factory->get_default_participant_qos(qos);
    if (!options_.security_dir.empty()) {
      auto files = dds::security_files_in(options_.security_dir, options_.identity);
      if (!files) {
        say("security: " + files.error().message);
        return kUsage;
      }
      if (auto error = dds::check_security_files(*files)) {
        say("security: " + error->message);
        return kRefused;
      }
      dds::add_security_properties(qos, *files);
      say("secured as " + options_.identity + " (" + files->dir + ")");
    }
    participant_ = factory->create_participant(static_cast<fd::DomainId_t>(domain), qos);
    if (participant_ == nullptr) {
      say("cannot create a participant on domain " + std::to_string(domain));
      return options_.security_dir.empty() ? kDdsError : kRefused;
    }
    if (participant_->get_qos().transport().use_builtin_transports) {
      say("the profile left Fast DDS's built-in transports on (multicast on every interface): refused");
      return kDdsError;
    }
    publisher_ = participant_->create_publisher(fd::PUBLISHER_QOS_DEFAULT);
    if (publisher_ == nullptr) return kDdsError;
    say("domain " + std::to_string(domain) + ", profile " + (profile.empty() ? std::string(env_profile) : profile));
    return kDone;
  }

  int run() {
    for (const auto& name : options_.cases) {
      const int code = run_case(name);
      if (code != kDone) return code;
    }
    hold();
    return kDone;
  }

 private:
  struct WriterEntry {
    fd::DataWriter* writer = nullptr;
    std::unique_ptr<MatchListener> listener;
    const TopicInfo* info = nullptr;
    int min_readers = 1;
  };

  int run_case(const std::string& name) {
    if (name == kSupervisedExecute) {
      return run_supervised_execute(name, [&](const std::string& id) { return beyond_rail_plan(options_, id); },
                                    "hostile-beyond-rail");
    }
    if (name == kSupervisedThroughRegion) {
      return run_supervised_execute(name, [&](const std::string& id) { return through_region_plan(options_, id); },
                                    "hostile-through-region");
    }
    if (name == kAllJobRequests) {
      for (const auto& c : cases()) {
        if (std::string(c.topic) != "job_request") continue;
        if (const int code = run_case(c.name); code != kDone) return code;
      }
      return kDone;
    }
    for (const auto& c : cases()) {
      if (name == c.name) return run(c);
    }
    say("unknown case '" + name + "' (see --list)");
    return kUsage;
  }

  int run(const Case& c) {
    const double t0 = mono_s();
    WriterEntry* w = writer(c.topic);
    if (w == nullptr) return options_.security_dir.empty() ? kDdsError : kRefused;
    if (const int code = wait_matched(*w, c.name); code != kDone) return code;
    int written = 0, refused = 0;
    auto write_round = [&](int round) {
      for (auto& s : c.samples(options_, round)) {
        if (round == 0) say(std::string(c.name) + ": " + w->info->name + " <- " + s.what + " (" +
                            std::to_string(s.payload.size()) + " bytes)");
        if (w->writer->write(&s)) {  // false: Fast DDS refused it
          ++written;
        } else {
          ++refused;
        }
      }
    };
    if (c.rate_hz > 0 && c.repeat_s > 0) {
      const int rounds = static_cast<int>(c.rate_hz * c.repeat_s);
      const auto period = std::chrono::duration<double>(1.0 / c.rate_hz);
      auto next = std::chrono::steady_clock::now();
      for (int round = 0; round < rounds && !g_stop; ++round) {
        write_round(round);
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        std::this_thread::sleep_until(next);
      }
    } else {
      write_round(0);
    }
    say(std::string(c.name) + ": " + std::to_string(written) + " written, " + std::to_string(refused) +
        " refused by Fast DDS");
    if (refused > 0 && written == 0) return kDdsError;
    if (w->info->reliable) {
      if (const int code = wait_acknowledged(*w, c.name); code != kDone) return code;
    }
    say(std::string(c.name) + ": done in " + std::to_string(mono_s() - t0) + " s");
    return kDone;
  }

  /// The stranger poses as a supervisor: heartbeats on crane/dispatcher_status at 10 Hz, then the
  /// beyond-rail plan on crane/execute, twice, each right after a heartbeat (so that the plan
  /// comes from the participant the controller heard last), heartbeats on for a second more.
  int run_supervised_execute(const std::string& name, const std::function<RawSample(const std::string&)>& make_plan,
                             const std::string& default_id) {
    const double t0 = mono_s();
    WriterEntry* beats = writer("dispatcher_status");
    WriterEntry* plans = writer("execute");
    if (beats == nullptr || plans == nullptr) return kDdsError;
    if (const int code = wait_matched(*beats, name.c_str()); code != kDone) return code;
    if (const int code = wait_matched(*plans, name.c_str()); code != kDone) return code;
    std::mutex m;
    std::condition_variable beat_written;
    std::uint64_t beat = 0;
    std::atomic<bool> beating{true};
    std::thread heart([&] {
      const std::string id = peer_id();
      auto next = std::chrono::steady_clock::now();
      while (beating && !g_stop) {
        std::uint64_t n;
        {
          std::lock_guard lock(m);
          n = ++beat;
        }
        RawSample s = dispatcher_status(id, n, {}, "heartbeat");
        beats->writer->write(&s);
        beat_written.notify_all();
        next += std::chrono::milliseconds(100);
        std::this_thread::sleep_until(next);
      }
    });
    say(name + ": heartbeats as '" + peer_id() + "' at 10 Hz");
    auto after_beat = [&](std::uint64_t at_least) {
      std::unique_lock lock(m);
      beat_written.wait_for(lock, std::chrono::seconds(2), [&] { return beat >= at_least; });
      return beat;
    };
    std::uint64_t b = after_beat(15);  // 1.5 s of heartbeats
    int code = kDone;
    for (int i = 1; i <= 2 && code == kDone; ++i) {
      b = after_beat(b + 1);
      RawSample s = make_plan(id_or(options_, default_id) + "-" + std::to_string(i));
      say(name + ": crane/execute <- " + s.what + " right after heartbeat " +
          std::to_string(b));
      if (!plans->writer->write(&s)) code = kDdsError;
      if (code == kDone) code = wait_acknowledged(*plans, name.c_str());
      after_beat(b + 3);
    }
    after_beat(b + 10);  // look like a supervisor a second longer
    beating = false;
    heart.join();
    say(name + ": done in " + std::to_string(mono_s() - t0) + " s");
    return code;
  }

  WriterEntry* writer(const std::string& topic) {
    if (auto it = writers_.find(topic); it != writers_.end()) return &it->second;
    const TopicInfo& info = topics().at(topic);
    fd::TypeSupport type(new RawType(info.type, info.max_size));
    if (participant_->find_type(info.type).empty() && type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      say(std::string("cannot register type ") + info.type);
      return nullptr;
    }
    fd::Topic* t = nullptr;
    if (auto it = topics_.find(info.name); it != topics_.end()) {
      t = it->second;
    } else {
      t = participant_->create_topic(info.name, info.type, fd::TOPIC_QOS_DEFAULT);
      if (t == nullptr) {
        say(std::string("cannot create topic ") + info.name);
        return nullptr;
      }
      topics_[info.name] = t;
    }
    WriterEntry entry;
    entry.info = &info;
    const auto wanted = options_.min_readers.find(topic);
    entry.min_readers = wanted == options_.min_readers.end() ? info.min_readers : wanted->second;
    entry.listener = std::make_unique<MatchListener>();
    entry.writer = publisher_->create_datawriter(t, writer_qos(info), entry.listener.get(),
                                                 fd::StatusMask::publication_matched());
    if (entry.writer == nullptr) {
      say(std::string("cannot create a writer on ") + info.name +
          (options_.security_dir.empty() ? "" : " (refused by access control: " + options_.identity +
                                                    " may not publish it)"));
      return nullptr;
    }
    return &writers_.emplace(topic, std::move(entry)).first->second;
  }

  int wait_matched(WriterEntry& w, const std::string& what) {
    const double t0 = mono_s();
    if (!w.listener->wait_for(w.min_readers, options_.match_timeout_s)) {
      say(what + ": " + std::to_string(w.listener->count()) + " reader(s) of " + w.info->name + " matched within " +
          std::to_string(options_.match_timeout_s) + " s, " + std::to_string(w.min_readers) + " expected");
      return kNoReader;
    }
    say(what + ": " + std::to_string(w.listener->count()) + " reader(s) of " + w.info->name + " matched after " +
        std::to_string(mono_s() - t0) + " s");
    if (!w.info->reliable) {
      // A best-effort sample written before the reader has matched our writer on its side is
      // lost; the case's samples are repeated for a while anyway, so a short head start suffices.
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return kDone;
  }

  int wait_acknowledged(WriterEntry& w, const std::string& what) {
    const double t0 = mono_s();
    if (w.writer->wait_for_acknowledgments(duration(options_.ack_timeout_s)) != ReturnCode_t::RETCODE_OK) {
      say(what + ": not acknowledged by every reader of " + std::string(w.info->name) + " within " +
          std::to_string(options_.ack_timeout_s) + " s");
      return kNotAcknowledged;
    }
    say(what + ": acknowledged by " + std::to_string(w.listener->count()) + " reader(s) after " +
        std::to_string(mono_s() - t0) + " s");
    return kDone;
  }

  /// --hold-s: the writers stay; every change of a writer's readers is reported, and (reliable
  /// writers) when the new readers have acknowledged the held samples.
  void hold() {
    if (options_.hold_s <= 0) return;
    say("holding the writers for " + std::to_string(options_.hold_s) + " s");
    std::map<std::string, int> seen;
    for (auto& [name, w] : writers_) seen[name] = w.listener->total();
    const double end = mono_s() + options_.hold_s;
    while (!g_stop && mono_s() < end) {
      for (auto& [name, w] : writers_) {
        const int total = w.listener->total();
        if (total == seen[name]) continue;
        seen[name] = total;
        say(std::string(w.info->name) + ": " + std::to_string(w.listener->count()) + " reader(s) matched (" +
            std::to_string(total) + " so far)");
        if (w.info->reliable && w.writer->wait_for_acknowledgments(duration(5.0)) == ReturnCode_t::RETCODE_OK) {
          say(std::string(w.info->name) + ": held samples acknowledged by " + std::to_string(w.listener->count()) +
              " reader(s)");
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    say(g_stop ? "stopped by a signal" : "hold over");
  }

  Options options_;
  fd::DomainParticipant* participant_ = nullptr;
  fd::Publisher* publisher_ = nullptr;
  std::map<std::string, fd::Topic*> topics_;
  std::map<std::string, WriterEntry> writers_;
};

void usage(std::ostream& out) {
  out << "usage: crane_hostile_peer --case NAME [--case NAME ...] [--hold-s S] [--job-id ID] [--crane ID]\n"
         "                          [--plan-times TF1,TF2,TOTAL,CRUISE] [--plan-ramp T,K]\n"
         "                          [--plan-path X0,Y0,X1,Y1,VY] [--profile FILE]\n"
         "                          [--security-dir DIR --identity ROLE]\n"
         "                          [--security-dir DIR --identity ROLE]\n"
         "                          [--min-readers TOPIC=N ...] [--match-timeout-s S] [--ack-timeout-s S]\n"
         "       crane_hostile_peer --list\n";
}

bool parse_double(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(out);
}

int main_(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    auto number = [&]() {
      double v = 0;
      const std::string s = value();
      if (!parse_double(s, v) || v < 0) throw std::invalid_argument(a + ": not a number >= 0: " + s);
      return v;
    };
    try {
      if (a == "--case") {
        o.cases.push_back(value());
      } else if (a == "--hold-s") {
        o.hold_s = number();
      } else if (a == "--job-id") {
        o.job_id = value();
      } else if (a == "--crane") {
        o.crane = value();
      } else if (a == "--profile") {
        o.profile = value();
      } else if (a == "--security-dir") {
        o.security_dir = value();
      } else if (a == "--identity") {
        o.identity = value();
      } else if (a == "--min-readers") {
        const std::string v = value();
        const auto eq = v.find('=');
        double n = 0;
        if (eq == std::string::npos || !topics().count(v.substr(0, eq)) || !parse_double(v.substr(eq + 1), n) ||
            n < 0 || n != std::floor(n)) {
          throw std::invalid_argument("--min-readers: not TOPIC=N with a known topic: " + v);
        }
        o.min_readers[v.substr(0, eq)] = static_cast<int>(n);
      } else if (a == "--match-timeout-s") {
        o.match_timeout_s = number();
      } else if (a == "--ack-timeout-s") {
        o.ack_timeout_s = number();
      } else if (a == "--plan-times") {
        std::stringstream in(value());
        std::string part;
        std::vector<double> v;
        while (std::getline(in, part, ',')) {
          double x = 0;
          if (!parse_double(part, x)) throw std::invalid_argument("--plan-times: not a number: " + part);
          v.push_back(x);
        }
        if (v.size() != 4) throw std::invalid_argument("--plan-times needs TF1,TF2,TOTAL,CRUISE");
        o.tf1_s = v[0];
        o.tf2_s = v[1];
        o.total_s = v[2];
        o.cruise_mps = v[3];
      } else if (a == "--plan-ramp" || a == "--plan-path") {
        std::stringstream in(value());
        std::string part;
        std::vector<double> v;
        while (std::getline(in, part, ',')) {
          double x = 0;
          if (!parse_double(part, x)) throw std::invalid_argument(a + ": not a number: " + part);
          v.push_back(x);
        }
        if (a == "--plan-ramp") {
          if (v.size() != 2) throw std::invalid_argument("--plan-ramp needs T,K");
          o.ramp_s = v[0];
          o.ramp_k = v[1];
        } else {
          if (v.size() != 5) throw std::invalid_argument("--plan-path needs X0,Y0,X1,Y1,VY");
          o.path_x0 = v[0];
          o.path_y0 = v[1];
          o.path_x1 = v[2];
          o.path_y1 = v[3];
          o.bridge_vmax = v[4];
        }
      } else if (a == "--list") {
        for (const auto& c : cases()) std::cout << c.name << "  (" << c.topic << ") " << c.description << "\n";
        std::cout << kSupervisedExecute << "  (dispatcher_status, execute) heartbeats at 10 Hz, then "
                                           "execute_beyond_rail\n"
                  << kSupervisedThroughRegion << "  (dispatcher_status, execute) heartbeats at 10 Hz, then a plan "
                                                 "along --plan-path through a blocked region\n"
                  << kAllJobRequests << "  every job_request_* case\n";
        return kDone;
      } else if (a == "--help" || a == "-h") {
        usage(std::cout);
        return kDone;
      } else {
        throw std::invalid_argument("unknown argument " + a);
      }
    } catch (const std::invalid_argument& e) {
      std::cerr << "crane_hostile_peer: " << e.what() << "\n";
      usage(std::cerr);
      return kUsage;
    }
  }
  if (o.cases.empty()) {
    usage(std::cerr);
    return kUsage;
  }
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  Peer peer(o);
  if (const int code = peer.init(); code != kDone) return code;
  return peer.run();
}

}  // namespace
}  // namespace crane::hostile

int main(int argc, char** argv) { return crane::hostile::main_(argc, argv); }
