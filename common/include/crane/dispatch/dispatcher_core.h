#pragma once
// The dispatcher's job life cycle for every crane of a plant, free of DDS and of clocks: events
// in, effects out (crane/dispatch/effects.h). The DDS node (services/dispatcher) maps samples to
// these calls and the effects to writes; tests drive it with a fake clock.
//
// In:  on_request (a JobRequest), on_invalid_request (one the transport's validation refused, its
//      job id echoable), on_plan (the planner's answer), on_controller_report, on_telemetry,
//      on_stop (cancel / emergency stop / reset), on_planner_heartbeat, on_component_lost
//      (liveliness, by writer handle in the node), tick (every ~20 ms, with the Links only the
//      transport knows), on_lookup (the job store's answer to a LookupJob), restore (the store's
//      records at start-up). Every call gets the time.
// Out: the Effects of the event: statuses, plan requests, plan hand-overs, stop commands, store
//      records and lookups, log lines. heartbeat() is the content of the 10 Hz DispatcherStatus.
// State: per job its request, status and Phase; per crane (lane) its queue (priority, then
//      arrival), the job it runs, its components' health (newest telemetry, controller report,
//      liveliness), the measurements of the running move, and its emergency-stop latch.
//
// Phases of a job: one at a time, the graph and what each waits for in crane/dispatch/phase.h
// (set_phase checks every change against its table; a status's state is derived from the phase).
//
// Transitions (reason codes in brackets):
//   new          -> Queued | Rejected [bad_job_id bad_crane_id bad_field unknown_crane
//                   emergency_stopped not_finite bad_speed_limit bad_alpha beyond_rail
//                   cable_out_of_range ... queue_full]   (an id that cannot be echoed: dropped)
//   Queued       -> AwaitingRest (crane free, components up, controller idle, not latched)
//                 | Cancelled [cancelled emergency_stop]
//   AwaitingRest -> Planning | Rejected [crane_not_at_rest (kRestWaitS), task codes]
//                 | Failed [planner_unreachable (kLinkWaitS), *_lost] | Cancelled
//   Planning     -> HandingOver | Rejected [planner's code, move_too_long] | AwaitingRest (retry)
//                 | Failed [planner_timeout, *_lost] | Cancelled
//   HandingOver  -> Executing | Failed [controller_unreachable (kLinkWaitS), *_lost] | Cancelled
//   Executing    -> Succeeded | Failed [tolerance no_telemetry controller_timeout simulator_lost
//                   controller_lost plan_rejected_by_controller] | Stopping | OutOfContact
//                 | Cancelled [stopped] (the controller reports its own stop, at rest)
//   Stopping     -> Cancelled [cancelled emergency_stop stopped] (trolley at rest, outcome
//                   measured; emergency_stop only once the controller reports kEmergencyStop)
//                 | Cancelled [emergency_stop_unconfirmed] (the move ended, the controller never
//                   reported the emergency stop within kEstopConfirmS)
//                 | Failed [stop_not_confirmed (kStopConfirmS), *_lost] | OutOfContact
//   OutOfContact -> Executing | Stopping | Succeeded | Failed [supervision_lost controller_lost
//                   simulator_lost tolerance] | Cancelled
// A final job keeps its status; a repeated job id gets it back and never runs twice.
//
// Emergency stop (StopCommand kEmergency for a crane or "" = all): latches the crane until a
// kReset for it, which is accepted only while the crane's telemetry shows the trolley at rest:
// the newest sample at the reset, or, when that one still shows it moving, the first that
// arrives after the reset (the dispatcher reads the down-sampled monitor stream, whose newest
// sample can be a period old), at most kResetWaitS later (then the newest one). A trolley that
// moves once the crane's controller, which had reported its emergency stop, reports it released
// (it releases only at rest, on its own full-rate telemetry) moves under the controller's idle
// hold: the reset is accepted (the same reset can reach the dispatcher after the controller).
// While latched: queued jobs and a job that has not moved are Cancelled [emergency_stop], a
// moving one goes Stopping, new jobs are Rejected [emergency_stopped], and the crane is listed in
// heartbeat().emergency_stopped_cranes. A controller reporting kEmergencyStop latches the crane too
// (except within kResetGraceS after an accepted reset: the controller resets on the same command),
// and no job starts on a crane whose controller reports kEmergencyStop. The latch is stored.
//
// Job store (when enabled): an accept record per queued job, a start record before each
// hand-over, a final record per final job (rejections included), estop / reset records.
// restore() takes what the store returns (live jobs, latches, the newest final jobs): final
// jobs keep their status, accepted jobs are queued again, started ones fail
// [dispatcher_restarted] (never run again: the move may have happened), latches are set again;
// every status is re-published.
//
// Files: dispatcher_core.cpp (set-up, ticks, observers), intake.cpp (requests, store lookups),
// scheduling.cpp (a lane's queue to a plan handed over), execution.cpp (following the move),
// health.cpp (components, loss of contact), stops.cpp (cancel, emergency stop, latch, reset),
// endings.cpp (final states, statuses), restore.cpp (start-up from the store); the lane
// (crane/dispatch/lane.h), the phase graph (phase.h), a request resolved against the plant
// (resolve.h).
//
// Memory: the live jobs, plus the newest kRetainedFinalStatuses final jobs (whose statuses the
// status topic keeps). An older final job is forgotten here; with the store enabled a request
// for an id the core does not hold is looked up in the store first (LookupJob, answered by
// on_lookup): a known id gets its stored status back and never runs twice, for as long as the
// store keeps it (dispatcher.retention_days). Without a store a forgotten id is a new job.

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/dispatch/effects.h"
#include "crane/dispatch/lane.h"
#include "crane/dispatch/phase.h"
#include "crane/dispatch/resolve.h"
#include "crane/dispatch/store_records.h"
#include "crane/dispatch/types.h"
#include "crane/util/expected.h"

