#pragma once
// What the dispatcher core asks its adapter to do. Every core call returns the effects of that
// event, in order; the adapter (the DDS node) turns them into writes.
//
// Ordering: effects carry the `lane` (crane id) they belong to. The effects of one lane must be
// applied in order, and an effect that follows a StoreAppend of its lane must not be applied
// before that record is on disk (a plan is handed over only after its start record is durable, a
// job's `queued` status only after its accept record). Effects of other lanes do not wait, and
// Log / SendStop effects never wait for the disk (dispatch::EffectQueue implements this).

#include <string>
#include <variant>
#include <vector>

#include "crane/dispatch/types.h"
#include "crane/util/severity.h"

namespace crane::dispatch {

/// Publish a job's status (crane/job_status).
struct PublishStatus {
  JobStatus status;
};
/// Stop keeping a final status on the (transient-local) status topic: the oldest beyond
/// DispatcherCore::kRetainedFinalStatuses (the core forgets it too; the job store keeps it).
struct RetireStatus {
  std::string job_id;
};
/// Ask the planner for a plan (crane/plan_request).
struct SendPlanRequest {
  PlanRequest request;
};
/// Hand a plan to the crane's controller (crane/execute): `payload` as received in Plan.
struct HandOverPlan {
  std::string job_id;
  std::string crane_id;
  std::any payload;
};
/// Send a stop command (crane/stop_command), e.g. a cancel repeated to a controller that started
/// the job after the cancel.
struct SendStop {
  StopCommand command;
};
/// Confirm a load attached or released (crane/load_handling): a simulated plant's dwell is over
/// (orders.load_handling: dwell), the dispatcher confirms in the plant's place.
struct SendLoadHandling {
  LoadHandling confirmation;
};
/// Append one record to the job store (durably; crane/dispatch/store_records.h).
struct StoreAppend {
  std::string record;
};
/// Look a job id up in the job store (a request for an id the core no longer holds in memory):
/// the adapter answers with DispatcherCore::on_lookup. Holds nothing back.
struct LookupJob {
  std::string job_id;
};
/// A line for the service log (without the "crane-dispatcher: " prefix), with its severity.
struct Log {
  std::string line;
  Severity severity = Severity::kInfo;
};

using Action = std::variant<PublishStatus, RetireStatus, SendPlanRequest, HandOverPlan, SendStop, SendLoadHandling,
                            StoreAppend, LookupJob, Log>;

struct Effect {
  std::string lane;  ///< crane id of a plant crane, or "" (requests for no crane of the plant)
  Action action;
};

using Effects = std::vector<Effect>;

}  // namespace crane::dispatch
