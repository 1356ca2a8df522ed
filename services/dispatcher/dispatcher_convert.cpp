#include "dispatcher_convert.h"

#include "crane/dds/convert.h"
#include "crane/util/interface_bounds.h"

#include <memory>

namespace crane::services {

dispatch::JobRequest from_idl(const crane_dds::JobRequest& r) {
  dispatch::JobRequest out;
  out.job_id = r.job_id().to_string();
  out.crane_id = r.crane_id().to_string();
  out.target_position_m = r.target_position_m();
  out.cable_travel_m = r.cable_travel_m();
  out.cable_drop_m = r.cable_drop_m();
  out.max_speed_mps = r.max_speed_mps();
  out.alpha_s_per_rad = r.alpha_s_per_rad();
  out.priority = r.priority();
  out.submitter = r.submitter().to_string();
  out.payload_mass_kg = r.payload_mass_kg();
  out.target_bridge_position_m = r.target_bridge_position_m();
  out.from_location = r.from_location().to_string();
  out.to_location = r.to_location().to_string();
  out.load_height_m = r.load_height_m();
  return out;
}

std::optional<dispatch::LoadHandling> from_idl(const crane_dds::LoadHandling& c) {
  if (c.action() != crane_dds::LOAD_ATTACHED && c.action() != crane_dds::LOAD_RELEASED) return std::nullopt;
  return dispatch::LoadHandling{c.crane_id().to_string(), c.job_id().to_string(), c.action() == crane_dds::LOAD_ATTACHED,
                                c.who().to_string(), c.issued_ns()};
}

crane_dds::LoadHandling to_idl(const dispatch::LoadHandling& c) {
  crane_dds::LoadHandling out;
  out.crane_id(c.crane_id);
  out.job_id(c.job_id);
  out.action(c.attached ? crane_dds::LOAD_ATTACHED : crane_dds::LOAD_RELEASED);
  out.who(c.who);
  out.issued_ns(c.issued_ns);
  return out;
}

namespace {

/// The IDL's stop kinds (a reset is a ResetCommand of its own since interface version 5).
std::optional<dispatch::StopKind> stop_kind_of(crane_dds::StopKind kind) {
  switch (kind) {
    case crane_dds::STOP_CANCEL_JOB: return dispatch::StopKind::kCancelJob;
    case crane_dds::STOP_EMERGENCY: return dispatch::StopKind::kEmergency;
  }
  return std::nullopt;  // a value outside the enum
}

crane_dds::JobState job_state_of(dispatch::JobState state) {
  switch (state) {
    case dispatch::JobState::kQueued: return crane_dds::JOB_QUEUED;
    case dispatch::JobState::kPlanning: return crane_dds::JOB_PLANNING;
    case dispatch::JobState::kExecuting: return crane_dds::JOB_EXECUTING;
    case dispatch::JobState::kSucceeded: return crane_dds::JOB_SUCCEEDED;
    case dispatch::JobState::kFailed: return crane_dds::JOB_FAILED;
    case dispatch::JobState::kRejected: return crane_dds::JOB_REJECTED;
    case dispatch::JobState::kCancelled: return crane_dds::JOB_CANCELLED;
  }
  return crane_dds::JOB_FAILED;  // not an enumerator: never claim more than failed
}

crane_dds::OrderStep order_step_of(dispatch::OrderStep step) {
  switch (step) {
    case dispatch::OrderStep::kNone: return crane_dds::STEP_NONE;
    case dispatch::OrderStep::kToPick: return crane_dds::STEP_TO_PICK;
    case dispatch::OrderStep::kAttach: return crane_dds::STEP_ATTACH;
    case dispatch::OrderStep::kCarry: return crane_dds::STEP_CARRY;
    case dispatch::OrderStep::kRelease: return crane_dds::STEP_RELEASE;
    case dispatch::OrderStep::kDone: return crane_dds::STEP_DONE;
  }
  return crane_dds::STEP_NONE;
}

void fill(crane_dds::PlanSummary& p, const dispatch::PlanSummary& s) {
  p.valid(s.valid);
  p.duration_s(s.duration_s);
  p.peak_swing_rad(s.peak_swing_rad);
  p.cruise_speed_mps(s.cruise_speed_mps);
  p.objective(s.objective);
  p.tf1_s(s.tf1_s);
  p.tf2_s(s.tf2_s);
}

void fill(crane_dds::MoveOutcome& o, const dispatch::MoveOutcome& s) {
  o.valid(s.valid);
  o.final_position_m(s.final_position_m);
  o.final_position_error_m(s.final_position_error_m);
  o.max_swing_rad(s.max_swing_rad);
  o.residual_swing_rad(s.residual_swing_rad);
  o.max_speed_mps(s.max_speed_mps);
  o.telemetry_samples(s.telemetry_samples);
  o.telemetry_gap_max_s(s.telemetry_gap_max_s);
  o.final_bridge_position_m(s.final_bridge_position_m);
  o.max_bridge_speed_mps(s.max_bridge_speed_mps);
}

}  // namespace

std::optional<dispatch::StopCommand> from_idl(const crane_dds::StopCommand& s) {
  const auto kind = stop_kind_of(s.kind());
  if (!kind) return std::nullopt;
  dispatch::StopCommand out;
  out.crane_id = s.crane_id().to_string();
  out.kind = *kind;
  out.job_id = s.job_id().to_string();
  out.submitter = s.submitter().to_string();
  out.issued_ns = s.issued_ns();
  return out;
}

dispatch::StopCommand from_idl(const crane_dds::ResetCommand& r) {
  dispatch::StopCommand out;
  out.crane_id = r.crane_id().to_string();
  out.kind = dispatch::StopKind::kReset;
  out.submitter = dds::who_asked(r);
  out.issued_ns = r.issued_ns();
  return out;
}

dispatch::Plan from_idl(const crane_dds::Plan& p) {
  dispatch::Plan out;
  out.job_id = p.job_id().to_string();
  out.crane_id = p.crane_id().to_string();
  out.feasible = p.feasible();
  out.reason_code = p.reason_code().to_string();
  out.reason_text = p.reason_text().to_string();
  out.summary = {true, p.duration_s(), p.peak_swing_rad(), p.cruise_speed_mps(), p.objective(), p.tf1_s(), p.tf2_s()};
  out.payload = std::make_shared<const crane_dds::Plan>(p);
  return out;
}

std::optional<dispatch::ControllerReport> from_idl(const crane_dds::ControllerStatus& s) {
  const std::optional<dispatch::ControllerState> state = dds::from_idl(s.state());
  const std::optional<dispatch::MoveEnd> last_job_end = dds::from_idl(s.last_job_end());
  if (!state || !last_job_end) return std::nullopt;
  dispatch::ControllerReport out;
  out.crane_id = s.crane_id().to_string();
  out.job_id = s.job_id().to_string();
  out.state = *state;
  out.move_time_s = s.move_time_s();
  out.move_duration_s = s.move_duration_s();
  out.max_swing_rad = s.max_swing_rad();
  out.residual_swing_rad = s.residual_swing_rad();
  out.last_job_id = s.last_job_id().to_string();
  out.last_job_end = *last_job_end;
  out.last_job_end_position_m = s.last_job_end_position_m();
  out.last_job_end_bridge_position_m = s.last_job_end_bridge_position_m();
  out.trolley_at_rest = s.trolley_at_rest();
  out.supervised = s.supervised();
  out.refusals = s.refusals();
  out.refused_job_id = s.refused_job_id().to_string();
  out.refusal_code = s.refusal_code().to_string();
  out.refusal_text = s.refusal_text().to_string();
  return out;
}

dispatch::TelemetrySummary from_idl(const crane_dds::Telemetry& t) {
  return {t.crane_id().to_string(), t.trolley_position_m(), t.trolley_speed_mps(), t.cable_length_m(),
          t.cable_speed_mps(),      t.swing_rad(),          t.swing_rate_radps(), t.bridge_position_m(),
          t.bridge_speed_mps(),     t.swing_y_rad(),        t.swing_y_rate_radps()};
}

crane_dds::JobStatus to_idl(const dispatch::JobStatus& s) {
  // The core keeps ids below 64 and texts below 256 bytes, cut at character boundaries.
  crane_dds::JobStatus out;
  out.job_id(s.job_id);
  out.crane_id(s.crane_id);
  out.state(job_state_of(s.state));
  out.reason_code(s.reason_code);
  out.reason_text(s.reason_text);
  out.progress(s.progress);
  out.queue_position(s.queue_position);
  out.submitted_ns(s.submitted_ns);
  out.started_ns(s.started_ns);
  out.finished_ns(s.finished_ns);
  out.start_position_m(s.start_position_m);
  out.target_position_m(s.target_position_m);
  out.start_bridge_position_m(s.start_bridge_position_m);
  out.target_bridge_position_m(s.target_bridge_position_m);
  fill(out.plan(), s.plan);
  fill(out.outcome(), s.outcome);
  out.from_location(s.from_location);
  out.to_location(s.to_location);
  out.step(order_step_of(s.step));
  out.load_on_hook(s.load_on_hook);
  for (const dispatch::StepReport& step : s.steps) {
    if (out.steps().size() >= bounds::kOrderSteps) break;
    crane_dds::StepReport report;
    report.step(order_step_of(step.step));
    report.finished_ns(step.finished_ns);
    fill(report.plan(), step.plan);
    fill(report.outcome(), step.outcome);
    out.steps().push_back(report);
  }
  return out;
}

crane_dds::PlanRequest to_idl(const dispatch::PlanRequest& r) {
  crane_dds::PlanRequest out;
  out.job_id(r.job_id);
  out.crane_id(r.crane_id);
  out.start_position_m(r.start_position_m);
  out.target_position_m(r.target_position_m);
  out.cable_start_m(r.cable_start_m);
  out.cable_travel_m(r.cable_travel_m);
  out.cable_end_m(r.cable_end_m);
  out.max_speed_mps(r.max_speed_mps);
  out.alpha_s_per_rad(r.alpha_s_per_rad);
  out.attempt(r.attempt);
  out.payload_mass_kg(r.payload_mass_kg);
  out.start_bridge_position_m(r.start_bridge_position_m);
  out.target_bridge_position_m(r.target_bridge_position_m);
  out.bridge_speed_max_mps(r.bridge_speed_max_mps);
  out.load_height_m(r.load_height_m);
  out.pendulum_offset_m(r.pendulum_offset_m);
  return out;
}

crane_dds::StopCommand to_idl(const dispatch::StopCommand& s) {
  crane_dds::StopCommand out;
  out.crane_id(s.crane_id);
  // The core sends cancels and emergency stops only; a reset is never a StopCommand.
  out.kind(s.kind == dispatch::StopKind::kEmergency ? crane_dds::STOP_EMERGENCY : crane_dds::STOP_CANCEL_JOB);
  out.job_id(s.job_id);
  out.submitter(s.submitter);
  out.issued_ns(s.issued_ns);
  return out;
}

}  // namespace crane::services