namespace crane::dispatch {

class DispatcherCore {
 public:
  static constexpr double kRestWaitS = 10.0;     ///< crane not at rest within: rejected
  static constexpr double kPlanTimeoutS = 10.0;  ///< per plan request attempt
  static constexpr int kPlanAttempts = 2;
  static constexpr double kStopConfirmS = 15.0;  ///< a stop the controller never confirms: failed
  /// A move that ended while its emergency stop was asked, without the controller ever reporting
  /// kEmergencyStop: the job ends cancelled "emergency_stop_unconfirmed" after this long.
  static constexpr double kEstopConfirmS = 2.0;
  /// A live planner whose reader never matches, a controller whose execute reader never
  /// matches: the job fails planner_unreachable / controller_unreachable after this long.
  static constexpr double kLinkWaitS = 10.0;
  /// After an accepted reset, a controller still reporting its emergency stop this long
  /// (it resets on the same command) does not latch the crane again.
  static constexpr double kResetGraceS = 1.0;
  /// A reset waits at most this long for a telemetry sample newer than itself.
  static constexpr double kResetWaitS = 0.25;
  /// A cancel / emergency stop repeated to a controller still tracking the job after this long.
  static constexpr double kStopRepeatS = 0.5;
  /// A planner silent this long is forgotten (the node forgets its writers as late).
  static constexpr double kForgetPlannerS = 60.0;
  /// Progress statuses of an executing job, at most this often.
  static constexpr double kProgressPeriodS = 0.2;
  /// Final jobs kept in memory and their statuses on the transient-local status topic (older
  /// ones: RetireStatus, and forgotten).
  static constexpr std::size_t kRetainedFinalStatuses = 1000;
  /// Requests waiting for a store lookup; beyond it a new id is rejected "dispatcher_busy".
  static constexpr std::size_t kMaxPendingLookups = 10000;
  /// Carry routes whose check (an order's admission) is kept; beyond it the kept ones are dropped.
  static constexpr std::size_t kRouteChecksKept = 256;

  /// `store`: emit store records and look unknown ids up (dispatcher.job_store set).
  DispatcherCore(const config::PlantConfig& config, bool store);

  /// Rebuilds the jobs and latches the store holds (jobs in arrival order) at start-up.
  Effects restore(const StoredState& stored, Now now);
  /// The store's answer to LookupJob{job_id}: the job, final, or nullopt (unknown, or not final).
  Effects on_lookup(const std::string& job_id, const std::optional<StoredJob>& stored, Now now);
  /// The store could not answer LookupJob{job_id}: the request is rejected "job_store_error" and
  /// not remembered (a retry is looked up again); it never runs without the answer.
  Effects on_lookup_failed(const std::string& job_id, const Error& error, Now now);

