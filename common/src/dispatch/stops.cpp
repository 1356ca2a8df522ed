// The dispatcher core's stops: a cancel, an emergency stop and its latch, and the reset that
// releases the latch (only at rest, on fresh telemetry).

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"
#include "crane/dispatch/store_records.h"

namespace crane::dispatch {

using namespace rules;

Effects DispatcherCore::on_stop(const StopCommand& s, Now now) {
  Effects out;
  const std::string by = s.submitter.empty() ? std::string() : " by " + safe(s.submitter, kIdBytes);
  switch (s.kind) {
    case StopKind::kCancelJob: {
      if (s.job_id.empty()) break;
      auto it = jobs_.find(s.job_id);
      if (it == jobs_.end()) break;
      Job& job = it->second;
      Lane* lane = lane_of(job.request.crane_id);
      if (lane == nullptr || is_final(job.phase)) {
        publish(job, out);
        break;
      }
      stop_job(*lane, job, StopKind::kCancelJob, "cancelled", "cancelled" + by, now, out);
      publish_queue_positions(*lane, out);
      pump(*lane, now, out);
      break;
    }
    case StopKind::kEmergency: {
      bool any = false;
      for (auto& [id, lane] : lanes_) {
        if (!s.crane_id.empty() && s.crane_id != id) continue;
        any = true;
        latch(lane, "emergency stop" + by, now, out);
      }
      if (!any) {
        log("", Severity::kWarn, "emergency stop for unknown crane '" + safe(s.crane_id, kIdBytes) + "' ignored",
            out);
      }
      break;
    }
    case StopKind::kReset: {
      Lane* lane = lane_of(s.crane_id);
      log(lane ? lane->id() : "", Severity::kWarn,  // a safety event: who asked, always worth a look
          "safety: reset of crane '" + safe(s.crane_id, kIdBytes) + "' asked by " +
              (s.submitter.empty() ? std::string("nobody named") : safe(s.submitter, 160)),
          out);
      if (lane == nullptr) {
        log("", Severity::kWarn,
            "reset for unknown crane '" + safe(s.crane_id, kIdBytes) + "' ignored (a reset names one crane)", out);
        break;
      }
      reset(*lane, s, now, out);
      pump(*lane, now, out);
      break;
    }
  }
  return out;
}

bool DispatcherCore::emergency_unconfirmed(const Lane& lane, const Job& job) const {
  return job.stop && job.stop->kind == StopKind::kEmergency &&
         lane.controller().state != ControllerState::kEmergencyStop;
}

void DispatcherCore::stop_job(Lane& lane, Job& job, StopKind kind, const std::string& code, const std::string& text,
                              Now now, Effects& out) {
  switch (job.phase) {
    case Phase::kQueued:
      lane.remove(job.request.job_id);
      finish(&lane, job, Phase::kCancelled, code, text, now, out);
      return;
    case Phase::kAwaitingRest:
    case Phase::kPlanning:
    case Phase::kHandingOver:
    case Phase::kAwaitingLoad:
      // Nothing was handed over (or an order's move is over): the crane does not move for this job.
      finish(&lane, job, Phase::kCancelled, code, text, now, out);
      return;
    case Phase::kExecuting:
    case Phase::kStopping:
    case Phase::kOutOfContact: {
      // A stop the controller started by itself ("stopped") gives way to the cancel or emergency
      // stop that caused it; an emergency stop overrides a cancel.
      const bool stronger = !job.stop || job.stop->code == "stopped" ||
                            (kind == StopKind::kEmergency && job.stop->kind != StopKind::kEmergency);
      if (!stronger) return;
      const double at = job.stop ? job.stop->at_s : now.mono_s;
      job.stop = StopRequest{kind, code, text, at, now.mono_s};
      if (kind == StopKind::kCancelJob && job.move_id != job.request.job_id) {
        // An order's move runs under its own id at the controller, which a cancel of the order's
        // id does not name: the dispatcher passes the cancel on at once.
        StopCommand stop;
        stop.crane_id = lane.id();
        stop.kind = StopKind::kCancelJob;
        stop.job_id = job.move_id;
        stop.submitter = "crane-dispatcher";
        stop.issued_ns = now.wall_ns;
        out.push_back({lane.id(), SendStop{std::move(stop)}});
      }
      if (job.phase == Phase::kExecuting) set_phase(job, Phase::kStopping, now.mono_s, out);
      if (job.phase == Phase::kStopping) {
        job.status.reason_code = "stopping";
        job.status.reason_text =
            text::fit("stopping: " + text + "; the job ends once the trolley is at rest", kTextBytes);
        log(lane.id(), kind == StopKind::kEmergency ? Severity::kWarn : Severity::kInfo,
            "job '" + job.request.job_id + "': stopping (" + text + ")", out);
        publish(job, out);
      }
      return;
    }
    case Phase::kSucceeded:
    case Phase::kFailed:
    case Phase::kRejected:
    case Phase::kCancelled:
      publish(job, out);  // final: its status again
      return;
  }
}

void DispatcherCore::latch(Lane& lane, const std::string& by, Now now, Effects& out) {
  lane.pending_reset.reset();  // a reset sent before this stop never releases it
  if (!lane.latch) {
    lane.latch = Latch{now.wall_ns, by, now.mono_s};
    if (store_) record(lane.id(), encode_emergency_stop(lane.id(), now.wall_ns, by), out);
    log(lane.id(), Severity::kWarn, "crane '" + lane.id() + "': emergency stop latched (" + by + ")", out);
  }
  for (const auto& id : lane.queued()) {
    stop_job(lane, jobs_.at(id), StopKind::kEmergency, "emergency_stop", by, now, out);
  }
  if (!lane.active.empty()) {
    stop_job(lane, jobs_.at(lane.active), StopKind::kEmergency, "emergency_stop", by, now, out);
  }
}

void DispatcherCore::check_latch_agreement(Lane& lane, Now now, Effects& out) {
  const ControllerReport& c = lane.controller();
  if (!lane.latch || lane.latch->disagreement_logged || !lane.controller_seen() || lane.controller_lost() ||
      c.state == ControllerState::kEmergencyStop || now.mono_s - lane.latch->at_s <= kEstopConfirmS) {
    return;
  }
  lane.latch->disagreement_logged = true;
  log(lane.id(), Severity::kWarn,
      "crane '" + lane.id() + "': latched at the dispatcher (" + lane.latch->by +
          "), but its controller has not confirmed the emergency stop for " + num(now.mono_s - lane.latch->at_s) +
          " s (it reports " + to_string(c.state) + "); no job runs on the crane",
      out);
}

void DispatcherCore::reset(Lane& lane, const StopCommand& s, Now now, Effects& out) {
  const std::string& id = lane.id();
  if (!lane.latch) {
    log(id, Severity::kInfo, "reset of crane '" + id + "': not emergency-stopped at the dispatcher", out);
    return;
  }
  // The newest sample can be a monitor period older than the reset: when it still shows the
  // trolley moving (the end of a braking), the first sample after the reset decides (on_telemetry;
  // at most kResetWaitS later, then the newest, in tick). Not always the first one after: once
  // the controller has released, its idle hold may already move the trolley to damp the swing.
  const auto& latest = lane.latest();
  const bool at_rest_before = latest && std::abs(latest->trolley_speed_mps) < config_.dispatcher.rest_speed_mps;
  if (latest && !at_rest_before && lane.latest_s() < now.mono_s) {
    lane.pending_reset = std::make_pair(s, now.mono_s);
    return;
  }
  judge_reset(lane, s, now, out);
}

void DispatcherCore::judge_reset(Lane& lane, const StopCommand& s, Now now, Effects& out) {
  const std::string& id = lane.id();
  lane.pending_reset.reset();
  if (!lane.latch) return;
  if (!lane.telemetry_fresh(now.mono_s)) {
    log(id, Severity::kWarn,
        "reset of crane '" + id + "' refused: no fresh telemetry says the trolley is at rest; latch kept", out);
    return;
  }
  // The controller released its own latch (at rest, on its full-rate telemetry) before this reset
  // reached the dispatcher: the trolley now moves under its idle hold, damping the swing.
  const bool released_by_controller = lane.latch->controller_latched && lane.controller_fresh(now.mono_s) &&
                                      lane.controller().state != ControllerState::kEmergencyStop;
  // The faster axis: the trolley, or on a crane with a bridge the bridge (0 on one without).
  const double trolley_speed = lane.latest()->trolley_speed_mps, bridge_speed = lane.latest()->bridge_speed_mps;
  const bool bridge_faster = std::abs(bridge_speed) > std::abs(trolley_speed);
  const double speed = bridge_faster ? bridge_speed : trolley_speed;
  const std::string axis = bridge_faster ? "the bridge" : "the trolley";
  const bool moving = std::abs(speed) >= config_.dispatcher.rest_speed_mps;
  if (moving && !released_by_controller) {
    log(id, Severity::kWarn,
        "reset of crane '" + id + "' refused: " + axis + " moves at " + num(speed) + " m/s; latch kept", out);
    return;
  }
  if (moving) {
    log(id, Severity::kWarn,
        "reset of crane '" + id + "': its controller released its emergency stop at rest; " + axis +
            " now moves at " + num(speed) + " m/s under the controller's idle hold",
        out);
  }
  lane.latch.reset();
  lane.reset_s = now.mono_s;
  if (store_) record(id, encode_reset(id, now.wall_ns), out);
  log(id, Severity::kWarn,
      "crane '" + id + "': emergency stop released" + (s.submitter.empty() ? "" : " by " + safe(s.submitter, kIdBytes)),
      out);
}

}  // namespace crane::dispatch
