#pragma once
// Every reason code the system puts on the bus, in one list: the `reason_code` of a JobStatus
// (and of a Plan, which the dispatcher passes on as the job's), and the `refusal_code` of a
// ControllerStatus. A plant MES reads these strings; they are part of the contract
// (idl/crane.idl). The one table for people is idl/README.md, "Reason codes", and a unit test
// (tests/unit/reason_codes_test.cpp) fails when that table and this list differ, or when the
// sources emit a code that is not listed here.
//
// Each entry says who sets the code, the job state that carries it, and what it means.
//  - set_by: the component that decides it. `kTransport` is the bus's own check of a sample
//    (dds::validate, services/dds_common/src/validate.cpp), which the dispatcher then reports.
//    A code the dispatcher and the planner both check (the planner answers requests from any
//    dispatcher) names both.
//  - job_state: the JobState of the status that carries it; "" when no job status carries it
//    (a refusal the controller reports, a request that cannot be answered).
//
// A code is at most bounds::kIdBytes bytes of lower-case letters, digits and '_'.

#include <array>
#include <string_view>

namespace crane::dispatch {

/// Who decides a reason code (a set: a code may be decided in more than one place).
enum class SetBy : unsigned {
  kDispatcher = 1U << 0U,
  kPlanner = 1U << 1U,
  kController = 1U << 2U,
  kTransport = 1U << 3U,
};

constexpr SetBy operator|(SetBy a, SetBy b) {
  return static_cast<SetBy>(static_cast<unsigned>(a) | static_cast<unsigned>(b));
}

/// True when `set` holds `one`.
constexpr bool has(SetBy set, SetBy one) { return (static_cast<unsigned>(set) & static_cast<unsigned>(one)) != 0U; }

/// One reason code: the string on the bus, who sets it, the job state of the status that
/// carries it ("" for none) and its meaning for people.
struct ReasonCode {
  std::string_view code;
  SetBy set_by;
  std::string_view job_state;
  std::string_view meaning;
};

inline constexpr SetBy kDispatcher = SetBy::kDispatcher;
inline constexpr SetBy kPlanner = SetBy::kPlanner;
inline constexpr SetBy kController = SetBy::kController;
inline constexpr SetBy kTransport = SetBy::kTransport;

/// Every reason code, in the order of a job's life: intake, planning, hand-over, the move, its end.
inline constexpr std::array kReasonCodes{
    // ---- intake: the request itself
    ReasonCode{"bad_job_id", kTransport, "",
               "the request's job_id is empty, too long, not UTF-8 or holds a control character; the "
               "request is dropped and logged, and no status is published (it would need that id as its key)"},
    ReasonCode{"bad_crane_id", kTransport | kDispatcher, "REJECTED",
               "the request's crane_id is empty, too long, not UTF-8 or holds a control character (the "
               "status carries no crane id)"},
    ReasonCode{"bad_field", kTransport | kDispatcher, "REJECTED",
               "another field of the request failed the bus's bounds: a number not finite or out of range, a "
               "submitter too long, not UTF-8 or with a control character; reason_text names the field"},
    ReasonCode{"dispatcher_busy", kDispatcher, "REJECTED",
               "more than 10 000 requests wait for the job store; try again later"},
    ReasonCode{"job_store_error", kDispatcher, "REJECTED",
               "the job store could not say whether the id ran before; not remembered, so a retry is looked up "
               "again"},
    ReasonCode{"unknown_crane", kDispatcher | kPlanner, "REJECTED", "crane_id names no crane of the plant"},
    ReasonCode{"emergency_stopped", kDispatcher, "REJECTED",
               "the crane's emergency-stop latch is set at the dispatcher; no job is taken until a reset"},
    ReasonCode{"not_finite", kDispatcher | kPlanner, "REJECTED",
               "a number of the job is not finite (on the bus such a request is already bad_field)"},
    ReasonCode{"bad_speed_limit", kDispatcher | kPlanner, "REJECTED",
               "max_speed_mps is negative, not finite or above the crane's trolley_speed_max_mps"},
    ReasonCode{"bad_alpha", kDispatcher | kPlanner, "REJECTED",
               "alpha_s_per_rad is negative, not finite or above planner.alpha_max"},
    ReasonCode{"overload", kDispatcher, "REJECTED",
               "payload_mass_kg is negative or above the crane's rated load crane.payload_max_kg"},
    ReasonCode{"queue_full", kDispatcher, "REJECTED", "the crane already has dispatcher.queue_limit jobs queued"},
    // ---- a transport order's places (interface version 7)
    ReasonCode{"bad_order", kDispatcher, "REJECTED",
               "an order names one location (from_location or to_location) without the other"},
    ReasonCode{"unknown_location", kDispatcher, "REJECTED", "an order names a location the plant file does not list"},
    ReasonCode{"unreachable_location", kDispatcher, "REJECTED",
               "an order's location lies beyond the crane's rail or runway, or its cable beyond the crane's hoist"},
    ReasonCode{"no_route", kDispatcher | kPlanner, "REJECTED",
               "no way over or round the blocked regions keeps the load the clearance above them; reason_text "
               "names the region in the way"},
    // ---- the task, checked when the job's turn comes (dispatcher) and by the planner
    ReasonCode{"beyond_rail", kDispatcher | kPlanner, "REJECTED",
               "the start or the target lies outside the crane's rail [rail_min_m, rail_max_m]"},
    ReasonCode{"beyond_runway", kDispatcher | kPlanner, "REJECTED",
               "the bridge's start or target lies outside the crane's runway [runway_min_m, runway_max_m] "
               "(interface version 6)"},
    ReasonCode{"no_bridge", kDispatcher | kPlanner, "REJECTED",
               "a job names a bridge target (target_bridge_position_m not 0) for a crane without a bridge, or a "
               "planner's plant disagrees with the request about the crane's bridge (interface version 6)"},
    ReasonCode{"cable_out_of_range", kDispatcher | kPlanner, "REJECTED",
               "a cable length (pick, travel, drop) lies outside [cable_min_m, cable_max_m]"},
    ReasonCode{"crane_not_at_rest", kDispatcher, "REJECTED",
               "the crane's telemetry and its controller did not both report the trolley at rest within 10 s "
               "of the job's turn"},
    ReasonCode{"attach_timeout", kDispatcher, "FAILED",
               "an order waited orders.confirm_timeout_s at its pick location without the load's attach "
               "confirmation (crane/load_handling); nothing is on the hook"},
    ReasonCode{"release_timeout", kDispatcher, "FAILED",
               "an order waited orders.confirm_timeout_s at its drop location without the load's release "
               "confirmation; the load is still on the hook"},
    ReasonCode{"planner_timeout", kDispatcher, "FAILED", "no plan after 2 plan requests of 10 s each"},
    ReasonCode{"planner_unreachable", kDispatcher, "FAILED",
               "a planner is alive but its plan-request reader did not match within 10 s; the queue moves on"},
    // ---- planning
    ReasonCode{"infeasible", kPlanner, "REJECTED",
               "no plan meets the crane's limits (reason_text names the constraint), or the plan would be "
               "outside the interface's bounds"},
    ReasonCode{"move_too_long", kDispatcher | kPlanner, "REJECTED",
               "the move would take longer than dispatcher.max_move_s (default 300 s)"},
    ReasonCode{"bad_bounds", kPlanner, "REJECTED",
               "the planner's search box for the acceleration time is empty (the plant's planner settings "
               "leave no room)"},
    ReasonCode{"planner_error", kPlanner, "REJECTED", "the planner ran out of memory while planning the job"},
    // ---- hand-over to the controller
    ReasonCode{"controller_unreachable", kDispatcher, "FAILED",
               "the crane's controller did not match, hear the dispatcher's heartbeat or become idle within 10 s"},
    ReasonCode{"plan_rejected_by_controller", kController, "FAILED",
               "the controller refused the plan (its checks against its own crane, or no telemetry within its "
               "wait); reason_text is its refusal_text. Also the controller's refusal_code"},
    ReasonCode{"reset_refused", kController, "",
               "a ControllerStatus refusal_code, never a job's: the controller refused a reset because the trolley "
               "still moves or it has no fresh telemetry"},
    // ---- the move
    ReasonCode{"stopping", kDispatcher, "EXECUTING",
               "a cancel or emergency stop is bringing the trolley to rest; the final status follows at rest"},
    ReasonCode{"link_lost", kDispatcher, "EXECUTING",
               "the crane's controller and telemetry went silent together (a cut link, a lost crane host); the "
               "crane may still move, the job ends when contact is back"},
    ReasonCode{"controller_timeout", kDispatcher, "FAILED",
               "the controller is alive but reported nothing on this job for 2 x dispatcher.component_timeout_s "
               "+ 1 s"},
    ReasonCode{"simulator_lost", kDispatcher, "FAILED",
               "the crane's telemetry stopped (or the controller reported CONTROLLER_FAULT, or abandoned the move) "
               "while the job was planning or executing"},
    ReasonCode{"controller_lost", kDispatcher, "FAILED",
               "the crane's controller went away while the job was planning or executing, or no longer knows "
               "the job once contact is back (it restarted)"},
    ReasonCode{"planner_lost", kDispatcher, "FAILED", "the planner's heartbeat stopped while it planned the job"},
    ReasonCode{"supervision_lost", kDispatcher, "FAILED",
               "contact was lost and the controller stopped the move swing-free, as controller.on_supervision_loss "
               "(stop) says; the outcome's final position is where the crane stopped"},
    ReasonCode{"dispatcher_restarted", kDispatcher, "FAILED",
               "the dispatcher restarted while the job was executing (or its crane is no longer in the plant); "
               "never run again, since the move may have happened"},
    // ---- the end
    ReasonCode{"no_telemetry", kDispatcher, "FAILED", "no telemetry arrived during the move"},
    ReasonCode{"tolerance", kDispatcher, "FAILED",
               "the final position error exceeds dispatcher.position_tolerance_m"},
    ReasonCode{"cancelled", kDispatcher, "CANCELLED", "cancelled by a STOP_CANCEL_JOB naming the job"},
    ReasonCode{"stopped", kDispatcher, "CANCELLED",
               "the controller stopped the move by itself (a cancel the dispatcher had not read yet, a protective "
               "stop, its shutdown)"},
    ReasonCode{"emergency_stop", kDispatcher, "CANCELLED",
               "an emergency stop, confirmed by the controller; or the job was queued or had not moved yet when "
               "the crane was latched (also by a restarted dispatcher's stored latch)"},
    ReasonCode{"emergency_stop_unconfirmed", kDispatcher, "CANCELLED",
               "an emergency stop the controller did not confirm within 2 s; the move ended without it and the "
               "crane stays latched at the dispatcher (interface version 5)"},
    ReasonCode{"stop_not_confirmed", kDispatcher, "FAILED",
               "the controller did not confirm a stop within 15 s; reason_text has the measured trolley speed"},
};

/// The entry of `code`, or nullptr when the system never sets it.
constexpr const ReasonCode* find_reason_code(std::string_view code) {
  for (const auto& r : kReasonCodes) {
    if (r.code == code) return &r;
  }
  return nullptr;
}

}  // namespace crane::dispatch