  Effects on_request(const JobRequest& request, Now now);
  /// A request the transport's validation refused with `error` (its job id echoable): rejected
  /// with the error's code and message, unless the id is known (then its status is re-sent).
  Effects on_invalid_request(const JobRequest& request, const Error& error, Now now);
  Effects on_plan(const Plan& plan, Now now);
  Effects on_controller_report(const ControllerReport& report, Now now);
  Effects on_telemetry(const TelemetrySummary& telemetry, Now now);
  Effects on_stop(const StopCommand& stop, Now now);
  Effects on_planner_heartbeat(const std::string& planner_id, Now now);
  /// A load attached or released (crane/load_handling): taken for the order waiting for it on that
  /// crane (its job id, the step's action), ignored (logged) otherwise.
  Effects on_load_handling(const LoadHandling& confirmation, Now now);
  Effects on_component_lost(const std::string& crane_id, Component component, Now now);
  Effects tick(Now now, const Links& links);
  /// The adapter is about to hand over the plan of `job_id` (a HandOverPlan effect whose store
  /// record is now durable). False: do not, the job has moved on meanwhile (a stop came first,
  /// or it failed): the plan must never reach the controller.
  bool on_hand_over(const std::string& job_id, Now now);

  HeartbeatInfo heartbeat() const;

  // Observers (tests, logs).
  const JobStatus* status(const std::string& job_id) const;
  std::optional<Phase> phase(const std::string& job_id) const;
  bool emergency_stopped(const std::string& crane_id) const;
  std::size_t jobs() const { return jobs_.size(); }
  std::size_t pending_lookups() const { return lookups_.size(); }
  /// Phase changes the phase graph does not allow (each also logged as an error): 0, or a bug.
  std::size_t illegal_transitions() const { return illegal_transitions_; }

 private:
  struct StopRequest {
    StopKind kind = StopKind::kCancelJob;
    std::string code, text;   ///< the final reason once the trolley is at rest
    double at_s = 0.0;        ///< when the stop was received
    double repeated_s = 0.0;  ///< when it was last repeated to the controller
  };
  struct Job {
    JobRequest request;
    JobStatus status;  ///< status.state follows the phase (set_phase)
    Phase phase = Phase::kQueued;
    std::uint64_t order = 0;
    ResolvedJob resolved;        ///< the request resolved against the plant (admit, restore)
    double phase_start_s = 0.0;  ///< monotonic, when the current phase (or attempt) began
    int plan_attempts = 0;
    bool controller_seen = false;  ///< the controller reported this job
    double last_controller_s = 0.0;
    double last_progress_s = 0.0;
    std::uint32_t refusals_at_handover = 0;
    std::optional<Plan> plan;
    std::optional<StopRequest> stop;
    double out_of_contact_s = 0.0;  ///< OutOfContact: when the loss was noticed
    double contact_back_s = 0.0;    ///< OutOfContact: when both streams came back (0: not yet)
    /// The move of the job (or of the order's step) at the planner and the controller: the job
    /// id, or "<job id>/to_pick", "<job id>/carry"; and where it ends (the outcome's target).
    std::string move_id;
    double target_x_m = 0.0, target_y_m = 0.0;
  };
  /// What the job's (or its order step's) move is planned for.
  struct MoveTarget {
    std::string move_id;
    double x_m = 0.0, y_m = 0.0;
    double cable_travel_m = 0.0;  ///< 0: the planner chooses (an order's move)
    double cable_end_m = 0.0;
    double payload_mass_kg = 0.0, load_height_m = 0.0, pendulum_offset_m = 0.0;
  };

