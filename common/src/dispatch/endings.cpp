// The dispatcher core's endings and statuses: a job's final state and its measured outcome, the
// checked phase changes, the statuses it publishes and the final jobs it keeps in memory.

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"
#include "crane/dispatch/store_records.h"

namespace crane::dispatch {

using namespace rules;

namespace {

Severity severity_of_ending(Phase phase, const std::string& code) {
  switch (phase) {
    case Phase::kFailed:
    case Phase::kRejected: return Severity::kWarn;
    case Phase::kCancelled: return code.starts_with("emergency_stop") ? Severity::kWarn : Severity::kInfo;
    default: return Severity::kInfo;
  }
}

}  // namespace

void DispatcherCore::finish(Lane* lane, Job& job, Phase phase, const std::string& code, const std::string& text,
                            Now now, Effects& out) {
  const std::string key = lane ? lane->id() : lane_key(job.request.crane_id);
  set_phase(job, phase, now.mono_s, out);
  JobStatus& st = job.status;
  st.reason_code = text::fit(code, kIdBytes);
  // An order that did not succeed says where its load is (a stopped order holds it).
  st.reason_text = text::fit(phase == Phase::kSucceeded ? text : text + load_note(lane, job), kTextBytes);
  job.stop.reset();  // (after the copies: `code` and `text` may be its strings)
  st.finished_ns = now.wall_ns;
  st.queue_position = 0;
  if (phase == Phase::kSucceeded) st.progress = 1.0;
  if (store_) record(key, encode_final(job.request, st), out);
  publish(job, out);
  std::string line = "job '" + job.request.job_id + "' " + to_string(st.state);
  if (!st.reason_code.empty()) line += ": " + st.reason_code + ": " + st.reason_text;
  if (st.outcome.valid) {
    line += " (final error " + num(st.outcome.final_position_error_m * 1e3) + " mm, max swing " +
            num(st.outcome.max_swing_rad) + " rad, residual " + num(st.outcome.residual_swing_rad) + " rad, " +
            std::to_string(st.outcome.telemetry_samples) + " samples)";
  }
  log(key, severity_of_ending(phase, st.reason_code), line, out);
  if (lane && lane->active == job.request.job_id) lane->active.clear();  // the caller pumps
  remember_final(job.request.job_id, out);  // last: may forget an older job (never `job`)
}

void DispatcherCore::set_phase(Job& job, Phase phase, double now_s, Effects& out) {
  if (!transition_allowed(job.phase, phase)) {
    ++illegal_transitions_;
    log(lane_key(job.request.crane_id), Severity::kError,
        "internal error: job '" + job.request.job_id + "' moved from phase " + to_string(job.phase) + " to " +
            to_string(phase) + ", which the phase graph does not allow",
        out);
  }
  job.phase = phase;
  job.phase_start_s = now_s;
  job.status.state = public_state(phase);
}

void DispatcherCore::fill_outcome(const Lane& lane, Job& job) const {
  MoveOutcome& o = job.status.outcome;
  const MoveMetrics& m = lane.metrics;
  const auto& latest = lane.latest();
  o.valid = latest.has_value();  // the measured position, or no outcome
  const double x = latest ? latest->trolley_position_m : 0.0;
  const double y = latest ? latest->bridge_position_m : 0.0;
  o.final_position_m = x;
  o.final_bridge_position_m = y;
  // The distance in the plane; a crane without a bridge reports y = 0 and names no target y.
  o.final_position_error_m =
      latest ? std::hypot(x - job.target_x_m, y - job.target_y_m) : 0.0;
  // The controller saw every sample the crane sent it (also while the dispatcher was out of
  // contact): its figures for this move count too.
  double max_swing = m.max_swing, residual_swing = m.residual_swing;
  const ControllerReport& c = lane.controller();
  if (c.job_id == job.move_id || c.last_job_id == job.move_id) {
    max_swing = std::max(max_swing, c.max_swing_rad);
    residual_swing = std::max(residual_swing, c.residual_swing_rad);
  }
  o.max_swing_rad = max_swing;
  o.residual_swing_rad = residual_swing;
  o.max_speed_mps = m.max_speed;
  o.max_bridge_speed_mps = m.max_bridge_speed;
  o.telemetry_samples = m.samples;
  o.telemetry_gap_max_s = m.max_gap_s;
}

void DispatcherCore::publish(const Job& job, Effects& out) const {
  out.push_back({lane_key(job.request.crane_id), PublishStatus{job.status}});
}

void DispatcherCore::publish_queue_positions(Lane& lane, Effects& out) {
  int position = 0;
  for (const auto& id : lane.queued()) {
    Job& job = jobs_.at(id);
    if (job.status.queue_position != ++position) {
      job.status.queue_position = position;
      publish(job, out);
    }
  }
}

void DispatcherCore::remember_final(const std::string& job_id, Effects& out) {
  final_order_.push_back(job_id);
  while (final_order_.size() > kRetainedFinalStatuses) {
    const std::string oldest = std::move(final_order_.front());
    final_order_.pop_front();
    auto it = jobs_.find(oldest);
    if (it == jobs_.end()) continue;
    out.push_back({lane_key(it->second.request.crane_id), RetireStatus{oldest}});
    if (is_final(it->second.phase)) jobs_.erase(it);  // the store remembers it
  }
}

}  // namespace crane::dispatch
