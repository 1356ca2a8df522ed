#include "crane/dispatch/dispatcher_core.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "crane/dispatch/journal_records.h"
#include "crane/plan/task.h"
#include "crane/util/text.h"

namespace crane::dispatch {
namespace {

constexpr std::size_t kIdBytes = 63;     // string<64>
constexpr std::size_t kTextBytes = 255;  // string<256>
constexpr std::size_t kMaxLatchedListed = 64;  // DispatcherStatus.emergency_stopped_cranes bound
/// A stopping job the controller never reported (the cancel overtook the hand-over and the
/// controller is idle at rest): it never moved once this long has passed.
constexpr double kNeverStartedS = 2.0;
/// Reliable samples written while out of contact arrive in a burst: decide after this long.
constexpr double kBacklogS = 0.3;
/// Planners silent this long are forgotten.
constexpr double kForgetPlannerS = 60.0;

std::string num(double v) { return text::number(v); }

/// External text (from the bus or the job store) made printable; our own texts are valid UTF-8.
std::string safe(const std::string& s, std::size_t max_bytes = kTextBytes) {
  return text::is_clean_text(s, max_bytes) ? s : text::printable(s, max_bytes);
}

/// The measured trolley position / cable length as a planning start: a crane that stopped a
/// hair beyond a rail end or cable limit starts from the limit itself (within slack_m).
double onto_range(double value, double lo, double hi, double slack_m) {
  if (value < lo && value > lo - slack_m) return lo;
  if (value > hi && value < hi + slack_m) return hi;
  return value;
}

/// At rest: trolley and hoist still, and the swing amplitude (from angle and rate, with the
/// pendulum frequency sqrt(g / L)) small, so that a payload swinging through zero is not.
bool at_rest(const TelemetrySummary& t, double gravity_mps2, const config::DispatcherConfig& d) {
  const double omega = std::sqrt(gravity_mps2 / std::max(t.cable_length_m, 1e-3));
  const double amplitude = std::hypot(t.swing_rad, t.swing_rate_radps / omega);
  return std::abs(t.trolley_speed_mps) < d.rest_speed_mps && std::abs(t.cable_speed_mps) < d.rest_speed_mps &&
         amplitude < d.rest_swing_rad;
}

bool controller_free(ControllerState s) {
  return s == ControllerState::kIdle || s == ControllerState::kDone || s == ControllerState::kStopped;
}

bool controller_busy(ControllerState s) {
  return s == ControllerState::kTracking || s == ControllerState::kSettling || s == ControllerState::kStopping;
}

bool finite(const TelemetrySummary& t) {
  return std::isfinite(t.trolley_position_m) && std::isfinite(t.trolley_speed_mps) &&
         std::isfinite(t.cable_length_m) && std::isfinite(t.cable_speed_mps) && std::isfinite(t.swing_rad) &&
         std::isfinite(t.swing_rate_radps);
}

bool finite(const ControllerReport& r) {
  return std::isfinite(r.move_time_s) && std::isfinite(r.move_duration_s) && std::isfinite(r.max_swing_rad) &&
         std::isfinite(r.residual_swing_rad) && std::isfinite(r.last_job_end_position_m);
}

bool finite(const PlanSummary& p) {
  return std::isfinite(p.duration_s) && std::isfinite(p.peak_swing_rad) && std::isfinite(p.cruise_speed_mps) &&
         std::isfinite(p.objective) && std::isfinite(p.tf1_s) && std::isfinite(p.tf2_s);
}

/// A requested number as a status echoes it: a status holds finite numbers only (a rejected
/// request's NaN target is published as 0).
double echo(double v) { return std::isfinite(v) ? v : 0.0; }

bool moving_phase(Phase p) { return p == Phase::kExecuting || p == Phase::kStopping || p == Phase::kOutOfContact; }

}  // namespace

// ------------------------------------------------------------------------------ names

bool is_final(JobState s) { return s >= JobState::kSucceeded; }

const char* to_string(JobState s) {
  switch (s) {
    case JobState::kQueued: return "QUEUED";
    case JobState::kPlanning: return "PLANNING";
    case JobState::kExecuting: return "EXECUTING";
    case JobState::kSucceeded: return "SUCCEEDED";
    case JobState::kFailed: return "FAILED";
    case JobState::kRejected: return "REJECTED";
    case JobState::kCancelled: return "CANCELLED";
  }
  return "?";
}

const char* to_string(ControllerState s) {
  switch (s) {
    case ControllerState::kIdle: return "IDLE";
    case ControllerState::kTracking: return "TRACKING";
    case ControllerState::kSettling: return "SETTLING";
    case ControllerState::kDone: return "DONE";
    case ControllerState::kStopping: return "STOPPING";
    case ControllerState::kStopped: return "STOPPED";
    case ControllerState::kFault: return "FAULT";
    case ControllerState::kEmergencyStop: return "EMERGENCY_STOP";
  }
  return "?";
}

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kQueued: return "queued";
    case Phase::kAwaitingRest: return "awaiting_rest";
    case Phase::kPlanning: return "planning";
    case Phase::kHandingOver: return "handing_over";
    case Phase::kExecuting: return "executing";
    case Phase::kStopping: return "stopping";
    case Phase::kOutOfContact: return "out_of_contact";
    case Phase::kSucceeded: return "succeeded";
    case Phase::kFailed: return "failed";
    case Phase::kRejected: return "rejected";
    case Phase::kCancelled: return "cancelled";
  }
  return "?";
}

JobState public_state(Phase p) {
  switch (p) {
    case Phase::kQueued: return JobState::kQueued;
    case Phase::kAwaitingRest:
    case Phase::kPlanning:
    case Phase::kHandingOver: return JobState::kPlanning;
    case Phase::kExecuting:
    case Phase::kStopping:
    case Phase::kOutOfContact: return JobState::kExecuting;
    case Phase::kSucceeded: return JobState::kSucceeded;
    case Phase::kFailed: return JobState::kFailed;
    case Phase::kRejected: return JobState::kRejected;
    case Phase::kCancelled: return JobState::kCancelled;
  }
  return JobState::kFailed;
}

namespace {
Phase phase_of(JobState s) {
  switch (s) {
    case JobState::kSucceeded: return Phase::kSucceeded;
    case JobState::kFailed: return Phase::kFailed;
    case JobState::kRejected: return Phase::kRejected;
    case JobState::kCancelled: return Phase::kCancelled;
    default: return Phase::kQueued;
  }
}
}  // namespace

// ------------------------------------------------------------------------------ set-up

DispatcherCore::DispatcherCore(const config::PlantConfig& config, bool store)
    : config_(config), store_(store) {
  for (const auto& crane : config_.cranes) lanes_[crane.id].crane = crane;
}

DispatcherCore::Lane* DispatcherCore::lane_of(const std::string& crane_id) {
  auto it = lanes_.find(crane_id);
  return it == lanes_.end() ? nullptr : &it->second;
}

