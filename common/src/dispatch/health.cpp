// The dispatcher core's view of component health: planner heartbeats, liveliness losses, the
// components a job needs, and a move whose crane falls silent (OutOfContact) until contact is back.

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"

namespace crane::dispatch {

using namespace rules;

namespace {
/// Reliable samples written while out of contact arrive in a burst: decide after this long.
constexpr double kBacklogS = 0.3;
}  // namespace

Effects DispatcherCore::on_planner_heartbeat(const std::string& planner_id, Now now) {
  Effects out;
  auto [it, fresh] = planner_beats_.try_emplace(planner_id, now.mono_s);
  if (fresh || now.mono_s - it->second > config_.dispatcher.component_timeout_s) {
    log("", Severity::kInfo, "planner '" + safe(planner_id, kIdBytes) + "' up", out);
  }
  it->second = std::max(it->second, now.mono_s);
  return out;
}

Effects DispatcherCore::on_component_lost(const std::string& crane_id, Component component, Now now) {
  Effects out;
  Lane* lane = lane_of(crane_id);
  if (lane == nullptr) return out;
  if (lane->lose(component)) {
    log(lane->id(), Severity::kWarn,
        "crane '" + crane_id + "': " + (component == Component::kSimulator ? "simulator" : "controller") +
            " lost (liveliness)",
        out);
  }
  if (!lane->active.empty()) check_components(*lane, jobs_.at(lane->active), now, out);
  pump(*lane, now, out);
  return out;
}

std::string DispatcherCore::missing_component(const Lane& lane, bool need_planner, double now_s) const {
  // The simulator (telemetry_rate_hz), the controller (5 Hz idle, 20 Hz busy) and the planner
  // (5 Hz) report often: silence for silent_after_s (half of dispatcher.component_timeout_s) is
  // several periods, and keeps the detection within the timeout.
  std::string lost = lane.missing_component(now_s);
  if (lost.empty() && need_planner) {
    bool planner = false;
    for (const auto& [id, beat_s] : planner_beats_) planner = planner || now_s - beat_s <= silent_after_s();
    if (!planner) lost = "planner";
  }
  return lost;
}

bool DispatcherCore::check_components(Lane& lane, Job& job, Now now, Effects& out) {
  const bool planning = job.phase == Phase::kAwaitingRest || job.phase == Phase::kPlanning;
  const std::string lost = missing_component(lane, planning, now.mono_s);
  if (lost.empty()) return true;
  const double t = now.mono_s;
  const bool moving = is_moving(job.phase);
  const bool fault = lost == "controller" && lane.controller().state == ControllerState::kFault;
  if (moving && lost != "planner" && !fault && (job.phase == Phase::kOutOfContact || lane.unreachable(t))) {
    // The crane may still be moving (the controller's loss-of-supervision policy decides):
    // the job's end is what the controller reports once contact is back.
    job.contact_back_s = 0.0;
    if (job.phase == Phase::kOutOfContact) return false;
    job.out_of_contact_s = t;
    set_phase(job, Phase::kOutOfContact, t, out);
    const std::string policy =
        config_.controller.on_supervision_loss == config::SupervisionLossPolicy::kFinishMove ? "finish" : "stop";
    job.status.reason_code = "link_lost";
    job.status.reason_text = text::fit("no contact with crane '" + lane.id() +
                                           "' (controller and telemetry silent for " +
                                           num(t - std::min(lane.latest_s(), lane.controller_s())) +
                                           " s); its controller's policy on loss of supervision is '" + policy +
                                           "'; the job's final state follows when contact is back",
                                       kTextBytes);
    log(lane.id(), Severity::kWarn, "job '" + job.request.job_id + "': link_lost: " + job.status.reason_text, out);
    publish(job, out);
    return false;
  }
  if (fault) {
    // The controller stopped driving because the crane's telemetry went stale: the simulator
    // (the crane) is what is lost, whether or not the dispatcher has noticed yet.
    fill_outcome(lane, job);
    finish(&lane, job, Phase::kFailed, "simulator_lost",
           "the controller of crane '" + lane.id() + "' lost the crane's telemetry (fault)", now, out);
    return false;
  }
  std::string text;
  if (lost == "planner") {
    text = "the planner was lost (no heartbeat for " + num(silent_after_s()) + " s) while planning the job";
  } else {
    const bool by_liveliness = lost == "simulator" ? lane.simulator_lost() : lane.controller_lost();
    text = "the " + lost + " of crane '" + lane.id() + "' was lost (" +
           (by_liveliness ? std::string("liveliness lost") : "silent for " + num(silent_after_s()) + " s") + ")";
  }
  if (moving) fill_outcome(lane, job);
  finish(&lane, job, Phase::kFailed, lost + "_lost", text, now, out);
  return false;
}

void DispatcherCore::reconcile_contact(Lane& lane, Job& job, Now now, Effects& out) {
  const double t = now.mono_s;
  const std::string& id = job.move_id;
  if (job.contact_back_s == 0.0) {
    job.contact_back_s = t;
    log(lane.id(), Severity::kInfo,
        "crane '" + lane.id() + "': contact back after " + num(t - job.out_of_contact_s) + " s", out);
  }
  if (t - job.contact_back_s < kBacklogS || !lane.latest() || t - lane.latest_s() > 0.1) return;
  const ControllerReport& r = lane.controller();
  const std::string lost_for =
      "contact with crane '" + lane.id() + "' was lost for " + num(t - job.out_of_contact_s) + " s";
  job.last_controller_s = t;
  if (r.job_id == id && controller_busy(r.state)) {
    log(lane.id(), Severity::kWarn, "job '" + id + "': " + lost_for + "; the move goes on", out);
    set_phase(job, job.stop ? Phase::kStopping : Phase::kExecuting, t, out);
    job.status.reason_code = job.stop ? "stopping" : "";
    job.status.reason_text = job.stop ? text::fit("stopping: " + job.stop->text, kTextBytes) : "";
    publish(job, out);
    return;
  }
  if (r.last_job_id != id) {
    fill_outcome(lane, job);
    finish(&lane, job, Phase::kFailed, "controller_lost",
           lost_for + "; the controller does not know the job (restarted?), so how far it moved is unknown; "
                      "the crane is at " + num(job.status.outcome.final_position_m) + " m",
           now, out);
    return;
  }
  if (r.last_job_end == MoveEnd::kStopped && !r.trolley_at_rest) {
    // Stopped, but the report does not say at rest yet: wait for the next one.
    return;
  }
  conclude(lane, job, r.last_job_end, now, out, &lost_for);
}

}  // namespace crane::dispatch