  // intake (intake.cpp)
  /// A request for an id not in memory: looked up in the store first (true), or not (false).
  bool look_up(const JobRequest& request, const std::optional<Error>& invalid, Now now, Effects& out);
  void take_new(const JobRequest& request, Now now, Effects& out);
  void take_invalid(const JobRequest& request, const Error& error, Now now, Effects& out);
  /// The one way a Job comes to be: `request` (its ids already checked or cleared), numbered in
  /// arrival order, its status echoing the request. Stored under its job id.
  Job& new_job(const JobRequest& request, std::int64_t submitted_ns);
  /// A job the store holds as final, back in memory with its stored status.
  Job& take_final(const StoredJob& stored);
  Effects admit(Job& job, Now now);
  std::optional<Error> validate(const Lane& lane, Job& job) const;
  // scheduling (scheduling.cpp)
  void pump(Lane& lane, Now now, Effects& out);
  void advance(Lane& lane, Job& job, Now now, Effects& out);
  void advance_awaiting_rest(Lane& lane, Job& job, Now now, Effects& out);
  void advance_handing_over(Lane& lane, Job& job, Now now, Effects& out);
  bool planner_reachable(double now_s) const;
  // transport orders (orders.cpp)
  MoveTarget move_target(const Job& job) const;
  /// An order's move completed within tolerance: its step's report, then the wait for the load.
  void order_move_done(Lane& lane, Job& job, Now now, Effects& out);
  /// AwaitingLoad: the dwell of a simulated plant, the confirmation's timeout.
  void advance_awaiting_load(Lane& lane, Job& job, Now now, Effects& out);
  void take_load(Lane& lane, Job& job, const LoadHandling& confirmation, Now now, Effects& out);
  /// An order's admission: the carry has a route over the floor (no_route otherwise).
  std::optional<Error> check_order_route(const Lane& lane, const Job& job) const;
  /// For an ended order: where the load is ("" when it is not on the hook).
  std::string load_note(const Lane* lane, const Job& job) const;
  // execution (execution.cpp)
  void follow_report(Lane& lane, Job& job, Now now, Effects& out);
  void advance_moving(Lane& lane, Job& job, Now now, Effects& out);
  /// Ends a move the controller reports over (`end`) with its final state; `lost_for`: after a
  /// loss of contact (texts say so; a stop without a cancel is the supervision-loss policy).
  void conclude(Lane& lane, Job& job, MoveEnd end, Now now, Effects& out, const std::string* lost_for = nullptr);
  // health (health.cpp)
  bool check_components(Lane& lane, Job& job, Now now, Effects& out);
  /// The lane's missing component ("" when up); `need_planner`: a live planner counts too.
  std::string missing_component(const Lane& lane, bool need_planner, double now_s) const;
  void reconcile_contact(Lane& lane, Job& job, Now now, Effects& out);
  // stops (stops.cpp)
  void stop_job(Lane& lane, Job& job, StopKind kind, const std::string& code, const std::string& text, Now now,
                Effects& out);
  void latch(Lane& lane, const std::string& by, Now now, Effects& out);
  /// The job's stop is an emergency stop that the crane's controller does not report.
  bool emergency_unconfirmed(const Lane& lane, const Job& job) const;
  void reset(Lane& lane, const StopCommand& stop, Now now, Effects& out);
  /// Accepts or refuses a reset on the lane's newest telemetry.
  void judge_reset(Lane& lane, const StopCommand& stop, Now now, Effects& out);
  void check_latch_agreement(Lane& lane, Now now, Effects& out);
  // endings (endings.cpp)
  void fill_outcome(const Lane& lane, Job& job) const;
  void finish(Lane* lane, Job& job, Phase phase, const std::string& code, const std::string& text, Now now,
              Effects& out);
  /// Moves `job` to `phase` (checked against the phase graph) and its status's state with it.
  void set_phase(Job& job, Phase phase, double now_s, Effects& out);
  void publish(const Job& job, Effects& out) const;
  void publish_queue_positions(Lane& lane, Effects& out);
  void remember_final(const std::string& job_id, Effects& out);
  // the rest (dispatcher_core.cpp)
  /// A component (simulator, controller, planner) silent this long is missing: half of
  /// dispatcher.component_timeout_s, several of its report periods, so that the loss is
  /// detected within the timeout.
  double silent_after_s() const { return config_.dispatcher.component_timeout_s * 0.5; }
  void log(const std::string& lane, Severity severity, const std::string& line, Effects& out) const;
  void record(const std::string& lane, Expected<std::string> record, Effects& out);
  Lane* lane_of(const std::string& crane_id);
  const Lane* lane_of(const std::string& crane_id) const;
  std::string lane_key(const std::string& crane_id) const;

  config::PlantConfig config_;
  bool store_ = false;
  std::map<std::string, Job> jobs_;  ///< live jobs and the newest final ones (final_order_)
  struct PendingLookup {
    JobRequest request;
    std::optional<Error> invalid;  ///< the transport's validation refused it
  };
  std::map<std::string, PendingLookup> lookups_;  ///< job id -> the request waiting for the store
  std::map<std::string, Lane> lanes_;
  std::map<std::string, double> planner_beats_;  ///< planner id -> monotonic time of its last beat
  Links links_;                                   ///< as of the last tick
  std::uint64_t next_order_ = 0;
  std::size_t illegal_transitions_ = 0;
  std::deque<std::string> final_order_;  ///< final jobs in memory and on the status topic, oldest first
  /// check_order_route's answers by crane, places, load height, speed limit and α: a plant's
  /// orders repeat a few routes, and planning one takes milliseconds of the event loop.
  mutable std::map<std::string, std::optional<Error>> route_checks_;
};

}  // namespace crane::dispatch