const DispatcherCore::Lane* DispatcherCore::lane_of(const std::string& crane_id) const {
  auto it = lanes_.find(crane_id);
  return it == lanes_.end() ? nullptr : &it->second;
}

std::string DispatcherCore::lane_key(const std::string& crane_id) const {
  return lanes_.count(crane_id) ? crane_id : std::string();
}

const JobStatus* DispatcherCore::status(const std::string& job_id) const {
  auto it = jobs_.find(job_id);
  return it == jobs_.end() ? nullptr : &it->second.status;
}

std::optional<Phase> DispatcherCore::phase(const std::string& job_id) const {
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second.phase;
}

bool DispatcherCore::emergency_stopped(const std::string& crane_id) const {
  const Lane* lane = lane_of(crane_id);
  return lane != nullptr && lane->latch.has_value();
}

HeartbeatInfo DispatcherCore::heartbeat() const {
  HeartbeatInfo beat;
  for (const auto& [id, lane] : lanes_) {
    beat.jobs_active += lane.active.empty() ? 0 : 1;
    beat.jobs_queued += static_cast<std::uint32_t>(lane.queue.size());
    if (lane.latch && beat.emergency_stopped_cranes.size() < kMaxLatchedListed) {
      beat.emergency_stopped_cranes.push_back(id);
    }
  }
  return beat;
}

// ------------------------------------------------------------------------------ intake

