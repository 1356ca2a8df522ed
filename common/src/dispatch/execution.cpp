// The dispatcher core following a move: the controller's reports and the crane's telemetry
// during Executing and Stopping, and how a move the controller reports over ends its job.

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"

namespace crane::dispatch {

using namespace rules;

namespace {
/// A stopping job the controller never reported (the cancel overtook the hand-over and the
/// controller is idle at rest): it never moved once this long has passed.
constexpr double kNeverStartedS = 2.0;
}  // namespace

Effects DispatcherCore::on_controller_report(const ControllerReport& report, Now now) {
  Effects out;
  Lane* lane = lane_of(report.crane_id);
  if (lane == nullptr) return out;
  if (!finite(report)) {
    if (lane->count_non_finite()) {
      log(lane->id(), Severity::kWarn,
          "crane '" + lane->id() + "': controller report with a non-finite figure ignored", out);
    }
    return out;
  }
  if (lane->note_controller(report, now.mono_s)) {
    log(lane->id(), Severity::kInfo, "crane '" + lane->id() + "': controller up", out);
  }
  if (report.state == ControllerState::kEmergencyStop && lane->latch) lane->latch->controller_latched = true;
  if (report.state == ControllerState::kEmergencyStop && !lane->latch &&
      now.mono_s - lane->reset_s > kResetGraceS) {
    latch(*lane, "the controller of crane '" + lane->id() + "' reports its emergency stop", now, out);
  }
  if (!lane->active.empty()) follow_report(*lane, jobs_.at(lane->active), now, out);
  pump(*lane, now, out);
  return out;
}

void DispatcherCore::follow_report(Lane& lane, Job& job, Now now, Effects& out) {
  const ControllerReport& r = lane.controller();
  const std::string& id = job.move_id;
  if (job.phase == Phase::kOutOfContact) {
    job.last_controller_s = now.mono_s;  // reconcile_contact() reads the newest report
    return;
  }
  if (job.phase != Phase::kExecuting && job.phase != Phase::kStopping) return;
  if (r.refusals != job.refusals_at_handover && r.refused_job_id == id) {
    fill_outcome(lane, job);
    finish(&lane, job, Phase::kFailed, "plan_rejected_by_controller",
           "the controller of crane '" + lane.id() + "' refused the plan" +
               (r.refusal_text.empty() ? std::string() : ": " + safe(r.refusal_text)),
           now, out);
    return;
  }
  if (r.job_id != id) {
    // The move of this job is over when the controller names it as its last one, idle and at rest
    // (e.g. the stop came before the terminal report of the job, or a report was missed).
    if (r.last_job_id == id && !controller_busy(r.state) && r.trolley_at_rest) {
      conclude(lane, job, r.last_job_end, now, out);
    }
    return;
  }
  job.controller_seen = true;
  job.last_controller_s = now.mono_s;
  // The controller goes on after the stop (tracking, or a cancel's stop ramp where an emergency
  // stop was asked): tell it again. (Its supervision also brakes a crane the heartbeat lists.)
  const bool unheeded = job.phase == Phase::kStopping &&
                        (job.stop->kind == StopKind::kEmergency ? r.state != ControllerState::kEmergencyStop
                                                                 : r.state == ControllerState::kTracking ||
                                                                       r.state == ControllerState::kSettling);
  if (unheeded && now.mono_s - job.stop->repeated_s > kStopRepeatS) {
    job.stop->repeated_s = now.mono_s;
    StopCommand stop;
    stop.crane_id = lane.id();
    stop.kind = job.stop->kind == StopKind::kEmergency ? StopKind::kEmergency : StopKind::kCancelJob;
    stop.job_id = id;
    stop.submitter = "crane-dispatcher";
    stop.issued_ns = now.wall_ns;
    out.push_back({lane.id(), SendStop{std::move(stop)}});
  }
  switch (r.state) {
    case ControllerState::kTracking:
    case ControllerState::kSettling:
      if (r.move_duration_s > 0.0) job.status.progress = std::clamp(r.move_time_s / r.move_duration_s, 0.0, 1.0);
      if (r.state == ControllerState::kSettling) lane.metrics.settling = true;
      break;
    case ControllerState::kStopping:
      if (job.phase == Phase::kExecuting) {
        // The controller stops the move by itself (a cancel the dispatcher has not read yet, a
        // protective stop, its shutdown): the job ends once the trolley is at rest.
        stop_job(lane, job, StopKind::kCancelJob, "stopped", "the controller stopped the move", now, out);
      }
      break;
    case ControllerState::kDone:
      conclude(lane, job, MoveEnd::kCompleted, now, out);
      break;
    case ControllerState::kStopped:
      if (r.trolley_at_rest) {
        conclude(lane, job, MoveEnd::kStopped, now, out);
      } else if (job.phase == Phase::kExecuting) {
        stop_job(lane, job, StopKind::kCancelJob, "stopped", "the controller stopped the move", now, out);
      }
      break;
    case ControllerState::kEmergencyStop:
      if (job.phase == Phase::kExecuting || (job.stop && job.stop->kind != StopKind::kEmergency)) {
        stop_job(lane, job, StopKind::kEmergency, "emergency_stop",
                 "emergency stop (the controller of crane '" + lane.id() + "' reports it)", now, out);
      }
      if (r.trolley_at_rest) conclude(lane, job, MoveEnd::kStopped, now, out);
      break;
    case ControllerState::kFault:
      check_components(lane, job, now, out);
      break;
    case ControllerState::kIdle:
      break;
  }
}

void DispatcherCore::conclude(Lane& lane, Job& job, MoveEnd end, Now now, Effects& out, const std::string* lost_for) {
  if (emergency_unconfirmed(lane, job)) {
    // The move is over, but not by the emergency stop: the job ends once the controller confirms
    // it, or as unconfirmed after kEstopConfirmS (advance_moving).
    return;
  }
  fill_outcome(lane, job);
  const MoveOutcome& o = job.status.outcome;
  const std::string prefix = lost_for ? *lost_for + "; " : std::string();
  const double tolerance = config_.dispatcher.position_tolerance_m;
  switch (end) {
    case MoveEnd::kCompleted:
      if (job.stop) {
        finish(&lane, job, Phase::kCancelled, job.stop->code, prefix + job.stop->text + " (the move had ended)", now,
               out);
      } else if (!lost_for && o.telemetry_samples == 0 && (!lane.latest() || now.mono_s - lane.latest_s() > 0.1)) {
        // (A move over within one telemetry period has no sample of its own: the newest one,
        // fresh, measures it.)
        finish(&lane, job, Phase::kFailed, "no_telemetry", "no telemetry received during the move", now, out);
      } else if (!o.valid || o.final_position_error_m > tolerance) {
        finish(&lane, job, Phase::kFailed, "tolerance",
               prefix + "final position error " + num(o.final_position_error_m) + " m exceeds " + num(tolerance) +
                   " m",
               now, out);
      } else if (job.resolved.order) {
        order_move_done(lane, job, now, out);
      } else {
        finish(&lane, job, Phase::kSucceeded, "",
               lost_for ? prefix + "the controller completed the move (policy 'finish')" : std::string(), now, out);
      }
      break;
    case MoveEnd::kStopped:
      if (job.stop) {
        finish(&lane, job, Phase::kCancelled, job.stop->code, prefix + job.stop->text, now, out);
      } else if (lost_for) {
        finish(&lane, job, Phase::kFailed, "supervision_lost",
               prefix + "the controller stopped the move swing-free at " +
                   num(lane.controller().last_job_end_position_m) + " m (policy 'stop'); the crane is at " +
                   num(o.final_position_m) + " m",
               now, out);
      } else {
        finish(&lane, job, Phase::kCancelled, "stopped", "the controller stopped the move", now, out);
      }
      break;
    case MoveEnd::kNone:
    case MoveEnd::kAbandoned:
      finish(&lane, job, Phase::kFailed, "simulator_lost",
             prefix + "the controller lost the crane's telemetry and abandoned the move at " +
                 num(lane.controller().last_job_end_position_m) + " m",
             now, out);
      break;
  }
}

Effects DispatcherCore::on_telemetry(const TelemetrySummary& t, Now now) {
  Effects out;
  Lane* lane = lane_of(t.crane_id);
  if (lane == nullptr) return out;
  if (!finite(t)) {  // never taken as the crane's state
    if (lane->count_non_finite()) {
      log(lane->id(), Severity::kWarn, "crane '" + lane->id() + "': telemetry with a non-finite value ignored", out);
    }
    return out;
  }
  if (lane->note_telemetry(t, now.mono_s, config_.dispatcher.component_timeout_s)) {
    log(lane->id(), Severity::kInfo, "crane '" + lane->id() + "': telemetry up", out);
  }
  if (lane->pending_reset && lane->latest_s() >= lane->pending_reset->second) {
    const StopCommand reset = lane->pending_reset->first;
    judge_reset(*lane, reset, now, out);
    pump(*lane, now, out);
  }
  if (lane->active.empty()) return out;
  if (is_moving(jobs_.at(lane->active).phase)) lane->measure(t, now.mono_s);
  return out;
}

void DispatcherCore::advance_moving(Lane& lane, Job& job, Now now, Effects& out) {
  const double t = now.mono_s;
  const double since = job.controller_seen ? t - job.last_controller_s : t - job.phase_start_s;
  if (since > 2.0 * config_.dispatcher.component_timeout_s + 1.0) {
    // The controller is alive (check_components) but does not report on this job.
    fill_outcome(lane, job);
    finish(&lane, job, Phase::kFailed, "controller_timeout",
           "no progress from the controller on this job for " + num(since) + " s", now, out);
    return;
  }
  if (job.phase == Phase::kStopping) {
    const ControllerReport& r = lane.controller();
    if (emergency_unconfirmed(lane, job) && t - job.stop->at_s > kEstopConfirmS && !controller_busy(r.state) &&
        r.trolley_at_rest && (r.last_job_id == job.move_id || !job.controller_seen)) {
      // The move ended (its own stop ramp, or it never started), but the controller never
      // confirmed the emergency stop: the status says so, and the crane stays latched here.
      fill_outcome(lane, job);
      finish(&lane, job, Phase::kCancelled, "emergency_stop_unconfirmed",
             job.stop->text + ": the controller of crane '" + lane.id() +
                 "' did not confirm the emergency stop within " + num(kEstopConfirmS) + " s (it reports " +
                 to_string(r.state) + "); the move ended without it at " + num(job.status.outcome.final_position_m) +
                 " m; the crane stays latched at the dispatcher",
             now, out);
      return;
    }
    if (t - job.stop->at_s > kStopConfirmS) {
      fill_outcome(lane, job);
      const double speed = lane.latest() ? lane.latest()->trolley_speed_mps : 0.0;
      finish(&lane, job, Phase::kFailed, "stop_not_confirmed",
             "the controller of crane '" + lane.id() + "' did not confirm the stop (" + job.stop->text +
                 ") within " + num(kStopConfirmS) + " s; measured trolley speed " + num(speed) + " m/s",
             now, out);
      return;
    }
    if (!job.controller_seen && !emergency_unconfirmed(lane, job) && t - job.stop->at_s > kNeverStartedS &&
        r.job_id != job.move_id && r.last_job_id != job.move_id && r.trolley_at_rest &&
        controller_free(r.state)) {
      // The stop overtook the hand-over and the controller never ran the move.
      fill_outcome(lane, job);
      finish(&lane, job, Phase::kCancelled, job.stop->code, job.stop->text + " (before the move started)", now, out);
      return;
    }
  }
  if (t - job.last_progress_s >= kProgressPeriodS) {
    job.last_progress_s = t;
    publish(job, out);
  }
}

}  // namespace crane::dispatch
