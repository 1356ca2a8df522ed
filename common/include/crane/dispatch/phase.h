#pragma once
// The phase of one job in the dispatcher, and the graph of the phases: which phase may follow
// which. DispatcherCore::set_phase checks every change against this table (an illegal one is
// logged as an error and counted: the tests fail on it), and the JobState a status publishes is
// derived from the phase alone (public_state).
//
//   Phase          waits for / does                                              publishes
//   Queued         accepted, in its crane's queue                                QUEUED
//   AwaitingRest   the crane's turn: waits for the crane at rest and a planner   PLANNING
//                  whose reader is matched, then sends the plan request
//   Planning       plan request sent, waits for the plan                         PLANNING
//   HandingOver    feasible plan in hand, waits for the controller's reader      PLANNING
//   Executing      start record written, plan handed over, the controller tracks EXECUTING
//   Stopping       a cancel / emergency stop of the running move: waits until    EXECUTING
//                  the controller reports the trolley at rest ("stopping")
//   OutOfContact   controller and telemetry both silent during the move          EXECUTING
//                  ("link_lost"): waits for contact, then the controller's report
//                  says how the move ended
//   AwaitingLoad   a transport order between its moves: at the pick location     EXECUTING
//                  waiting for the load's attach confirmation, at the drop
//                  location for its release (crane/load_handling, or the dwell)
//   Succeeded / Failed / Rejected / Cancelled                                     final
//
// The transitions (kTransitions in phase.cpp; reason codes in common/include/crane/dispatch/
// dispatcher_core.h):
//   Queued       -> AwaitingRest | Rejected | Cancelled | Failed (restored, its crane gone)
//   AwaitingRest -> Planning | Rejected | Failed | Cancelled
//   Planning     -> HandingOver | AwaitingRest (ask again) | Rejected | Failed | Cancelled
//   HandingOver  -> Executing | Failed | Cancelled
//   Executing    -> Stopping | OutOfContact | Succeeded | Failed | Cancelled | AwaitingLoad (an
//                   order's move done)
//   Stopping     -> OutOfContact | Cancelled | Failed
//   OutOfContact -> Executing | Stopping | Succeeded | Failed | Cancelled | AwaitingLoad
//   AwaitingLoad -> AwaitingRest (attached: the carry) | Succeeded (released) | Failed | Cancelled
// A final phase has no successor. A job enters the graph at Queued (a new request: Rejected
// straight from there when it is refused) or, when the store restores it, at its stored phase.

#include "crane/dispatch/types.h"

namespace crane::dispatch {

enum class Phase {
  kQueued,
  kAwaitingRest,
  kPlanning,
  kHandingOver,
  kExecuting,
  kStopping,
  kOutOfContact,
  kAwaitingLoad,
  kSucceeded,
  kFailed,
  kRejected,
  kCancelled,
};

const char* to_string(Phase phase);
/// The JobState a job in `phase` publishes.
JobState public_state(Phase phase);
/// The phase a stored or looked-up job is in: its final phase, or Queued for a live state.
Phase phase_of(JobState state);
/// The phase graph: may a job go from `from` to `to`?
bool transition_allowed(Phase from, Phase to);
/// The move may be under way: the plan was handed over and the job has not ended.
bool is_moving(Phase phase);
bool is_final(Phase phase);

}  // namespace crane::dispatch
