// The dispatcher core's lane scheduling: a crane's queue, one job at a time, from its turn to a
// plan handed over to the controller (AwaitingRest -> Planning -> HandingOver -> Executing).

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"
#include "crane/dispatch/store_records.h"

namespace crane::dispatch {

using namespace rules;

void DispatcherCore::pump(Lane& lane, Now now, Effects& out) {
  // A loop, not recursion: a job that ends at once (its task no longer valid) lets the next start.
  while (lane.active.empty() && lane.queue_size() > 0) {
    // Queued jobs wait (they do not fail) until the latch is released, every component of the
    // crane is up and the controller is free.
    std::string waiting = lane.latch ? "emergency-stop reset" : missing_component(lane, true, now.mono_s);
    if (waiting.empty() && lane.controller().state == ControllerState::kEmergencyStop) {
      waiting = "controller to leave its emergency stop";
    } else if (waiting.empty() && !controller_free(lane.controller().state)) {
      waiting = "controller to be idle";
    }
    if (waiting != lane.waiting_for) {
      log(lane.id(), lane.latch ? Severity::kWarn : Severity::kInfo,
          waiting.empty() ? "crane '" + lane.id() + "': components up"
                          : "crane '" + lane.id() + "': " + std::to_string(lane.queue_size()) +
                                " queued job(s) wait for the " + waiting,
          out);
      lane.waiting_for = waiting;
    }
    if (!waiting.empty()) return;
    lane.active = lane.dequeue();
    Job& job = jobs_.at(lane.active);
    set_phase(job, Phase::kAwaitingRest, now.mono_s, out);
    job.status.queue_position = 0;
    publish(job, out);
    publish_queue_positions(lane, out);
    advance(lane, job, now, out);
  }
}

void DispatcherCore::advance(Lane& lane, Job& job, Now now, Effects& out) {
  if (!check_components(lane, job, now, out)) return;
  switch (job.phase) {
    case Phase::kAwaitingRest:
      advance_awaiting_rest(lane, job, now, out);
      break;
    case Phase::kPlanning:
      if (now.mono_s - job.phase_start_s < kPlanTimeoutS) break;
      if (job.plan_attempts >= kPlanAttempts) {
        finish(&lane, job, Phase::kFailed, "planner_timeout",
               "no plan after " + std::to_string(kPlanAttempts) + " requests of " + num(kPlanTimeoutS) + " s", now,
               out);
        break;
      }
      set_phase(job, Phase::kAwaitingRest, now.mono_s, out);  // ask again
      advance_awaiting_rest(lane, job, now, out);
      break;
    case Phase::kHandingOver:
      advance_handing_over(lane, job, now, out);
      break;
    case Phase::kExecuting:
    case Phase::kStopping:
      advance_moving(lane, job, now, out);
      break;
    case Phase::kOutOfContact:
      reconcile_contact(lane, job, now, out);
      break;
    case Phase::kAwaitingLoad:
      advance_awaiting_load(lane, job, now, out);
      break;
    case Phase::kQueued:
    case Phase::kSucceeded:
    case Phase::kFailed:
    case Phase::kRejected:
    case Phase::kCancelled:
      break;
  }
}

bool DispatcherCore::planner_reachable(double now_s) const {
  // A planner that is alive (heartbeat) gets the request once its own reader is matched: a
  // killed planner's reader stays matched until its participant lease ends, and a volatile
  // request written to it alone is lost.
  for (const auto& [id, beat_s] : planner_beats_) {
    auto matched = links_.planner_reader_matched.find(id);
    if (now_s - beat_s <= silent_after_s() &&
        matched != links_.planner_reader_matched.end() && matched->second) {
      return true;
    }
  }
  return false;
}

void DispatcherCore::advance_awaiting_rest(Lane& lane, Job& job, Now now, Effects& out) {
  const double waited = now.mono_s - job.phase_start_s;
  const TelemetrySummary& t = *lane.latest();  // check_components(): there is fresh telemetry
  // Both must say so: the telemetry (speed and swing below the rest bounds) and the controller,
  // whose idle hold may still be damping a swing and bringing the trolley back. A plan made while
  // the hold still moves the trolley would start where the trolley no longer is.
  const bool controller_at_rest = lane.controller().trolley_at_rest;
  if (!at_rest(t, config_.simulator.crane.gravity_mps2, config_.dispatcher) || !controller_at_rest) {
    if (waited > kRestWaitS) {
      finish(&lane, job, Phase::kRejected, "crane_not_at_rest",
             "crane not at rest within " + num(kRestWaitS) + " s (speed " + num(t.trolley_speed_mps) +
                 (lane.crane().bridge ? " m/s, bridge speed " + num(t.bridge_speed_mps) : std::string()) +
                 " m/s, swing " + num(t.swing_rad) + " rad, swing rate " + num(t.swing_rate_radps) + " rad/s" +
                 (lane.crane().bridge ? ", swing across " + num(t.swing_y_rad) + " rad" : std::string()) +
                 (controller_at_rest ? ")" : "; its controller's hold still moves the trolley)"),
             now, out);
    }
    return;
  }
  if (!planner_reachable(now.mono_s)) {
    if (waited > kLinkWaitS) {
      finish(&lane, job, Phase::kFailed, "planner_unreachable",
             "a planner is alive but its plan-request reader did not match within " + num(kLinkWaitS) + " s", now,
             out);
    }
    return;
  }
  // The crane may have moved since the job was accepted: the task as it is now (an order's
  // first move starts its first step).
  if (job.resolved.order && job.status.step == OrderStep::kNone) job.status.step = OrderStep::kToPick;
  const MoveTarget target = move_target(job);
  job.move_id = target.move_id;
  job.target_x_m = target.x_m;
  job.target_y_m = target.y_m;
  plan::Task task = task_from(job.request, t.trolley_position_m, t.cable_length_m, job.resolved.limits,
                              config_.dispatcher.limit_slack_m);
  task.target_m = target.x_m;
  task.cable_travel_m = target.cable_travel_m;
  task.cable_end_m = target.cable_end_m;
  plan::Task checked = task;  // an order's travel cable is the planner's choice
  if (checked.cable_travel_m == 0.0) checked.cable_travel_m = checked.cable_end_m;
  if (auto error = plan::validate_task(checked, job.resolved.limits)) {
    finish(&lane, job, Phase::kRejected, error->code, error->message, now, out);
    return;
  }
  double start_y = 0.0;
  if (job.resolved.runway) {
    const plan::RunwayLimits& runway = *job.resolved.runway;
    start_y = bridge_start_from(t.bridge_position_m, runway, config_.dispatcher.limit_slack_m);
    if (start_y < runway.runway_min_m || start_y > runway.runway_max_m) {
      finish(&lane, job, Phase::kRejected, "beyond_runway",
             "the bridge stands at " + num(start_y) + " m, outside the runway [" + num(runway.runway_min_m) + ", " +
                 num(runway.runway_max_m) + "] m",
             now, out);
      return;
    }
  }
  PlanRequest request;
  request.job_id = job.move_id;
  request.crane_id = lane.id();
  request.start_position_m = task.start_m;
  request.target_position_m = task.target_m;
  request.cable_start_m = task.cable_start_m;
  request.cable_travel_m = task.cable_travel_m;
  request.cable_end_m = task.cable_end_m;
  request.max_speed_mps = job.resolved.max_speed_mps;
  request.alpha_s_per_rad = job.resolved.alpha_s_per_rad;
  request.payload_mass_kg = target.payload_mass_kg;
  request.load_height_m = target.load_height_m;
  request.pendulum_offset_m = target.pendulum_offset_m;
  if (job.resolved.runway) {
    request.start_bridge_position_m = start_y;
    request.target_bridge_position_m = target.y_m;
    request.bridge_speed_max_mps = job.resolved.runway->bridge_speed_max_mps;
  }
  request.attempt = ++job.plan_attempts;
  job.status.start_position_m = request.start_position_m;
  job.status.start_bridge_position_m = request.start_bridge_position_m;
  set_phase(job, Phase::kPlanning, now.mono_s, out);
  out.push_back({lane.id(), SendPlanRequest{std::move(request)}});
}

Effects DispatcherCore::on_plan(const Plan& plan, Now now) {
  Effects out;
  Lane* lane = lane_of(plan.crane_id);
  if (lane == nullptr || lane->active.empty()) return out;
  Job& job = jobs_.at(lane->active);
  if (job.phase != Phase::kPlanning || job.move_id != plan.job_id) return out;
  if (!plan.feasible) {
    const std::string code = text::is_clean_text(plan.reason_code, kIdBytes, false) ? plan.reason_code : "infeasible";
    finish(lane, job, Phase::kRejected, code, safe(plan.reason_text), now, out);
    pump(*lane, now, out);
    return out;
  }
  if (!finite(plan.summary)) {
    log(lane->id(), Severity::kWarn, "job '" + job.request.job_id + "': plan with a non-finite figure ignored", out);
    return out;  // the plan timeout asks again
  }
  if (plan.summary.duration_s > config_.dispatcher.max_move_s) {
    finish(lane, job, Phase::kRejected, "move_too_long",
           "the plan takes " + num(plan.summary.duration_s) + " s, more than dispatcher.max_move_s (" +
               num(config_.dispatcher.max_move_s) + " s)",
           now, out);
    pump(*lane, now, out);
    return out;
  }
  job.plan = plan;
  job.status.plan = plan.summary;
  job.status.plan.valid = true;
  set_phase(job, Phase::kHandingOver, now.mono_s, out);
  advance_handing_over(*lane, job, now, out);
  pump(*lane, now, out);
  return out;
}

void DispatcherCore::advance_handing_over(Lane& lane, Job& job, Now now, Effects& out) {
  // The plan goes to this crane's controller once the reader of the process that reports its
  // status is matched (a killed controller's reader stays matched until its participant lease
  // ends, and the plan, volatile, would reach only the dead process) and the controller hears
  // the dispatcher's heartbeat (it executes plans only from its live supervisor).
  const bool matched = links_.controller_reader_matched.count(lane.id()) > 0;
  const ControllerReport& c = lane.controller();
  if (!matched || !controller_free(c.state) || !c.supervised) {
    if (now.mono_s - job.phase_start_s > kLinkWaitS) {
      const std::string which = "the controller of crane '" + lane.id() + "'";
      finish(&lane, job, Phase::kFailed, "controller_unreachable",
             !matched           ? "the execute reader of " + which + " did not match within " + num(kLinkWaitS) + " s"
             : !c.supervised    ? which + " did not hear the dispatcher's heartbeat within " + num(kLinkWaitS) + " s"
                                : which + " stayed " + to_string(c.state) + " for " + num(kLinkWaitS) + " s",
             now, out);
    }
    return;
  }
  lane.metrics = MoveMetrics{};
  set_phase(job, Phase::kExecuting, now.mono_s, out);
  job.refusals_at_handover = c.refusals;
  // An order started with its first move (its later moves keep that start).
  if (job.status.started_ns == 0 || !job.resolved.order) job.status.started_ns = now.wall_ns;
  job.status.progress = 0.0;
  job.last_progress_s = now.mono_s;
  if (store_) record(lane.id(), encode_start(job.request.job_id, job.status.started_ns), out);
  out.push_back({lane.id(), HandOverPlan{job.request.job_id, lane.id(), job.plan->payload}});
  log(lane.id(), Severity::kInfo,
      "job '" + job.request.job_id + "' executing (" + num(job.status.plan.duration_s) + " s, theta_max " +
          num(job.status.plan.peak_swing_rad) + " rad)",
      out);
  publish(job, out);
}

bool DispatcherCore::on_hand_over(const std::string& job_id, Now now) {
  auto it = jobs_.find(job_id);
  if (it == jobs_.end() || it->second.phase != Phase::kExecuting) return false;
  Job& job = it->second;
  // The controller's silence on this job counts from the hand-over itself (the store may
  // have held it back).
  if (!job.controller_seen) job.phase_start_s = std::max(job.phase_start_s, now.mono_s);
  return true;
}

}  // namespace crane::dispatch
