#pragma once
// The dispatcher core's own vocabulary, free of DDS: what comes in (job requests, plans,
// controller reports, telemetry, stop commands) and what goes out (job statuses, plan requests,
// stop commands). The DDS node maps crane_dds::* (idl/crane.idl) to these and back; field meanings
// and units are the IDL's. Value types, cheap to copy.

#include <any>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "crane/model/crane_states.h"

namespace crane::dispatch {

/// The time an event happens at, passed in (the core reads no clock).
struct Now {
  double mono_s = 0.0;        ///< monotonic seconds (timeouts, rates)
  std::int64_t wall_ns = 0;   ///< UNIX-epoch nanoseconds (the *_ns fields of a status)
};

/// A job's public state (crane_dds::JobState).
enum class JobState { kQueued, kPlanning, kExecuting, kSucceeded, kFailed, kRejected, kCancelled };
bool is_final(JobState state);
const char* to_string(JobState state);

struct JobRequest {
  std::string job_id;
  std::string crane_id;
  double target_position_m = 0.0;
  double cable_travel_m = 0.0;
  double cable_drop_m = 0.0;
  double max_speed_mps = 0.0;    ///< 0 = plant limit
  double alpha_s_per_rad = 0.0;  ///< 0 = plant default
  std::int32_t priority = 0;
  std::string submitter;
  double payload_mass_kg = 0.0;  ///< 0 = the plant model's payload
  double target_bridge_position_m = 0.0;  ///< a crane with a bridge: its target on the runway
  /// A transport order: both named (the plant's locations), the targets and cables then 0.
  std::string from_location, to_location;
  double load_height_m = 0.0;  ///< from the hook to the load's lowest point; 0 = crane.load_height_m
  bool is_order() const { return !from_location.empty() || !to_location.empty(); }
};

/// The steps of a transport order, in the order they run (crane_dds::OrderStep).
enum class OrderStep { kNone, kToPick, kAttach, kCarry, kRelease, kDone };
const char* to_string(OrderStep step);

struct PlanSummary {
  bool valid = false;
  double duration_s = 0.0;
  double peak_swing_rad = 0.0;
  double cruise_speed_mps = 0.0;
  double objective = 0.0;
  double tf1_s = 0.0;
  double tf2_s = 0.0;
};

struct MoveOutcome {
  bool valid = false;
  double final_position_m = 0.0;        ///< measured (telemetry) where the trolley ended [m]
  double final_position_error_m = 0.0;
  double max_swing_rad = 0.0;
  double residual_swing_rad = 0.0;
  double max_speed_mps = 0.0;
  std::uint32_t telemetry_samples = 0;
  double telemetry_gap_max_s = 0.0;
  double final_bridge_position_m = 0.0;  ///< measured where the bridge ended [m]
  double max_bridge_speed_mps = 0.0;
};

/// One finished step of a transport order.
struct StepReport {
  OrderStep step = OrderStep::kNone;
  std::int64_t finished_ns = 0;
  PlanSummary plan;      ///< the step's move (valid for kToPick and kCarry)
  MoveOutcome outcome;
};

struct JobStatus {
  std::string job_id;
  std::string crane_id;
  JobState state = JobState::kQueued;
  std::string reason_code;   ///< < 64 bytes
  std::string reason_text;   ///< < 256 bytes, valid UTF-8 (the core fits it)
  double progress = 0.0;
  std::int32_t queue_position = 0;
  std::int64_t submitted_ns = 0;
  std::int64_t started_ns = 0;
  std::int64_t finished_ns = 0;
  double start_position_m = 0.0;
  double target_position_m = 0.0;
  double start_bridge_position_m = 0.0;
  double target_bridge_position_m = 0.0;
  PlanSummary plan;
  MoveOutcome outcome;
  // A transport order (empty / kNone for a move of coordinates).
  std::string from_location, to_location;
  OrderStep step = OrderStep::kNone;
  bool load_on_hook = false;
  std::vector<StepReport> steps;  ///< finished steps, in order (at most 4)
};

/// kCancelJob and kEmergency arrive on crane/stop_command, kReset on crane/reset_command.
enum class StopKind { kCancelJob, kEmergency, kReset };

struct StopCommand {
  std::string crane_id;  ///< kEmergency: "" = every crane; kCancelJob: may be ""
  StopKind kind = StopKind::kCancelJob;
  std::string job_id;    ///< kCancelJob
  std::string submitter;
  std::int64_t issued_ns = 0;
};

struct PlanRequest {
  std::string job_id;
  std::string crane_id;
  double start_position_m = 0.0;
  double target_position_m = 0.0;
  double cable_start_m = 0.0;
  double cable_travel_m = 0.0;
  double cable_end_m = 0.0;
  double max_speed_mps = 0.0;    ///< resolved
  double alpha_s_per_rad = 0.0;  ///< resolved
  std::int32_t attempt = 1;
  double payload_mass_kg = 0.0;  ///< resolved
  double start_bridge_position_m = 0.0;
  double target_bridge_position_m = 0.0;
  double bridge_speed_max_mps = 0.0;  ///< resolved; 0: the crane has no bridge
  double load_height_m = 0.0;         ///< resolved: the load's (or the empty hook's) height below the hook
  double pendulum_offset_m = 0.0;     ///< the pendulum the swing is designed for: cable + this
};

/// A load attached to or released from a hook (crane/load_handling).
struct LoadHandling {
  std::string crane_id;
  std::string job_id;
  bool attached = true;  ///< false: released
  std::string who;
  std::int64_t issued_ns = 0;
};

/// The planner's answer. `payload` is the transport's own copy of the plan (the node stores a
/// std::shared_ptr<const crane_dds::Plan>): the core never reads it and hands it back unchanged in
/// the HandOverPlan effect, so the trajectory (up to 4096 samples) is neither converted nor copied.
struct Plan {
  std::string job_id;
  std::string crane_id;
  bool feasible = false;
  std::string reason_code;
  std::string reason_text;
  PlanSummary summary;  ///< valid is ignored (a feasible plan is valid)
  std::any payload;
};

/// What a controller reports, and how its last move ended: the one set (crane/model/crane_states.h).
using ControllerState = crane::ControllerState;
using MoveEnd = crane::MoveEnd;

/// What the dispatcher reads from a ControllerStatus.
struct ControllerReport {
  std::string crane_id;
  std::string job_id;
  ControllerState state = ControllerState::kIdle;
  double move_time_s = 0.0;
  double move_duration_s = 0.0;
  double max_swing_rad = 0.0;
  double residual_swing_rad = 0.0;
  std::string last_job_id;
  MoveEnd last_job_end = MoveEnd::kNone;
  double last_job_end_position_m = 0.0;
  double last_job_end_bridge_position_m = 0.0;
  bool trolley_at_rest = false;  ///< and the bridge
  bool supervised = false;  ///< it hears a dispatcher's heartbeat (and so accepts plans)
  std::uint32_t refusals = 0;
  std::string refused_job_id;
  std::string refusal_code;
  std::string refusal_text;
};

/// What the dispatcher reads from a Telemetry sample.
struct TelemetrySummary {
  std::string crane_id;
  double trolley_position_m = 0.0;
  double trolley_speed_mps = 0.0;
  double cable_length_m = 1.0;
  double cable_speed_mps = 0.0;
  double swing_rad = 0.0;
  double swing_rate_radps = 0.0;
  double bridge_position_m = 0.0;  ///< 0 without a bridge
  double bridge_speed_mps = 0.0;
  double swing_y_rad = 0.0;        ///< swing_rad is then θx
  double swing_y_rate_radps = 0.0;
};

/// A component of a crane whose loss DDS liveliness reported (the node identified it by its
/// writer's handle).
enum class Component { kSimulator, kController };

/// Reachability that only the transport can tell, refreshed every tick: a volatile sample
/// written to a reader that is not (or no longer) matched is lost, so the core sends a plan
/// request or hands over a plan only while the reader of the right process is matched.
struct Links {
  /// Planner id -> the plan-request reader of that planner's process is matched.
  std::map<std::string, bool> planner_reader_matched;
  /// Cranes whose controller's (the process that reports its status) execute reader is matched.
  std::set<std::string> controller_reader_matched;
};

/// The dispatcher's heartbeat content (crane_dds::DispatcherStatus without id, stamp, beat).
struct HeartbeatInfo {
  std::uint32_t jobs_active = 0;
  std::uint32_t jobs_queued = 0;
  std::vector<std::string> emergency_stopped_cranes;  ///< at most 64
};

}  // namespace crane::dispatch
