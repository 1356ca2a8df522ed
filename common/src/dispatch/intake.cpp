// The dispatcher core's intake: job requests (valid or refused by the transport), the store
// lookups of ids it no longer holds, and the admission of a job into its crane's queue.

#include <utility>

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"
#include "crane/dispatch/store_records.h"

namespace crane::dispatch {

using namespace rules;

Effects DispatcherCore::on_request(const JobRequest& request, Now now) {
  Effects out;
  if (auto problem = text::text_problem(request.job_id, kIdBytes, false)) {
    // (dds::Reader refuses these before they get here; belt and braces.) Nothing to answer to.
    log("", Severity::kWarn,
        "job request with an unusable job id dropped (" + *problem + "): '" + text::printable(request.job_id, 64) +
            "'",
        out);
    return out;
  }
  if (auto it = jobs_.find(request.job_id); it != jobs_.end()) {
    publish(it->second, out);  // idempotent: the same status back, never run twice
    return out;
  }
  if (!look_up(request, std::nullopt, now, out)) take_new(request, now, out);
  return out;
}

Effects DispatcherCore::on_invalid_request(const JobRequest& request, const Error& error, Now now) {
  Effects out;
  if (!text::is_clean_text(request.job_id, kIdBytes, false)) {
    log("", Severity::kWarn, "invalid job request dropped (job id not echoable): " + safe(error.code, kIdBytes), out);
    return out;
  }
  if (auto it = jobs_.find(request.job_id); it != jobs_.end()) {
    publish(it->second, out);  // a restarted dispatcher handed the same request again
    return out;
  }
  if (!look_up(request, error, now, out)) take_invalid(request, error, now, out);
  return out;
}

DispatcherCore::Job& DispatcherCore::new_job(const JobRequest& request, std::int64_t submitted_ns) {
  Job job;
  job.request = request;
  job.order = next_order_++;
  job.status.job_id = request.job_id;
  job.status.crane_id = request.crane_id;
  job.status.target_position_m = echo(request.target_position_m);
  job.status.target_bridge_position_m = echo(request.target_bridge_position_m);
  job.status.from_location = request.from_location;
  job.status.to_location = request.to_location;
  job.status.submitted_ns = submitted_ns;
  job.move_id = request.job_id;
  job.target_x_m = job.status.target_position_m;
  job.target_y_m = job.status.target_bridge_position_m;
  job.status.state = public_state(job.phase);
  return jobs_.insert_or_assign(request.job_id, std::move(job)).first->second;
}

// ------------------------------------------------------------------------------ store lookups

bool DispatcherCore::look_up(const JobRequest& request, const std::optional<Error>& invalid, Now now, Effects& out) {
  if (!store_) return false;
  if (lookups_.count(request.job_id)) return true;  // the same id again: one answer will do
  if (lookups_.size() >= kMaxPendingLookups) {
    JobRequest id_only;
    id_only.job_id = request.job_id;
    finish(nullptr, new_job(id_only, now.wall_ns), Phase::kRejected, "dispatcher_busy",
           std::to_string(lookups_.size()) + " job requests wait for the job store; try again later", now, out);
    return true;
  }
  lookups_.emplace(request.job_id, PendingLookup{request, invalid});
  out.push_back({"", LookupJob{request.job_id}});
  return true;
}

Effects DispatcherCore::on_lookup(const std::string& job_id, const std::optional<StoredJob>& stored, Now now) {
  Effects out;
  auto pending = lookups_.find(job_id);
  if (pending == lookups_.end()) return out;
  const PendingLookup waiting = std::move(pending->second);
  lookups_.erase(pending);
  if (jobs_.count(job_id)) {  // answered meanwhile (a restore, say): the status it has
    publish(jobs_.at(job_id), out);
    return out;
  }
  if (stored && stored->final && stored->request.job_id == job_id) {
    // A job that ended long ago: its stored status again, never run twice.
    take_final(*stored);
    publish(jobs_.at(job_id), out);
    remember_final(job_id, out);
    return out;
  }
  if (waiting.invalid) {
    take_invalid(waiting.request, *waiting.invalid, now, out);
  } else {
    take_new(waiting.request, now, out);
  }
  return out;
}

DispatcherCore::Job& DispatcherCore::take_final(const StoredJob& stored) {
  Job& job = new_job(stored.request, stored.submitted_ns);
  const JobStatus echoed = job.status;
  job.status = *stored.final;
  job.status.job_id = echoed.job_id;
  job.status.crane_id = echoed.crane_id;
  job.status.target_position_m = echoed.target_position_m;
  job.status.target_bridge_position_m = echoed.target_bridge_position_m;
  job.status.from_location = echoed.from_location;
  job.status.to_location = echoed.to_location;
  job.phase = phase_of(job.status.state);  // where a stored job enters the phase graph
  job.status.state = public_state(job.phase);
  return job;
}

Effects DispatcherCore::on_lookup_failed(const std::string& job_id, const Error& error, Now now) {
  Effects out;
  auto pending = lookups_.find(job_id);
  if (pending == lookups_.end()) return out;
  JobStatus st;
  st.job_id = job_id;
  st.crane_id = text::is_clean_text(pending->second.request.crane_id, kIdBytes) ? pending->second.request.crane_id : "";
  st.state = JobState::kRejected;
  st.reason_code = "job_store_error";
  st.reason_text = text::fit("the job store cannot tell whether this job ran before (" + safe(error.message) +
                                 "); try again later",
                             kTextBytes);
  st.submitted_ns = st.finished_ns = now.wall_ns;
  lookups_.erase(pending);
  out.push_back({lane_key(st.crane_id), PublishStatus{st}});
  log(lane_key(st.crane_id), Severity::kError, "job '" + job_id + "' rejected: job_store_error: " + st.reason_text,
      out);
  return out;
}

// ------------------------------------------------------------------------------ new jobs

void DispatcherCore::take_new(const JobRequest& request, Now now, Effects& out) {
  JobRequest kept = request;
  if (!text::is_clean_text(kept.crane_id, kIdBytes)) kept.crane_id.clear();
  if (!text::is_clean_text(kept.submitter, kIdBytes)) kept.submitter.clear();
  Job& job = new_job(kept, now.wall_ns);

  if (!text::is_clean_text(request.crane_id, kIdBytes)) {
    finish(nullptr, job, Phase::kRejected, "bad_crane_id",
           "crane_id is not usable (" + text::text_problem(request.crane_id, kIdBytes).value_or("?") + "): '" +
               text::printable(request.crane_id, 64) + "'",
           now, out);
    return;
  }
  if (!text::is_clean_text(request.submitter, kIdBytes)) {
    finish(nullptr, job, Phase::kRejected, "bad_field",
           "submitter is not usable (" + text::text_problem(request.submitter, kIdBytes).value_or("?") + ")", now,
           out);
    return;
  }
  Effects admitted = admit(job, now);
  out.insert(out.end(), std::make_move_iterator(admitted.begin()), std::make_move_iterator(admitted.end()));
}

void DispatcherCore::take_invalid(const JobRequest& request, const Error& error, Now now, Effects& out) {
  // Nothing of a refused request but its id is trusted: its numbers are not echoed (a status
  // must itself pass a reader's validation) nor stored but in its final record.
  JobRequest kept;
  kept.job_id = request.job_id;
  if (text::is_clean_text(request.crane_id, kIdBytes)) kept.crane_id = request.crane_id;
  if (text::is_clean_text(request.submitter, kIdBytes)) kept.submitter = request.submitter;
  Job& job = new_job(kept, now.wall_ns);
  const std::string code = text::is_clean_text(error.code, kIdBytes, false) ? error.code : "bad_field";
  finish(nullptr, job, Phase::kRejected, code, safe(error.message), now, out);
}

Effects DispatcherCore::admit(Job& job, Now now) {
  Effects out;
  Lane* lane = lane_of(job.request.crane_id);
  std::optional<Error> error;
  if (lane == nullptr) {
    std::string known;
    for (const auto& [id, l] : lanes_) known += (known.empty() ? "'" : ", '") + id + "'";
    error = Error{"unknown_crane",
                  "crane '" + job.request.crane_id + "' is not a crane of this plant (known: " + known + ")"};
  } else {
    error = validate(*lane, job);
  }
  if (error) {
    finish(nullptr, job, Phase::kRejected, error->code, error->message, now, out);
    return out;
  }
  if (static_cast<int>(lane->queue_size()) >= config_.dispatcher.queue_limit) {
    finish(nullptr, job, Phase::kRejected, "queue_full",
           "crane '" + lane->id() + "' has " + std::to_string(lane->queue_size()) +
               " jobs queued (dispatcher.queue_limit)",
           now, out);
    return out;
  }
  job.phase_start_s = now.mono_s;  // Queued, where a new job starts
  if (store_) record(lane->id(), encode_accept(job.request, job.status.submitted_ns), out);
  lane->enqueue(job.request.job_id, job.request.priority, job.order);
  log(lane->id(), Severity::kInfo,
      "job '" + job.request.job_id + "' queued (target " + num(job.request.target_position_m) + " m)", out);
  publish_queue_positions(*lane, out);
  pump(*lane, now, out);
  return out;
}

std::optional<Error> DispatcherCore::validate(const Lane& lane, Job& job) const {
  const JobRequest& r = job.request;
  if (lane.latch) {
    return Error{"emergency_stopped", "crane '" + r.crane_id + "' is emergency-stopped (" + lane.latch->by +
                                          "); a reset (crane/reset_command) of it releases the latch"};
  }
  auto resolved = resolve(r, lane.crane(), config_);
  if (!resolved) return resolved.error();
  job.resolved = resolved.value();
  if (job.resolved.order) {
    // An order's targets are its drop location's; its moves start wherever the crane then is.
    job.status.target_position_m = job.resolved.order->to.x_m;
    job.status.target_bridge_position_m = job.resolved.order->to.y_m;
    return check_order_route(lane, job);
  }
  // Rail and cable checks of the core, from where the crane is now (or is parked).
  const config::CraneConfig& crane = lane.crane();
  const auto& latest = lane.latest();
  const plan::Task task = task_from(r, latest ? latest->trolley_position_m : crane.park_position_m,
                                    latest ? latest->cable_length_m : crane.park_cable_m, job.resolved.limits,
                                    config_.dispatcher.limit_slack_m);
  if (auto error = plan::validate_task(task, job.resolved.limits)) return error;
  return std::nullopt;
}

}  // namespace crane::dispatch
