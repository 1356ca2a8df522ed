// The dispatcher core's transport orders: the steps of an order between two named locations.
//
//   to_pick   a move: the hook alone (its mass, pendulum and height) from where the crane stands
//             to the pick location, lowered to its cable
//   attach    AwaitingLoad: a LoadHandling LOAD_ATTACHED for the order (orders.load_handling:
//             confirm), or the dispatcher's own after orders.dwell_s (dwell); the load is then on
//             the hook
//   carry     a move: the load (the job's payload, the model's pendulum, the load's height) to the
//             drop location, lowered to its cable
//   release   AwaitingLoad: LOAD_RELEASED, or the dwell; the order succeeds
// Each move is planned, handed over and followed as a job's move is (scheduling.cpp,
// execution.cpp) under its own move id ("<job id>/to_pick", "<job id>/carry"), so that the
// controller's reports of one move are never taken for the other. A cancel or an emergency stop
// ends the order in any step; a load on the hook stays on it, and the final status says so
// (load_on_hook, and where in the reason text).

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"
#include "crane/plan/route.h"

namespace crane::dispatch {

using namespace rules;

DispatcherCore::MoveTarget DispatcherCore::move_target(const Job& job) const {
  const JobRequest& r = job.request;
  MoveTarget target;
  if (!job.resolved.order || job.status.step == OrderStep::kNone) {
    target.move_id = r.job_id;
    target.x_m = r.target_position_m;
    target.y_m = r.target_bridge_position_m;
    target.cable_travel_m = r.cable_travel_m;
    target.cable_end_m = r.cable_drop_m;
    target.payload_mass_kg = job.resolved.payload_mass_kg;
    target.load_height_m = job.resolved.load_height_m;
    target.pendulum_offset_m = config_.model.pendulum_offset_m;
    return target;
  }
  const ResolvedOrder& order = *job.resolved.order;
  const bool carry = job.status.step == OrderStep::kCarry;
  const config::Location& place = carry ? order.to : order.from;
  target.move_id = r.job_id + (carry ? "/carry" : "/to_pick");
  target.x_m = place.x_m;
  target.y_m = place.y_m;
  target.cable_travel_m = 0.0;  // the planner lifts as high as the floor asks
  target.cable_end_m = place.cable_m;
  target.payload_mass_kg = carry ? job.resolved.payload_mass_kg : order.hook_mass_kg;
  target.load_height_m = carry ? order.load_height_m : order.hook_height_m;
  target.pendulum_offset_m = carry ? config_.model.pendulum_offset_m : order.hook_pendulum_offset_m;
  return target;
}

std::optional<Error> DispatcherCore::check_order_route(const Lane& lane, const Job& job) const {
  // The carry is planned only once the load is on the hook: a carry without a way to its drop
  // location would leave the load hanging at the pick location. Its route is checked now.
  const ResolvedOrder& order = *job.resolved.order;
  const std::string key = lane.id() + "\n" + order.from.name + "\n" + order.to.name + "\n" +
                          text::number(order.load_height_m, 17) + "\n" + text::number(job.resolved.max_speed_mps, 17) +
                          "\n" + text::number(job.resolved.alpha_s_per_rad, 17);
  if (auto known = route_checks_.find(key); known != route_checks_.end()) return known->second;
  if (route_checks_.size() >= kRouteChecksKept) route_checks_.clear();
  plan::RouteTask task;
  task.start_x_m = order.from.x_m;
  task.start_y_m = order.from.y_m;
  task.start_cable_m = order.from.cable_m;
  task.target_x_m = order.to.x_m;
  task.target_y_m = order.to.y_m;
  task.target_cable_m = order.to.cable_m;
  task.load_height_m = order.load_height_m;
  task.pendulum_offset_m = config_.model.pendulum_offset_m;
  plan::PlannerSettings settings = config_.planner;
  settings.alpha = job.resolved.alpha_s_per_rad;
  settings.max_duration_s = config_.dispatcher.max_move_s;
  plan::RouteSettings route_settings = config_.route;
  route_settings.blend_corners = false;  // the same route exists either way; the planner blends
  auto route = plan::plan_route(task, config::floor_of(config_, lane.crane()), job.resolved.limits, job.resolved.runway,
                                settings, route_settings);
  std::optional<Error> answer;
  if (!route) {
    answer = route.error();
    answer->message = "the carry from '" + order.from.name + "' to '" + order.to.name + "': " + answer->message;
  }
  route_checks_.emplace(key, answer);
  return answer;
}

void DispatcherCore::order_move_done(Lane& lane, Job& job, Now now, Effects& out) {
  JobStatus& st = job.status;
  st.steps.push_back(StepReport{st.step, now.wall_ns, st.plan, st.outcome});
  const bool at_pick = st.step == OrderStep::kToPick;
  st.step = at_pick ? OrderStep::kAttach : OrderStep::kRelease;
  set_phase(job, Phase::kAwaitingLoad, now.mono_s, out);
  const ResolvedOrder& order = *job.resolved.order;
  const bool dwell = config_.orders.load_handling == config::LoadHandling::kDwell;
  const std::string wait = dwell ? "for " + num(config_.orders.dwell_s) + " s (orders.load_handling: dwell)"
                                 : "for its confirmation on crane/load_handling (at most " +
                                       num(config_.orders.confirm_timeout_s) + " s)";
  log(lane.id(), Severity::kInfo,
      "job '" + job.request.job_id + "' at location '" + (at_pick ? order.from.name : order.to.name) +
          "': waiting " + wait + " for the load to be " + (at_pick ? "attached" : "released"),
      out);
  publish(job, out);
}

void DispatcherCore::advance_awaiting_load(Lane& lane, Job& job, Now now, Effects& out) {
  const double waited = now.mono_s - job.phase_start_s;
  const bool attach = job.status.step == OrderStep::kAttach;
  if (config_.orders.load_handling == config::LoadHandling::kDwell) {
    if (waited < config_.orders.dwell_s) return;
    // A simulated plant: nobody attaches anything, the dispatcher confirms in the plant's place
    // (the simulator takes the same confirmation and hangs the load on its hook).
    const LoadHandling confirmation{lane.id(), job.request.job_id, attach, "crane-dispatcher", now.wall_ns};
    out.push_back({lane.id(), SendLoadHandling{confirmation}});
    take_load(lane, job, confirmation, now, out);
    return;
  }
  if (waited <= config_.orders.confirm_timeout_s) return;
  const std::string text = std::string("no confirmation that the load was ") + (attach ? "attached" : "released") +
                           " within " + num(config_.orders.confirm_timeout_s) +
                           " s (orders.confirm_timeout_s; crane/load_handling)";
  if (attach) {
    finish(&lane, job, Phase::kFailed, "attach_timeout", text, now, out);
  } else {
    finish(&lane, job, Phase::kFailed, "release_timeout", text, now, out);
  }
}

Effects DispatcherCore::on_load_handling(const LoadHandling& c, Now now) {
  Effects out;
  Lane* lane = lane_of(c.crane_id);
  const std::string what = std::string(c.attached ? "attached" : "released") + " for job '" + safe(c.job_id, kIdBytes) +
                           "' on crane '" + safe(c.crane_id, kIdBytes) + "' (by " +
                           (c.who.empty() ? std::string("nobody named") : safe(c.who, kIdBytes)) + ")";
  if (lane == nullptr) {
    log("", Severity::kWarn, "load " + what + " ignored: not a crane of this plant", out);
    return out;
  }
  if (lane->active != c.job_id || jobs_.at(lane->active).phase != Phase::kAwaitingLoad) {
    // Early, late, or for an order of another crane: only the step waiting for it takes it.
    if (c.who != "crane-dispatcher") {
      log(lane->id(), Severity::kInfo, "load " + what + " ignored: no order of the crane waits for it", out);
    }
    return out;
  }
  take_load(*lane, jobs_.at(lane->active), c, now, out);
  pump(*lane, now, out);
  return out;
}

void DispatcherCore::take_load(Lane& lane, Job& job, const LoadHandling& c, Now now, Effects& out) {
  JobStatus& st = job.status;
  const bool attach = st.step == OrderStep::kAttach;
  if (c.attached != attach) {
    log(lane.id(), Severity::kInfo,
        "job '" + job.request.job_id + "': load " + (c.attached ? "attached" : "released") +
            " ignored: the order waits for the load to be " + (attach ? "attached" : "released"),
        out);
    return;
  }
  st.steps.push_back(StepReport{st.step, now.wall_ns, {}, {}});
  st.load_on_hook = attach;
  const ResolvedOrder& order = *job.resolved.order;
  log(lane.id(), Severity::kInfo,
      "job '" + job.request.job_id + "': load " + (attach ? "attached at '" + order.from.name : "released at '" + order.to.name) +
          "' (confirmed by " + (c.who.empty() ? std::string("nobody named") : safe(c.who, kIdBytes)) + ")",
      out);
  if (!attach) {
    // The order's outcome: where the carry ended, its residual swing, the largest swing of every move.
    for (const StepReport& step : st.steps) {
      if (step.outcome.valid) st.outcome.max_swing_rad = std::max(st.outcome.max_swing_rad, step.outcome.max_swing_rad);
    }
    st.step = OrderStep::kDone;
    finish(&lane, job, Phase::kSucceeded, "", "", now, out);
    return;
  }
  // The carry: a move of its own, planned from where the hook is now.
  st.step = OrderStep::kCarry;
  job.plan.reset();
  job.plan_attempts = 0;
  job.controller_seen = false;
  job.stop.reset();
  job.contact_back_s = 0.0;
  const MoveTarget target = move_target(job);
  job.move_id = target.move_id;
  job.target_x_m = target.x_m;
  job.target_y_m = target.y_m;
  set_phase(job, Phase::kAwaitingRest, now.mono_s, out);
  publish(job, out);
  advance(lane, job, now, out);
}

std::string DispatcherCore::load_note(const Lane* lane, const Job& job) const {
  if (!job.status.load_on_hook) return "";
  std::string where;
  if (lane != nullptr && lane->latest()) {
    const TelemetrySummary& t = *lane->latest();
    where = lane->crane().bridge ? " at (" + num(t.trolley_position_m) + ", " + num(t.bridge_position_m) + ") m"
                                 : " at " + num(t.trolley_position_m) + " m";
  }
  return "; the load is on the hook" + where + ", held there (never dropped)";
}

}  // namespace crane::dispatch