Effects DispatcherCore::on_request(const JobRequest& request, Now now) {
  Effects out;
  if (auto problem = text::text_problem(request.job_id, kIdBytes, false)) {
    // (dds::Reader refuses these before they get here; belt and braces.) Nothing to answer to.
    log("", "job request with an unusable job id dropped (" + *problem + "): '" +
                text::printable(request.job_id, 64) + "'",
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

bool DispatcherCore::look_up(const JobRequest& request, const std::optional<Error>& invalid, Now now, Effects& out) {
  if (!store_) return false;
  if (lookups_.count(request.job_id)) return true;  // the same id again: one answer will do
  if (lookups_.size() >= kMaxPendingLookups) {
    Job job;
    job.request.job_id = request.job_id;
    job.order = next_order_++;
    job.status.job_id = request.job_id;
    job.status.submitted_ns = now.wall_ns;
    Job& stored = jobs_.emplace(request.job_id, std::move(job)).first->second;
    finish(nullptr, stored, Phase::kRejected, "dispatcher_busy",
           std::to_string(lookups_.size()) + " job requests wait for the job store; try again later", now, out);
    return true;
  }
  lookups_.emplace(request.job_id, PendingLookup{request, invalid});
  out.push_back({"", LookupJob{request.job_id}});
  return true;
}

Effects DispatcherCore::on_lookup(const std::string& job_id, const std::optional<std::string>& final_record, Now now) {
  Effects out;
  auto pending = lookups_.find(job_id);
  if (pending == lookups_.end()) return out;
  const PendingLookup waiting = std::move(pending->second);
  lookups_.erase(pending);
  if (jobs_.count(job_id)) {  // answered meanwhile (a restore, say): the status it has
    publish(jobs_.at(job_id), out);
    return out;
  }
  if (final_record) {
    auto decoded = decode_record(*final_record);
    if (decoded && decoded->kind == JournalRecord::Kind::kFinal && decoded->request.job_id == job_id) {
      // A job that ended long ago: its stored status again, never run twice.
      Job job;
      job.request = decoded->request;
      job.status = decoded->status;
      job.status.job_id = job_id;
      job.status.crane_id = job.request.crane_id;
      job.status.target_position_m = echo(job.request.target_position_m);
      job.phase = phase_of(job.status.state);
      job.order = next_order_++;
      publish(jobs_.emplace(job_id, std::move(job)).first->second, out);
      remember_final(job_id, out);
      return out;
    }
    // A stored record this dispatcher cannot read: the id is known, so it must not run.
    log("", "job '" + job_id + "': its stored record is unreadable (" +
                (decoded ? std::string("not a final record") : decoded.error().message) +
                "); the request is dropped, never run twice",
        out);
    return out;
  }
  if (waiting.invalid) {
    take_invalid(waiting.request, *waiting.invalid, now, out);
  } else {
    take_new(waiting.request, now, out);
  }
  return out;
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
  log(lane_key(st.crane_id), "job '" + job_id + "' rejected: job_store_error: " + st.reason_text, out);
  return out;
}

void DispatcherCore::take_new(const JobRequest& request, Now now, Effects& out) {
  Job job;
  job.request = request;
  if (!text::is_clean_text(job.request.crane_id, kIdBytes)) job.request.crane_id.clear();
  if (!text::is_clean_text(job.request.submitter, kIdBytes)) job.request.submitter.clear();
  job.order = next_order_++;
  job.status.job_id = request.job_id;
  job.status.crane_id = job.request.crane_id;
  job.status.target_position_m = echo(request.target_position_m);
  job.status.submitted_ns = now.wall_ns;
  Job& stored = jobs_.emplace(request.job_id, std::move(job)).first->second;

  if (!text::is_clean_text(request.crane_id, kIdBytes)) {
    finish(nullptr, stored, Phase::kRejected, "bad_crane_id",
           "crane_id is not usable (" + text::text_problem(request.crane_id, kIdBytes).value_or("?") + "): '" +
               text::printable(request.crane_id, 64) + "'",
           now, out);
    return;
  }
  if (!text::is_clean_text(request.submitter, kIdBytes)) {
    finish(nullptr, stored, Phase::kRejected, "bad_field",
           "submitter is not usable (" + text::text_problem(request.submitter, kIdBytes).value_or("?") + ")", now,
           out);
    return;
  }
  Effects admitted = admit(stored, now);
  out.insert(out.end(), std::make_move_iterator(admitted.begin()), std::make_move_iterator(admitted.end()));
}

Effects DispatcherCore::on_invalid_request(const JobRequest& request, const Error& error, Now now) {
  Effects out;
  if (!text::is_clean_text(request.job_id, kIdBytes, false)) {
    log("", "invalid job request dropped (job id not echoable): " + safe(error.code, kIdBytes), out);
    return out;
  }
  if (auto it = jobs_.find(request.job_id); it != jobs_.end()) {
    publish(it->second, out);  // a restarted dispatcher handed the same request again
    return out;
  }
  if (!look_up(request, error, now, out)) take_invalid(request, error, now, out);
  return out;
}

void DispatcherCore::take_invalid(const JobRequest& request, const Error& error, Now now, Effects& out) {
  // Nothing of a refused request but its id is trusted: its numbers are not echoed (a status
  // must itself pass a reader's validation) nor stored but in its final record.
  Job job;
  job.request.job_id = request.job_id;
  if (text::is_clean_text(request.crane_id, kIdBytes)) job.request.crane_id = request.crane_id;
  if (text::is_clean_text(request.submitter, kIdBytes)) job.request.submitter = request.submitter;
  job.order = next_order_++;
  job.status.job_id = request.job_id;
  job.status.crane_id = job.request.crane_id;
  job.status.submitted_ns = now.wall_ns;
  Job& stored = jobs_.emplace(request.job_id, std::move(job)).first->second;
  const std::string code = text::is_clean_text(error.code, kIdBytes, false) ? error.code : "bad_field";
  finish(nullptr, stored, Phase::kRejected, code, safe(error.message), now, out);
}

Effects DispatcherCore::admit(Job& job, Now now) {
  Effects out;
  if (auto error = validate(job.request, job)) {
    finish(nullptr, job, Phase::kRejected, error->code, error->message, now, out);
    return out;
  }
  Lane& lane = *lane_of(job.request.crane_id);
  if (static_cast<int>(lane.queue.size()) >= config_.dispatcher.queue_limit) {
    finish(nullptr, job, Phase::kRejected, "queue_full",
           "crane '" + lane.crane.id + "' has " + std::to_string(lane.queue.size()) +
               " jobs queued (dispatcher.queue_limit)",
           now, out);
    return out;
  }
  set_phase(job, Phase::kQueued, now.mono_s);
  if (store_) record(lane.crane.id, encode_accept(job.request, job.status.submitted_ns), out);
  lane.queue.push_back(job.request.job_id);
  sort_queue(lane);
  log(lane.crane.id, "job '" + job.request.job_id + "' queued (target " + num(job.request.target_position_m) + " m)",
      out);
  publish_queue_positions(lane, out);
  pump(lane, now, out);
  return out;
}

std::optional<Error> DispatcherCore::validate(const JobRequest& r, Job& job) const {
  const Lane* lane = lane_of(r.crane_id);
  if (lane == nullptr) {
    std::string known;
    for (const auto& [id, l] : lanes_) known += (known.empty() ? "'" : ", '") + id + "'";
    return Error{"unknown_crane", "crane '" + r.crane_id + "' is not a crane of this plant (known: " + known + ")"};
  }
  if (lane->latch) {
    return Error{"emergency_stopped", "crane '" + r.crane_id + "' is emergency-stopped (" + lane->latch->by +
                                          "); a STOP_RESET for it releases the latch"};
  }
  const std::pair<const char*, double> numbers[] = {{"target_position_m", r.target_position_m},
                                                    {"cable_travel_m", r.cable_travel_m},
                                                    {"cable_drop_m", r.cable_drop_m},
                                                    {"max_speed_mps", r.max_speed_mps},
                                                    {"alpha_s_per_rad", r.alpha_s_per_rad},
                                                    {"payload_mass_kg", r.payload_mass_kg}};
  for (const auto& [name, value] : numbers) {
    if (!std::isfinite(value)) return Error{"not_finite", std::string(name) + " must be a finite number, got " + num(value)};
  }
  const config::CraneConfig& crane = lane->crane;
  const plan::CraneLimits& limits = crane.limits;
  if (r.max_speed_mps < 0.0 || r.max_speed_mps > limits.trolley_speed_max_mps) {
    return Error{"bad_speed_limit", "max_speed_mps must be in (0, " + num(limits.trolley_speed_max_mps) +
                                        "] (0 = plant limit), got " + num(r.max_speed_mps)};
  }
  if (r.alpha_s_per_rad < 0.0 || r.alpha_s_per_rad > config_.planner.alpha_max) {
    return Error{"bad_alpha", "alpha_s_per_rad must be in (0, " + num(config_.planner.alpha_max) +
                                  "] (0 = plant default; planner.alpha_max), got " + num(r.alpha_s_per_rad)};
  }
  if (r.payload_mass_kg < 0.0 || r.payload_mass_kg > crane.payload_max_kg) {
    return Error{"overload", "payload_mass_kg must be in (0, " + num(crane.payload_max_kg) +
                                 "] (0 = the plant model's; crane.payload_max_kg, the rated load), got " +
                                 num(r.payload_mass_kg)};
  }
  job.max_speed_mps = r.max_speed_mps > 0.0 ? r.max_speed_mps : limits.trolley_speed_max_mps;
  job.alpha = r.alpha_s_per_rad > 0.0 ? r.alpha_s_per_rad : config_.planner.alpha;

  // Rail and cable checks of the core, from where the crane is now (or is parked).
  const double slack = config_.dispatcher.limit_slack_m;
  plan::Task task;
  task.start_m = onto_range(lane->latest ? lane->latest->trolley_position_m : crane.park_position_m, limits.rail_min_m,
                            limits.rail_max_m, slack);
  task.cable_start_m = onto_range(lane->latest ? lane->latest->cable_length_m : crane.park_cable_m, limits.cable_min_m,
                                  limits.cable_max_m, slack);
  task.target_m = r.target_position_m;
  task.cable_travel_m = r.cable_travel_m;
  task.cable_end_m = r.cable_drop_m;
  plan::CraneLimits job_limits = limits;
  job_limits.trolley_speed_max_mps = job.max_speed_mps;
  if (auto error = plan::validate_task(task, job_limits)) return error;
  return std::nullopt;
}

void DispatcherCore::sort_queue(Lane& lane) {
  std::stable_sort(lane.queue.begin(), lane.queue.end(), [&](const std::string& a, const std::string& b) {
    const Job& ja = jobs_.at(a);
    const Job& jb = jobs_.at(b);
    if (ja.request.priority != jb.request.priority) return ja.request.priority > jb.request.priority;
    return ja.order < jb.order;
  });
}

void DispatcherCore::publish_queue_positions(Lane& lane, Effects& out) {
  for (std::size_t i = 0; i < lane.queue.size(); ++i) {
    Job& job = jobs_.at(lane.queue[i]);
    const int position = static_cast<int>(i) + 1;
    if (job.status.queue_position != position || job.status.state != JobState::kQueued) {
      job.status.queue_position = position;
      job.status.state = JobState::kQueued;
      publish(job, out);
    }
  }
}

// ------------------------------------------------------------------------------ scheduling

std::string DispatcherCore::missing_component(const Lane& lane, bool need_planner, double now) const {
  // The simulator (telemetry_rate_hz), the controller (5 Hz idle, 20 Hz busy) and the planner
  // (5 Hz) report often: silence for half the timeout is several periods, and keeps the
  // detection within dispatcher.component_timeout_s.
  const double timeout = config_.dispatcher.component_timeout_s * 0.5;
  if (!lane.latest || lane.simulator_lost || now - lane.latest_s > timeout) return "simulator";
  if (!lane.controller_seen || lane.controller_lost || now - lane.controller_s > timeout ||
      lane.controller.state == ControllerState::kFault) {
    return "controller";
  }
  if (need_planner) {
    bool planner = false;
    for (const auto& [id, beat_s] : planner_beats_) planner = planner || now - beat_s <= timeout;
    if (!planner) return "planner";
  }
  return "";
}

void DispatcherCore::pump(Lane& lane, Now now, Effects& out) {
  // A loop, not recursion: a job that ends at once (its task no longer valid) lets the next start.
  while (lane.active.empty() && !lane.queue.empty()) {
    // Queued jobs wait (they do not fail) until the latch is released, every component of the
    // crane is up and the controller is free.
    std::string waiting = lane.latch ? "emergency-stop reset" : missing_component(lane, true, now.mono_s);
    if (waiting.empty() && lane.controller.state == ControllerState::kEmergencyStop) {
      waiting = "controller to leave its emergency stop";
    } else if (waiting.empty() && !controller_free(lane.controller.state)) {
      waiting = "controller to be idle";
    }
    if (waiting != lane.waiting_for) {
      log(lane.crane.id,
          waiting.empty() ? "crane '" + lane.crane.id + "': components up"
                          : "crane '" + lane.crane.id + "': " + std::to_string(lane.queue.size()) +
                                " queued job(s) wait for the " + waiting,
          out);
      lane.waiting_for = waiting;
    }
    if (!waiting.empty()) return;
    lane.active = lane.queue.front();
    lane.queue.erase(lane.queue.begin());
    Job& job = jobs_.at(lane.active);
    set_phase(job, Phase::kAwaitingRest, now.mono_s);
    job.status.state = JobState::kPlanning;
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
      set_phase(job, Phase::kAwaitingRest, now.mono_s);  // ask again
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
    default:
      break;
  }
}

void DispatcherCore::advance_awaiting_rest(Lane& lane, Job& job, Now now, Effects& out) {
  const double waited = now.mono_s - job.phase_start_s;
  const TelemetrySummary& t = *lane.latest;  // check_components(): there is fresh telemetry
  // Both must say so: the telemetry (speed and swing below the rest bounds) and the controller,
  // whose idle hold may still be damping a swing and bringing the trolley back. A plan made while
  // the hold still moves the trolley would start where the trolley no longer is.
  const bool controller_at_rest = lane.controller.trolley_at_rest;
  if (!at_rest(t, config_.simulator.crane.gravity_mps2, config_.dispatcher) || !controller_at_rest) {
    if (waited > kRestWaitS) {
      finish(&lane, job, Phase::kRejected, "crane_not_at_rest",
             "crane not at rest within " + num(kRestWaitS) + " s (speed " + num(t.trolley_speed_mps) +
                 " m/s, swing " + num(t.swing_rad) + " rad, swing rate " + num(t.swing_rate_radps) + " rad/s" +
                 (controller_at_rest ? ")" : "; its controller's hold still moves the trolley)"),
             now, out);
    }
    return;
  }
  // A planner that is alive (heartbeat) gets the request once its own reader is matched: a
  // killed planner's reader stays matched until its participant lease ends, and a volatile
  // request written to it alone is lost.
  const double timeout = config_.dispatcher.component_timeout_s * 0.5;
  bool reachable = false;
  for (const auto& [id, beat_s] : planner_beats_) {
    auto matched = links_.planner_reader_matched.find(id);
    reachable = reachable || (now.mono_s - beat_s <= timeout && matched != links_.planner_reader_matched.end() &&
                              matched->second);
  }
  if (!reachable) {
    if (waited > kLinkWaitS) {
      finish(&lane, job, Phase::kFailed, "planner_unreachable",
             "a planner is alive but its plan-request reader did not match within " + num(kLinkWaitS) + " s", now,
             out);
    }
    return;
  }
  const plan::CraneLimits& crane = lane.crane.limits;
  const double slack = config_.dispatcher.limit_slack_m;
  PlanRequest request;
  request.job_id = job.request.job_id;
  request.crane_id = lane.crane.id;
  request.start_position_m = onto_range(t.trolley_position_m, crane.rail_min_m, crane.rail_max_m, slack);
  request.target_position_m = job.request.target_position_m;
  request.cable_start_m = onto_range(t.cable_length_m, crane.cable_min_m, crane.cable_max_m, slack);
  request.cable_travel_m = job.request.cable_travel_m;
  request.cable_end_m = job.request.cable_drop_m;
  request.max_speed_mps = job.max_speed_mps;
  request.alpha_s_per_rad = job.alpha;
  request.attempt = ++job.plan_attempts;
  request.payload_mass_kg = job.request.payload_mass_kg > 0.0 ? job.request.payload_mass_kg : config_.model.payload_mass_kg;
  // The crane may have moved since the job was accepted: check the task as it is now.
  plan::Task task{request.start_position_m, request.target_position_m, request.cable_start_m, request.cable_travel_m,
                  request.cable_end_m};
  plan::CraneLimits limits = crane;
  limits.trolley_speed_max_mps = job.max_speed_mps;
  if (auto error = plan::validate_task(task, limits)) {
    finish(&lane, job, Phase::kRejected, error->code, error->message, now, out);
    return;
  }
  job.status.start_position_m = request.start_position_m;
  set_phase(job, Phase::kPlanning, now.mono_s);
  out.push_back({lane.crane.id, SendPlanRequest{std::move(request)}});
}

Effects DispatcherCore::on_plan(const Plan& plan, Now now) {
  Effects out;
  Lane* lane = lane_of(plan.crane_id);
  if (lane == nullptr || lane->active.empty() || lane->active != plan.job_id) return out;
  Job& job = jobs_.at(plan.job_id);
  if (job.phase != Phase::kPlanning) return out;
  if (!plan.feasible) {
    const std::string code = text::is_clean_text(plan.reason_code, kIdBytes, false) ? plan.reason_code : "infeasible";
    finish(lane, job, Phase::kRejected, code, safe(plan.reason_text), now, out);
    pump(*lane, now, out);
    return out;
  }
  if (!finite(plan.summary)) {
    log(lane->crane.id, "job '" + job.request.job_id + "': plan with a non-finite figure ignored", out);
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
  set_phase(job, Phase::kHandingOver, now.mono_s);
  advance_handing_over(*lane, job, now, out);
  pump(*lane, now, out);
  return out;
}

void DispatcherCore::advance_handing_over(Lane& lane, Job& job, Now now, Effects& out) {
  // The plan goes to this crane's controller once the reader of the process that reports its
  // status is matched (a killed controller's reader stays matched until its participant lease
  // ends, and the plan, volatile, would reach only the dead process) and the controller hears
  // the dispatcher's heartbeat (it executes plans only from its live supervisor).
  const bool matched = links_.controller_reader_matched.count(lane.crane.id) > 0;
  const ControllerReport& c = lane.controller;
  if (!matched || !controller_free(c.state) || !c.supervised) {
    if (now.mono_s - job.phase_start_s > kLinkWaitS) {
      const std::string which = "the controller of crane '" + lane.crane.id + "'";
      finish(&lane, job, Phase::kFailed, "controller_unreachable",
             !matched           ? "the execute reader of " + which + " did not match within " + num(kLinkWaitS) + " s"
             : !c.supervised    ? which + " did not hear the dispatcher's heartbeat within " + num(kLinkWaitS) + " s"
                                : which + " stayed " + to_string(c.state) + " for " + num(kLinkWaitS) + " s",
             now, out);
    }
    return;
  }
  lane.metrics = Metrics{};
  set_phase(job, Phase::kExecuting, now.mono_s);
  job.refusals_at_handover = lane.controller.refusals;
  job.status.state = JobState::kExecuting;
  job.status.started_ns = now.wall_ns;
  job.status.progress = 0.0;
  job.last_progress_s = now.mono_s;
  if (store_) record(lane.crane.id, encode_start(job.request.job_id, job.status.started_ns), out);
  out.push_back({lane.crane.id, HandOverPlan{job.request.job_id, lane.crane.id, job.plan->payload}});
  log(lane.crane.id,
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

// ------------------------------------------------------------------------------ execution

Effects DispatcherCore::on_controller_report(const ControllerReport& report, Now now) {
  Effects out;
  Lane* lane = lane_of(report.crane_id);
  if (lane == nullptr) return out;
  if (!finite(report)) {
    if (lane->non_finite_samples++ % 1000 == 0) {
      log(lane->crane.id, "crane '" + lane->crane.id + "': controller report with a non-finite figure ignored", out);
    }
    return out;
  }
  if (!lane->controller_seen || lane->controller_lost) {
    log(lane->crane.id, "crane '" + lane->crane.id + "': controller up", out);
  }
  lane->controller_seen = true;
  lane->controller_lost = false;
  lane->controller_s = std::max(lane->controller_s, now.mono_s);
  lane->controller = report;
  if (report.state == ControllerState::kEmergencyStop && lane->latch) lane->latch->controller_latched = true;
  if (report.state == ControllerState::kEmergencyStop && !lane->latch &&
      now.mono_s - lane->reset_s > kResetGraceS) {
    latch(*lane, "the controller of crane '" + lane->crane.id + "' reports its emergency stop", now, out);
  }
  if (!lane->active.empty()) follow_report(*lane, jobs_.at(lane->active), now, out);
  pump(*lane, now, out);
  return out;
}

void DispatcherCore::follow_report(Lane& lane, Job& job, Now now, Effects& out) {
  const ControllerReport& r = lane.controller;
  const std::string& id = job.request.job_id;
  if (job.phase == Phase::kOutOfContact) {
    job.last_controller_s = now.mono_s;  // reconcile_contact() reads the newest report
    return;
  }
  if (job.phase != Phase::kExecuting && job.phase != Phase::kStopping) return;
  if (r.refusals != job.refusals_at_handover && r.refused_job_id == id) {
    fill_outcome(lane, job);
    finish(&lane, job, Phase::kFailed, "plan_rejected_by_controller",
           "the controller of crane '" + lane.crane.id + "' refused the plan" +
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
    stop.crane_id = lane.crane.id;
    stop.kind = job.stop->kind == StopKind::kEmergency ? StopKind::kEmergency : StopKind::kCancelJob;
    stop.job_id = id;
    stop.submitter = "crane-dispatcher";
    stop.issued_ns = now.wall_ns;
    out.push_back({lane.crane.id, SendStop{std::move(stop)}});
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
                 "emergency stop (the controller of crane '" + lane.crane.id + "' reports it)", now, out);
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
      } else if (!lost_for && o.telemetry_samples == 0 && (!lane.latest || now.mono_s - lane.latest_s > 0.1)) {
        // (A move over within one telemetry period has no sample of its own: the newest one,
        // fresh, measures it.)
        finish(&lane, job, Phase::kFailed, "no_telemetry", "no telemetry received during the move", now, out);
      } else if (!o.valid || o.final_position_error_m > tolerance) {
        finish(&lane, job, Phase::kFailed, "tolerance",
               prefix + "final position error " + num(o.final_position_error_m) + " m exceeds " + num(tolerance) +
                   " m",
               now, out);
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
                   num(lane.controller.last_job_end_position_m) + " m (policy 'stop'); the crane is at " +
                   num(o.final_position_m) + " m",
               now, out);
      } else {
        finish(&lane, job, Phase::kCancelled, "stopped", "the controller stopped the move", now, out);
      }
      break;
    default:
      finish(&lane, job, Phase::kFailed, "simulator_lost",
             prefix + "the controller lost the crane's telemetry and abandoned the move at " +
                 num(lane.controller.last_job_end_position_m) + " m",
             now, out);
      break;
  }
}

Effects DispatcherCore::on_telemetry(const TelemetrySummary& t, Now now) {
  Effects out;
  Lane* lane = lane_of(t.crane_id);
  if (lane == nullptr) return out;
  if (!finite(t)) {  // never taken as the crane's state
    if (lane->non_finite_samples++ % 1000 == 0) {
      log(lane->crane.id, "crane '" + lane->crane.id + "': telemetry with a non-finite value ignored", out);
    }
    return out;
  }
  if (!lane->latest || lane->simulator_lost ||
      now.mono_s - lane->latest_s > config_.dispatcher.component_timeout_s) {
    log(lane->crane.id, "crane '" + lane->crane.id + "': telemetry up", out);
  }
  lane->simulator_lost = false;
  lane->latest = t;
  lane->latest_s = std::max(lane->latest_s, now.mono_s);
  if (lane->pending_reset && lane->latest_s >= lane->pending_reset->second) {
    const StopCommand reset = lane->pending_reset->first;
    judge_reset(*lane, reset, now, out);
    pump(*lane, now, out);
  }
  if (lane->active.empty()) return out;
  const Job& job = jobs_.at(lane->active);
  if (!moving_phase(job.phase)) return out;
  Metrics& m = lane->metrics;
  if (m.samples > 0) m.max_gap_s = std::max(m.max_gap_s, now.mono_s - m.last_sample_s);
  m.last_sample_s = now.mono_s;
  ++m.samples;
  m.max_swing = std::max(m.max_swing, std::abs(t.swing_rad));
  m.max_speed = std::max(m.max_speed, std::abs(t.trolley_speed_mps));
  if (m.settling) m.residual_swing = std::max(m.residual_swing, std::abs(t.swing_rad));
  return out;
}

void DispatcherCore::fill_outcome(const Lane& lane, Job& job) const {
  MoveOutcome& o = job.status.outcome;
  const Metrics& m = lane.metrics;
  o.valid = lane.latest.has_value();  // the measured position, or no outcome
  const double x = lane.latest ? lane.latest->trolley_position_m : 0.0;
  o.final_position_m = x;
  o.final_position_error_m = lane.latest ? std::abs(x - job.request.target_position_m) : 0.0;
  // The controller saw every sample the crane sent it (also while the dispatcher was out of
  // contact): its figures for this move count too.
  double max_swing = m.max_swing, residual_swing = m.residual_swing;
  const ControllerReport& c = lane.controller;
  if (c.job_id == job.request.job_id || c.last_job_id == job.request.job_id) {
    max_swing = std::max(max_swing, c.max_swing_rad);
    residual_swing = std::max(residual_swing, c.residual_swing_rad);
  }
  o.max_swing_rad = max_swing;
  o.residual_swing_rad = residual_swing;
  o.max_speed_mps = m.max_speed;
  o.telemetry_samples = m.samples;
  o.telemetry_gap_max_s = m.max_gap_s;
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
    const ControllerReport& r = lane.controller;
    if (emergency_unconfirmed(lane, job) && t - job.stop->at_s > kEstopConfirmS && !controller_busy(r.state) &&
        r.trolley_at_rest && (r.last_job_id == job.request.job_id || !job.controller_seen)) {
      // The move ended (its own stop ramp, or it never started), but the controller never
      // confirmed the emergency stop: the status says so, and the crane stays latched here.
      fill_outcome(lane, job);
      finish(&lane, job, Phase::kCancelled, "emergency_stop_unconfirmed",
             job.stop->text + ": the controller of crane '" + lane.crane.id +
                 "' did not confirm the emergency stop within " + num(kEstopConfirmS) + " s (it reports " +
                 to_string(r.state) + "); the move ended without it at " + num(job.status.outcome.final_position_m) +
                 " m; the crane stays latched at the dispatcher",
             now, out);
      return;
    }
    if (t - job.stop->at_s > kStopConfirmS) {
      fill_outcome(lane, job);
      const double speed = lane.latest ? lane.latest->trolley_speed_mps : 0.0;
      finish(&lane, job, Phase::kFailed, "stop_not_confirmed",
             "the controller of crane '" + lane.crane.id + "' did not confirm the stop (" + job.stop->text +
                 ") within " + num(kStopConfirmS) + " s; measured trolley speed " + num(speed) + " m/s",
             now, out);
      return;
    }
    if (!job.controller_seen && !emergency_unconfirmed(lane, job) && t - job.stop->at_s > kNeverStartedS &&
        r.job_id != job.request.job_id &&
        r.last_job_id != job.request.job_id && r.trolley_at_rest && controller_free(r.state)) {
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

// ------------------------------------------------------------------------------ components

Effects DispatcherCore::on_planner_heartbeat(const std::string& planner_id, Now now) {
  Effects out;
  auto [it, fresh] = planner_beats_.try_emplace(planner_id, now.mono_s);
  if (fresh || now.mono_s - it->second > config_.dispatcher.component_timeout_s) {
    log("", "planner '" + safe(planner_id, kIdBytes) + "' up", out);
  }
  it->second = std::max(it->second, now.mono_s);
  return out;
}

Effects DispatcherCore::on_component_lost(const std::string& crane_id, Component component, Now now) {
  Effects out;
  Lane* lane = lane_of(crane_id);
  if (lane == nullptr) return out;
  if (component == Component::kSimulator && !lane->simulator_lost) {
    log(lane->crane.id, "crane '" + crane_id + "': simulator lost (liveliness)", out);
    lane->simulator_lost = true;
  }
  if (component == Component::kController && lane->controller_seen && !lane->controller_lost) {
    log(lane->crane.id, "crane '" + crane_id + "': controller lost (liveliness)", out);
    lane->controller_lost = true;
  }
  if (!lane->active.empty()) check_components(*lane, jobs_.at(lane->active), now, out);
  pump(*lane, now, out);
  return out;
}

bool DispatcherCore::crane_unreachable(const Lane& lane, double now) const {
  // A dead simulator leaves the controller reporting (it faults), a dead controller leaves the
  // telemetry flowing: only a lost host or link silences both at once.
  constexpr double kQuietS = 0.15;
  const bool telemetry_quiet = !lane.latest || lane.simulator_lost || now - lane.latest_s > kQuietS;
  const bool controller_quiet = lane.controller_lost || now - lane.controller_s > kQuietS;
  return telemetry_quiet && controller_quiet;
}

bool DispatcherCore::check_components(Lane& lane, Job& job, Now now, Effects& out) {
  const bool planning = job.phase == Phase::kAwaitingRest || job.phase == Phase::kPlanning;
  const std::string lost = missing_component(lane, planning, now.mono_s);
  if (lost.empty()) return true;
  const double t = now.mono_s;
  const bool moving = moving_phase(job.phase);
  const bool fault = lost == "controller" && lane.controller.state == ControllerState::kFault;
  if (moving && lost != "planner" && !fault && (job.phase == Phase::kOutOfContact || crane_unreachable(lane, t))) {
    // The crane may still be moving (the controller's loss-of-supervision policy decides):
    // the job's end is what the controller reports once contact is back.
    job.contact_back_s = 0.0;
    if (job.phase == Phase::kOutOfContact) return false;
    job.out_of_contact_s = t;
    set_phase(job, Phase::kOutOfContact, t);
    const std::string policy =
        config_.controller.on_supervision_loss == config::SupervisionLossPolicy::kFinishMove ? "finish" : "stop";
    job.status.reason_code = "link_lost";
    job.status.reason_text = text::fit("no contact with crane '" + lane.crane.id +
                                           "' (controller and telemetry silent for " +
                                           num(t - std::min(lane.latest_s, lane.controller_s)) +
                                           " s); its controller's policy on loss of supervision is '" + policy +
                                           "'; the job's final state follows when contact is back",
                                       kTextBytes);
    log(lane.crane.id, "job '" + job.request.job_id + "': link_lost: " + job.status.reason_text, out);
    publish(job, out);
    return false;
  }
  if (fault) {
    // The controller stopped driving because the crane's telemetry went stale: the simulator
    // (the crane) is what is lost, whether or not the dispatcher has noticed yet.
    fill_outcome(lane, job);
    finish(&lane, job, Phase::kFailed, "simulator_lost",
           "the controller of crane '" + lane.crane.id + "' lost the crane's telemetry (fault)", now, out);
    return false;
  }
  std::string text;
  if (lost == "planner") {
    text = "the planner was lost (no heartbeat for " + num(config_.dispatcher.component_timeout_s / 2) +
           " s) while planning the job";
  } else {
    const bool by_liveliness = lost == "simulator" ? lane.simulator_lost : lane.controller_lost;
    text = "the " + lost + " of crane '" + lane.crane.id + "' was lost (" +
           (by_liveliness ? std::string("liveliness lost")
                          : "silent for " + num(config_.dispatcher.component_timeout_s / 2) + " s") +
           ")";
  }
  if (moving) fill_outcome(lane, job);
  finish(&lane, job, Phase::kFailed, lost + "_lost", text, now, out);
  return false;
}

void DispatcherCore::reconcile_contact(Lane& lane, Job& job, Now now, Effects& out) {
  const double t = now.mono_s;
  const std::string& id = job.request.job_id;
  if (job.contact_back_s == 0.0) {
    job.contact_back_s = t;
    log(lane.crane.id, "crane '" + lane.crane.id + "': contact back after " + num(t - job.out_of_contact_s) + " s",
        out);
  }
  if (t - job.contact_back_s < kBacklogS || !lane.latest || t - lane.latest_s > 0.1) return;
  const ControllerReport& r = lane.controller;
  const std::string lost_for =
      "contact with crane '" + lane.crane.id + "' was lost for " + num(t - job.out_of_contact_s) + " s";
  job.last_controller_s = t;
  if (r.job_id == id && controller_busy(r.state)) {
    log(lane.crane.id, "job '" + id + "': " + lost_for + "; the move goes on", out);
    set_phase(job, job.stop ? Phase::kStopping : Phase::kExecuting, t);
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

// ------------------------------------------------------------------------------ stopping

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
      if (lane == nullptr || is_final(job.status.state)) {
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
      if (!any) log("", "emergency stop for unknown crane '" + safe(s.crane_id, kIdBytes) + "' ignored", out);
      break;
    }
    case StopKind::kReset: {
      Lane* lane = lane_of(s.crane_id);
      log(lane ? lane->crane.id : "", "safety: reset of crane '" + safe(s.crane_id, kIdBytes) + "' asked by " +
                                          (s.submitter.empty() ? std::string("nobody named") : safe(s.submitter, 160)),
          out);
      if (lane == nullptr) {
        log("", "reset for unknown crane '" + safe(s.crane_id, kIdBytes) + "' ignored (a reset names one crane)", out);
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
  return job.stop && job.stop->kind == StopKind::kEmergency && lane.controller.state != ControllerState::kEmergencyStop;
}

void DispatcherCore::stop_job(Lane& lane, Job& job, StopKind kind, const std::string& code, const std::string& text,
                              Now now, Effects& out) {
  switch (job.phase) {
    case Phase::kQueued:
      lane.queue.erase(std::remove(lane.queue.begin(), lane.queue.end(), job.request.job_id), lane.queue.end());
      finish(&lane, job, Phase::kCancelled, code, text, now, out);
      return;
    case Phase::kAwaitingRest:
    case Phase::kPlanning:
    case Phase::kHandingOver:
      // Nothing was handed over: the crane never moved for this job.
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
      if (job.phase == Phase::kExecuting) set_phase(job, Phase::kStopping, now.mono_s);
      if (job.phase == Phase::kStopping) {
        job.status.reason_code = "stopping";
        job.status.reason_text = text::fit("stopping: " + text + "; the job ends once the trolley is at rest", kTextBytes);
        log(lane.crane.id, "job '" + job.request.job_id + "': stopping (" + text + ")", out);
        publish(job, out);
      }
      return;
    }
    default:
      publish(job, out);  // final: its status again
      return;
  }
}

void DispatcherCore::latch(Lane& lane, const std::string& by, Now now, Effects& out) {
  lane.pending_reset.reset();  // a reset sent before this stop never releases it
  if (!lane.latch) {
    lane.latch = Latch{now.wall_ns, by, now.mono_s};
    if (store_) record(lane.crane.id, encode_emergency_stop(lane.crane.id, now.wall_ns, by), out);
    log(lane.crane.id, "crane '" + lane.crane.id + "': emergency stop latched (" + by + ")", out);
  }
  const std::vector<std::string> queued = lane.queue;
  for (const auto& id : queued) stop_job(lane, jobs_.at(id), StopKind::kEmergency, "emergency_stop", by, now, out);
  if (!lane.active.empty()) {
    stop_job(lane, jobs_.at(lane.active), StopKind::kEmergency, "emergency_stop", by, now, out);
  }
}

void DispatcherCore::reset(Lane& lane, const StopCommand& s, Now now, Effects& out) {
  const std::string& id = lane.crane.id;
  if (!lane.latch) {
    log(id, "reset of crane '" + id + "': not emergency-stopped at the dispatcher", out);
    return;
  }
  // The newest sample can be a monitor period older than the reset: when it still shows the
  // trolley moving (the end of a braking), the first sample after the reset decides (on_telemetry;
  // at most kResetWaitS later, then the newest, in tick). Not always the first one after: once
  // the controller has released, its idle hold may already move the trolley to damp the swing.
  const bool at_rest_before = lane.latest && std::abs(lane.latest->trolley_speed_mps) < config_.dispatcher.rest_speed_mps;
  if (lane.latest && !at_rest_before && lane.latest_s < now.mono_s) {
    lane.pending_reset = std::make_pair(s, now.mono_s);
    return;
  }
  judge_reset(lane, s, now, out);
}

void DispatcherCore::judge_reset(Lane& lane, const StopCommand& s, Now now, Effects& out) {
  const std::string& id = lane.crane.id;
  lane.pending_reset.reset();
  if (!lane.latch) return;
  const bool fresh = lane.latest && !lane.simulator_lost &&
                     now.mono_s - lane.latest_s <= config_.dispatcher.component_timeout_s * 0.5;
  if (!fresh) {
    log(id, "reset of crane '" + id + "' refused: no fresh telemetry says the trolley is at rest; latch kept", out);
    return;
  }
  // The controller released its own latch (at rest, on its full-rate telemetry) before this reset
  // reached the dispatcher: the trolley now moves under its idle hold, damping the swing.
  const bool released_by_controller = lane.latch->controller_latched && lane.controller_seen &&
                                      !lane.controller_lost &&
                                      lane.controller.state != ControllerState::kEmergencyStop &&
                                      now.mono_s - lane.controller_s <= config_.dispatcher.component_timeout_s * 0.5;
  const bool moving = std::abs(lane.latest->trolley_speed_mps) >= config_.dispatcher.rest_speed_mps;
  if (moving && !released_by_controller) {
    log(id,
        "reset of crane '" + id + "' refused: the trolley moves at " + num(lane.latest->trolley_speed_mps) +
            " m/s; latch kept",
        out);
    return;
  }
  if (moving) {
    log(id, "reset of crane '" + id + "': its controller released its emergency stop at rest; the trolley now moves at " +
                num(lane.latest->trolley_speed_mps) + " m/s under the controller's idle hold",
        out);
  }
  lane.latch.reset();
  lane.reset_s = now.mono_s;
  if (store_) record(id, encode_reset(id, now.wall_ns), out);
  log(id, "crane '" + id + "': emergency stop released" + (s.submitter.empty() ? "" : " by " + safe(s.submitter, kIdBytes)),
      out);
}

// ------------------------------------------------------------------------------ endings

void DispatcherCore::finish(Lane* lane, Job& job, Phase phase, const std::string& code, const std::string& text,
                            Now now, Effects& out) {
  const std::string key = lane ? lane->crane.id : lane_key(job.request.crane_id);
  job.phase = phase;
  JobStatus& st = job.status;
  st.state = public_state(phase);
  st.reason_code = text::fit(code, kIdBytes);
  st.reason_text = text::fit(text, kTextBytes);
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
  log(key, line, out);
  if (lane && lane->active == job.request.job_id) lane->active.clear();  // the caller pumps
  remember_final(job.request.job_id, out);  // last: may forget an older job (never `job`)
}

void DispatcherCore::set_phase(Job& job, Phase phase, double now) {
  job.phase = phase;
  job.phase_start_s = now;
}

void DispatcherCore::publish(const Job& job, Effects& out) const {
  out.push_back({lane_key(job.request.crane_id), PublishStatus{job.status}});
}

void DispatcherCore::log(const std::string& lane, const std::string& line, Effects& out) const {
  out.push_back({lane, Log{line}});
}

// ------------------------------------------------------------------------------ ticks

Effects DispatcherCore::tick(Now now, const Links& links) {
  Effects out;
  links_ = links;
  for (auto it = planner_beats_.begin(); it != planner_beats_.end();) {
    it = now.mono_s - it->second > kForgetPlannerS ? planner_beats_.erase(it) : std::next(it);
  }
  for (auto& [id, lane] : lanes_) {
    if (lane.pending_reset && now.mono_s - lane.pending_reset->second >= kResetWaitS) {
      const StopCommand reset = lane.pending_reset->first;
      judge_reset(lane, reset, now, out);
    }
    if (lane.latch && !lane.latch->disagreement_logged && lane.controller_seen && !lane.controller_lost &&
        lane.controller.state != ControllerState::kEmergencyStop && now.mono_s - lane.latch->at_s > kEstopConfirmS) {
      lane.latch->disagreement_logged = true;
      log(id, "crane '" + id + "': latched at the dispatcher (" + lane.latch->by + "), but its controller has not "
              "confirmed the emergency stop for " + num(now.mono_s - lane.latch->at_s) + " s (it reports " +
              to_string(lane.controller.state) + "); no job runs on the crane",
          out);
    }
    if (!lane.active.empty()) advance(lane, jobs_.at(lane.active), now, out);
    pump(lane, now, out);
  }
  return out;
}

// ------------------------------------------------------------------------------ store

void DispatcherCore::record(const std::string& lane, Expected<std::string> record, Effects& out) {
  if (!store_) return;
  if (record) {
    out.push_back({lane, StoreAppend{std::move(record).value()}});
  } else {
    log(lane, "job store: " + record.error().message, out);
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
    if (is_final(it->second.status.state)) jobs_.erase(it);  // the store remembers it
  }
}

Effects DispatcherCore::restore(const std::vector<std::string>& records, Now now) {
  Effects out;
  std::vector<std::string> order;
  std::set<std::string> started;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    auto decoded = decode_record(records[i]);
    if (!decoded) {
      ++bad;
      log("", "job store: warning: record " + std::to_string(i) + " unreadable, skipped (" + decoded.error().message + ")",
          out);
      continue;
    }
    const JournalRecord& rec = decoded.value();
    switch (rec.kind) {
      case JournalRecord::Kind::kStart: {
        auto it = jobs_.find(rec.job_id);
        if (it == jobs_.end() || is_final(it->second.status.state)) break;
        started.insert(rec.job_id);
        it->second.status.started_ns = rec.ns;
        break;
      }
      case JournalRecord::Kind::kEmergencyStop:
        if (Lane* lane = lane_of(rec.crane_id)) lane->latch = Latch{rec.ns, rec.by, now.mono_s};
        break;
      case JournalRecord::Kind::kReset:
        if (Lane* lane = lane_of(rec.crane_id)) lane->latch.reset();
        break;
      case JournalRecord::Kind::kAccept:
      case JournalRecord::Kind::kFinal: {
        auto [it, fresh] = jobs_.try_emplace(rec.request.job_id);
        Job& job = it->second;
        if (fresh) {
          job.request = rec.request;
          job.order = next_order_++;
          job.status.job_id = rec.request.job_id;
          job.status.crane_id = rec.request.crane_id;
          job.status.target_position_m = echo(rec.request.target_position_m);
          order.push_back(rec.request.job_id);
        }
        if (is_final(job.status.state)) break;  // a final job stays final, whatever follows
        job.status.submitted_ns = rec.ns;
        if (rec.kind == JournalRecord::Kind::kAccept) {
          job.status.state = JobState::kQueued;
          job.phase = Phase::kQueued;
        } else {
          JobStatus st = rec.status;
          st.job_id = job.status.job_id;
          st.crane_id = job.status.crane_id;
          st.target_position_m = job.status.target_position_m;
          job.status = st;
          job.phase = phase_of(st.state);
        }
        break;
      }
    }
  }

  std::size_t finals = 0, requeued = 0, aborted = 0, cancelled = 0;
  for (const auto& id : order) {
    Job& job = jobs_.at(id);
    Lane* lane = lane_of(job.request.crane_id);
    if (is_final(job.status.state)) {
      ++finals;
      publish(job, out);
      remember_final(id, out);
    } else if (started.count(id) || lane == nullptr) {
      // Its move may have run (all or part): never run it again.
      ++aborted;
      finish(lane, job, Phase::kFailed, "dispatcher_restarted",
             lane == nullptr ? "crane '" + job.request.crane_id + "' is no longer in the plant"
                             : "the dispatcher restarted while the job was executing; it is not run again",
             now, out);
    } else if (lane->latch) {
      ++cancelled;
      finish(lane, job, Phase::kCancelled, "emergency_stop",
             "crane '" + lane->crane.id + "' was emergency-stopped when the dispatcher restarted", now, out);
    } else {
      ++requeued;
      const plan::CraneLimits& limits = lane->crane.limits;
      job.max_speed_mps = job.request.max_speed_mps > 0.0 ? job.request.max_speed_mps : limits.trolley_speed_max_mps;
      job.alpha = job.request.alpha_s_per_rad > 0.0 ? job.request.alpha_s_per_rad : config_.planner.alpha;
      job.phase = Phase::kQueued;
      lane->queue.push_back(id);
    }
  }
  std::string latched;
  for (auto& [id, lane] : lanes_) {
    sort_queue(lane);
    publish_queue_positions(lane, out);
    if (lane.latch) latched += (latched.empty() ? "" : ", ") + id;
  }
  log("", "job store: " + std::to_string(records.size()) + " records, " + std::to_string(order.size()) + " jobs (" +
              std::to_string(finals) + " final, " + std::to_string(requeued) + " queued again, " +
              std::to_string(aborted) + " failed dispatcher_restarted" +
              (cancelled ? ", " + std::to_string(cancelled) + " cancelled emergency_stop" : "") + ")" +
              (bad ? ", " + std::to_string(bad) + " unreadable" : "") +
              (latched.empty() ? "" : "; emergency-stopped: " + latched),
      out);
  return out;
}

}  // namespace crane::dispatch
