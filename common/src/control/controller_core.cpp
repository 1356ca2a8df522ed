#include "crane/control/controller_core.h"

#include "crane/util/text.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "crane/plan/constraints.h"

namespace crane::control {
namespace {

/// Idle hold: damping ratio of the swing damping, return rate to the hold point [rad/s], and the
/// largest reference acceleration [m/s²] (see the header).
constexpr double kHoldDampingRatio = 0.5;
constexpr double kHoldReturnRadps = 0.7;
constexpr double kHoldAccelMaxMps2 = 0.5;
/// Swing feedback while settling: the move is complete once the correction is back within
/// kSwingReturnedM [m] of the target (and its speed within that per second), or at the latest
/// kSwingReturnPeriods / swing_return_radps after the settle window (from 25 mm that is 1 mm).
constexpr double kSwingReturnedM = 0.001;
constexpr double kSwingReturnPeriods = 6.0;

std::string num(double v) { return text::number(v); }

/// The model's pendulum length at this cable (never below 5 cm, where the formulas would blow up).
double pendulum_length_m(const sim::CraneParams& model, double cable_m) {
  return std::max(sim::pendulum(model, {cable_m, 0.0, 0.0}).length_m, 0.05);
}

bool finite(const Measurement& m) {
  return std::isfinite(m.crane_time_s) && std::isfinite(m.x_m) && std::isfinite(m.xd_mps) &&
         std::isfinite(m.cable_m) && m.cable_m > 0.0 && std::isfinite(m.cabled_mps) && std::isfinite(m.theta_rad) &&
         std::isfinite(m.thetad_radps) && std::isfinite(m.received_s);
}

Reported reported(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return Reported::kIdle;
    case Mode::kTracking:
      return Reported::kTracking;
    case Mode::kSettling:
      return Reported::kSettling;
    case Mode::kStopping:
      return Reported::kStopping;
    case Mode::kEmergencyStop:
      return Reported::kEmergencyStop;
    case Mode::kFault:
      return Reported::kFault;
  }
  return Reported::kIdle;
}

}  // namespace

ControllerCore::ControllerCore(const ControllerCoreSettings& settings) : settings_(settings), pd_(settings.pd) {}

// ------------------------------------------------------------------------------ commands in

void ControllerCore::execute(MoveOrder order) { pending_order_ = std::move(order); pending_order_since_s_ = -1.0; }
void ControllerCore::cancel(const std::string& job_id) { pending_cancel_ = job_id; }
void ControllerCore::emergency_stop() {
  pending_estop_ = true;
  pending_estop_why_ = "emergency stop";
}
void ControllerCore::reset() { pending_reset_ = true; }

void ControllerCore::supervisor_lists(bool listed, double heard_s) {
  if (heard_s <= listing_heard_s_) return;  // this heartbeat was judged already
  listing_heard_s_ = heard_s;
  if (!listed) {
    if (heard_s > released_s_) unlisted_since_release_ = true;
    return;
  }
  if (mode_ == Mode::kEmergencyStop || pending_estop_) return;
  // The dispatcher may not have read the reset yet: its listing is older than the release until
  // it has once not listed the crane, or kResetGraceS has passed (then it refused the reset, and
  // the two latches agree again by latching here).
  const bool may_predate_release =
      released_s_ >= 0.0 && !unlisted_since_release_ && heard_s - released_s_ <= kResetGraceS;
  if (may_predate_release) return;
  pending_estop_ = true;
  pending_estop_why_ = released_s_ >= 0.0 && !unlisted_since_release_
                           ? "emergency stop (the supervising dispatcher still lists the crane as emergency-stopped " +
                                 num(heard_s - released_s_) + " s after this controller's reset: latched again)"
                           : "emergency stop (the supervising dispatcher lists the crane as emergency-stopped; no stop "
                             "command was received)";
}
void ControllerCore::shutdown() { pending_shutdown_ = true; }
void ControllerCore::heard_supervisor(double now) { last_supervisor_s_ = std::max(last_supervisor_s_, now); }

bool ControllerCore::quiescent() const {
  return !busy() && !(mode_ == Mode::kEmergencyStop && brake_ && !brake_reached_rest_);
}

// ------------------------------------------------------------------------------------ step

StepOutput ControllerCore::step(double now, const std::optional<Measurement>& latest) {
  StepOutput out;
  const Measurement* m = fresh_measurement(now, latest);
  // A step far later than its period means this process was not scheduled: stale telemetry then
  // says nothing about the link, and the next on-time step decides.
  const bool on_time = last_step_s_ < 0.0 || now - last_step_s_ <= settings_.telemetry_timeout_s / 4.0;
  last_step_s_ = now;

  detect_fault(m, on_time, out);
  process_commands(m, out);
  supervise(now, on_time, out);
  check_soft_limits(m, out);
  const plan::TrajectorySample ref = reference(m, crane_now_s_, out);
  out.command = command(ref, m);
  return out;
}

const Measurement* ControllerCore::fresh_measurement(double now, const std::optional<Measurement>& latest) {
  if (!latest || !finite(*latest)) return nullptr;
  update_clock(now, *latest);
  last_x_m_ = latest->x_m;
  return now - latest->received_s <= settings_.telemetry_timeout_s ? &*latest : nullptr;
}

void ControllerCore::detect_fault(const Measurement* m, bool on_time, StepOutput& out) {
  if (m && !seen_crane_) {
    seen_crane_ = true;
    reset_hold(m->x_m, m->cable_m);
  }
  if (!m && seen_crane_ && on_time && mode_ != Mode::kFault && mode_ != Mode::kEmergencyStop) enter_fault(out);
  if (m && mode_ == Mode::kFault) {
    out.log.push_back({Severity::kInfo, "telemetry back, holding the trolley where it is"});
    reset_hold(m->x_m, m->cable_m);
    set_mode(Mode::kIdle, out);
  }
}

void ControllerCore::supervise(double now, bool on_time, StepOutput& out) {
  // The supervisor's heartbeat. A late step of ours decides nothing.
  const bool supervised = last_supervisor_s_ >= 0.0 && now - last_supervisor_s_ <= settings_.supervision_timeout_s;
  if (supervised == status_.supervised || !(supervised || on_time)) return;
  status_.supervised = supervised;
  if (supervised) {
    out.log.push_back({Severity::kInfo, "supervised (dispatcher alive)"});
  } else {
    const bool tracking = mode_ == Mode::kTracking || mode_ == Mode::kSettling;
    std::string line = "supervision lost (no dispatcher for " + num(settings_.supervision_timeout_s) + " s)";
    if (tracking) {
      line += ": job '" + status_.job_id + "': " +
              (settings_.finish_on_supervision_loss ? "finishing the move" : "swing-free stop");
    }
    out.log.push_back({Severity::kWarn, line});
    if (mode_ == Mode::kTracking && !settings_.finish_on_supervision_loss) {
      begin_stop("supervision lost", Severity::kWarn, out);
    }
  }
  report(status_.state, out);
}

double ControllerCore::soft_speed_mps() const {
  return settings_.limits.trolley_speed_max_mps * (1.0 + settings_.speed_margin);
}

bool ControllerCore::moving_under_plan() const {
  return mode_ == Mode::kTracking || mode_ == Mode::kSettling || (mode_ == Mode::kStopping && stop_);
}

void ControllerCore::check_soft_limits(const Measurement* m, StepOutput& out) {
  // A measured trolley beyond the rail or too fast during a move: a protective stop.
  if (!m || !moving_under_plan()) return;
  const plan::CraneLimits& limits = settings_.limits;
  const bool off_rail =
      m->x_m < limits.rail_min_m - settings_.rail_margin_m || m->x_m > limits.rail_max_m + settings_.rail_margin_m;
  if (!off_rail && std::abs(m->xd_mps) <= soft_speed_mps()) return;
  begin_brake(m, false,
              off_rail ? "soft limit: trolley at " + std::string(num(m->x_m)) + " m, beyond the rail"
                       : "soft limit: trolley at " + std::string(num(m->xd_mps)) + " m/s, above the speed limit",
              Severity::kInfo, out);
}

plan::TrajectorySample ControllerCore::reference(const Measurement* m, double clock, StepOutput& out) {
  plan::TrajectorySample ref;
  ref.x_m = hold_x_m_;
  ref.cable_m = hold_cable_m_;
  switch (mode_) {
    case Mode::kTracking:
    case Mode::kSettling:
      ref = move_reference(m, clock, out);
      break;
    case Mode::kStopping:
    case Mode::kEmergencyStop:
      stop_reference(ref, m, clock, out);
      break;
    case Mode::kIdle:
      if (m) ref = hold_reference(*m, clock);
      break;
    case Mode::kFault:
      break;
  }

  // Swing feedback on top of the reference of a move, its settling and its stop ramp.
  if (m && moving_under_plan()) {
    correct_for_swing(ref, *m, clock);
  } else {
    swing_ = {};
  }

  // Soft limits on the reference itself: on the rail, within the speed bound.
  const plan::CraneLimits& limits = settings_.limits;
  ref.x_m = std::clamp(ref.x_m, limits.rail_min_m, limits.rail_max_m);
  ref.xd_mps = std::clamp(ref.xd_mps, -soft_speed_mps(), soft_speed_mps());
  return ref;
}

plan::TrajectorySample ControllerCore::move_reference(const Measurement* m, double clock, StepOutput& out) {
  const plan::Trajectory& trajectory = move_->trajectory;
  status_.move_time_s = clock - move_->start_s;
  plan::TrajectorySample ref = trajectory.at(status_.move_time_s);
  if (mode_ == Mode::kSettling) {
    // After the planned end the reference is the target at rest, with the payload hanging
    // still: what a plan of another method (a trapezoid) has left swinging is not wanted.
    ref.xd_mps = ref.xdd_mps2 = 0.0;
    ref.theta_rad = ref.thetad_radps = ref.thetadd_radps2 = 0.0;
    ref.cabled_mps = ref.cabledd_mps2 = 0.0;
  }
  if (m) {
    status_.max_swing_rad = std::max(status_.max_swing_rad, std::abs(m->theta_rad));
    if (mode_ == Mode::kSettling) status_.residual_swing_rad = std::max(status_.residual_swing_rad, std::abs(m->theta_rad));
  }
  if (mode_ == Mode::kTracking && status_.move_time_s >= trajectory.duration_s()) {
    set_mode(Mode::kSettling, out);
  } else if (mode_ == Mode::kSettling && status_.move_time_s >= trajectory.duration_s() + settings_.settle_s &&
             (swing_returned() ||
              status_.move_time_s >= trajectory.duration_s() + settings_.settle_s + swing_return_bound_s())) {
    reset_hold(ref.x_m, ref.cable_m);
    // The idle hold takes over the swing correction where it stands (no jump in the reference).
    hold_ref_x_m_ += swing_.x_m;
    hold_ref_v_mps_ = swing_.v_mps;
    swing_ = {};
    remember(move_->job_id);
    end_move(MoveEnd::kCompleted, m ? m->x_m : ref.x_m, out);
    move_.reset();
    status_.trolley_at_rest = m && std::abs(m->xd_mps) < settings_.rest_speed_mps;
    report(Reported::kDone, out);
    set_mode(Mode::kIdle, out);
    ref.x_m = hold_x_m_;
  }
  return ref;
}

void ControllerCore::stop_reference(plan::TrajectorySample& ref, const Measurement* m, double clock, StepOutput& out) {
  if (mode_ == Mode::kEmergencyStop && !brake_ && m) {
    begin_brake(m, true, "emergency stop (telemetry back)", Severity::kWarn, out);
  }
  if (stop_) {
    ref = stop_->at(clock);
    status_.move_time_s = clock - stop_->start_s;
  } else if (brake_) {
    ref = brake_->at(clock);
    status_.move_time_s = clock - brake_->start_s;
  }
  if (m) status_.max_swing_rad = std::max(status_.max_swing_rad, std::abs(m->theta_rad));
  const double end_s = stop_ ? stop_->end_s + (shutting_down_ ? 0.0 : settings_.stop_hold_s)
                             : (brake_ ? brake_->end_s() : clock);
  const bool still = m && std::abs(m->xd_mps) < settings_.rest_speed_mps;
  if (!(clock >= end_s && still && (stop_ || brake_) && !(mode_ == Mode::kEmergencyStop && brake_reached_rest_))) {
    return;
  }
  if (!stopping_job_.empty()) end_move(MoveEnd::kStopped, m->x_m, out);
  stopping_job_.clear();
  if (mode_ == Mode::kEmergencyStop) {
    brake_reached_rest_ = true;
    brake_->x0_m = m->x_m;  // hold where it came to rest
    brake_->v0_mps = 0.0;
    out.log.push_back({Severity::kWarn, "emergency stop: trolley at rest at " + num(m->x_m) + " m; latched until reset"});
    status_.job_id.clear();
    status_.trolley_at_rest = true;
    report(Reported::kEmergencyStop, out);
  } else {
    reset_hold(m->x_m, ref.cable_m);
    stop_.reset();
    brake_.reset();
    status_.trolley_at_rest = true;
    report(Reported::kStopped, out);
    set_mode(Mode::kIdle, out);
    ref.x_m = hold_x_m_;
  }
}

std::optional<Command> ControllerCore::command(const plan::TrajectorySample& ref, const Measurement* m) {
  status_.trolley_at_rest = m && std::abs(m->xd_mps) < settings_.rest_speed_mps &&
                            ((mode_ == Mode::kIdle && hold_settled(*m)) ||
                             (mode_ == Mode::kEmergencyStop && brake_reached_rest_));
  if (mode_ == Mode::kFault) {
    // No (fresh) telemetry: nothing to feed back. Zero trolley force (the holding brake while an
    // emergency stop is latched), hoist held.
    return Command{0.0, fault_cable_m_, 0.0, 0.0, false};
  }
  if (mode_ == Mode::kEmergencyStop && (!m || brake_reached_rest_)) {
    return Command{0.0, brake_ ? brake_->cable_m : fault_cable_m_, 0.0, 0.0, true};
  }
  if (!m) return std::nullopt;
  status_.tracking_error_m = ref.x_m - m->x_m;
  if (mode_ != Mode::kIdle) {
    status_.max_tracking_error_m = std::max(status_.max_tracking_error_m, std::abs(status_.tracking_error_m));
  }
  return Command{pd_.update(ref, m->x_m, m->xd_mps), ref.cable_m, ref.cabled_mps, ref.cabledd_mps2, false};
}

double ControllerCore::update_clock(double now, const Measurement& m) {
  // The crane's own time, carried forward by the age of the newest sample: the reference follows
  // the crane, not this process's clock, so a late crane (or simulator) makes the plan wait.
  const double estimate = m.crane_time_s + (now - m.received_s);
  if (m.crane_time_s < last_sample_time_s_) crane_now_s_ = estimate;  // the crane restarted its clock
  last_sample_time_s_ = m.crane_time_s;
  crane_now_s_ = std::max(crane_now_s_, estimate);
  return crane_now_s_;
}

// ------------------------------------------------------------------------------- commands

void ControllerCore::process_commands(const Measurement* m, StepOutput& out) {
  // The emergency stop first: it overrides everything else that arrived with it.
  if (pending_estop_) {
    pending_estop_ = false;
    if (pending_order_) {
      // The job ends here, without a move: said in the status, so that its dispatcher can end it
      // (it handed the plan over and waits for this job's end).
      out.log.push_back({Severity::kWarn, "job '" + pending_order_->job_id + "': emergency stop, the plan is not started"});
      remember(pending_order_->job_id);
      status_.last_job_id = pending_order_->job_id;
      status_.last_job_end = MoveEnd::kStopped;
      status_.last_job_end_position_m = m ? m->x_m : status_.last_job_end_position_m;
      status_.max_swing_rad = 0.0;
      status_.residual_swing_rad = 0.0;
      pending_order_.reset();
    }
    pending_cancel_.reset();
    if (mode_ != Mode::kEmergencyStop) begin_brake(m, true, pending_estop_why_, Severity::kWarn, out);
  }
  if (pending_reset_) {
    pending_reset_ = false;
    if (mode_ != Mode::kEmergencyStop) {
      out.log.push_back({Severity::kWarn, "reset: no emergency stop latched, nothing to do"});
    } else if (!m) {
      refuse("", "reset_refused", "no fresh telemetry: cannot tell that the trolley is at rest", out);
    } else if (!brake_reached_rest_ || std::abs(m->xd_mps) >= settings_.rest_speed_mps) {
      refuse("", "reset_refused", "the trolley still moves (" + num(m->xd_mps) + " m/s)", out);
    } else {
      out.log.push_back({Severity::kWarn, "reset: emergency stop released, holding the trolley at " + num(m->x_m) + " m"});
      latched_ = false;
      released_s_ = last_step_s_;
      unlisted_since_release_ = false;
      brake_.reset();
      reset_hold(m->x_m, m->cable_m);
      set_mode(Mode::kIdle, out);
    }
  }
  if (pending_shutdown_) {
    pending_shutdown_ = false;
    shutting_down_ = true;
    if (mode_ == Mode::kTracking || mode_ == Mode::kSettling) begin_stop("shutdown", Severity::kInfo, out);
  }
  if (pending_cancel_) {
    const std::string job = *pending_cancel_;
    pending_cancel_.reset();
    if (pending_order_ && (job.empty() || job == pending_order_->job_id)) {
      out.log.push_back({Severity::kInfo, "job '" + pending_order_->job_id + "': cancelled before it started"});
      remember(pending_order_->job_id);
      pending_order_.reset();
    }
    if ((mode_ == Mode::kTracking || mode_ == Mode::kSettling) && (job.empty() || job == move_->job_id)) {
      begin_stop("cancel", Severity::kInfo, out);
    }
  }
  if (pending_order_) {
    if (!m) {
      // No telemetry from the crane yet (a controller just (re)started): the move starts on the
      // first step that has seen the crane, or is refused after order_wait_s.
      if (pending_order_since_s_ < 0.0) {
        pending_order_since_s_ = last_step_s_;
        out.log.push_back(
            {Severity::kInfo, "job '" + pending_order_->job_id + "': no telemetry from the crane yet, starting it then"});
      } else if (last_step_s_ - pending_order_since_s_ > settings_.order_wait_s) {
        const std::string id = pending_order_->job_id;
        pending_order_.reset();
        refuse(id, "plan_rejected_by_controller", "no telemetry from the crane within " + num(settings_.order_wait_s) + " s", out);
      }
      return;
    }
    MoveOrder order = std::move(*pending_order_);
    pending_order_.reset();
    begin_move(std::move(order), *m, out);
  }
}

void ControllerCore::begin_move(MoveOrder order, const Measurement& m, StepOutput& out) {
  if (finished_.count(order.job_id) || (move_ && move_->job_id == order.job_id) || stopping_job_ == order.job_id) {
    return;  // a repeat of a job this controller has run or runs: never twice
  }
  if (auto why = check_order(order, m)) {
    refuse(order.job_id, "plan_rejected_by_controller", *why, out);
    return;
  }
  // The feedforward assumes the job's load from now on (0: the model's payload).
  ControllerSettings pd = settings_.pd;
  if (order.payload_mass_kg > 0.0) pd.model.payload_mass_kg = order.payload_mass_kg;
  pd_ = PdController(pd);
  status_.job_id = order.job_id;
  status_.move_time_s = 0.0;
  status_.move_duration_s = order.trajectory.duration_s();
  status_.tracking_error_m = status_.max_tracking_error_m = 0.0;
  status_.max_swing_rad = status_.residual_swing_rad = 0.0;
  out.log.push_back({Severity::kInfo, "job '" + order.job_id + "': tracking " + num(order.trajectory.duration_s()) +
                                          " s move " + num(order.trajectory.task().start_m) + " -> " +
                                          num(order.trajectory.task().target_m) + " m"});
  move_ = Move{order.job_id, std::move(order.trajectory), crane_now_s_};
  set_mode(Mode::kTracking, out);
}

std::optional<std::string> ControllerCore::check_order(const MoveOrder& order, const Measurement& m) const {
  if (order.job_id.empty()) return std::string("the plan names no job");
  if (latched_ || mode_ == Mode::kEmergencyStop) return std::string("emergency stop latched: no move until reset");
  if (shutting_down_) return std::string("the controller is shutting down");
  if (mode_ == Mode::kFault) return std::string("fault: no fresh telemetry from the crane");
  if (mode_ != Mode::kIdle) return "busy with job '" + status_.job_id + "'";
  const plan::Trajectory& trajectory = order.trajectory;
  const plan::Task& task = trajectory.task();
  const double d = task.direction();
  const plan::RampShape& a = trajectory.accel_ramp().shape();
  const plan::RampShape& b = trajectory.decel_ramp().shape();
  if (!(std::isfinite(trajectory.duration_s()) && trajectory.duration_s() >= 0.0)) {
    return "the plan's duration is " + num(trajectory.duration_s()) + " s";
  }
  if (task.travels() && !trajectory.tabulated() && (a.direction != d || b.direction != d)) {
    return std::string("the plan's ramps do not travel in the direction of its target");
  }
  if (task.travels() && !trajectory.tabulated() &&
      (a.cable_from_m != task.pendulum(task.cable_start_m) || a.cable_to_m != task.pendulum(task.cable_travel_m) ||
       b.cable_from_m != task.pendulum(task.cable_end_m) || b.cable_to_m != task.pendulum(task.cable_travel_m))) {
    return std::string("the plan's cable profile does not match its task");
  }
  if (!(order.payload_mass_kg >= 0.0 && order.payload_mass_kg <= settings_.payload_max_kg)) {
    return "the plan's payload " + num(order.payload_mass_kg) + " kg is beyond the crane's rated load " +
           num(settings_.payload_max_kg) + " kg";
  }
  if (std::abs(task.start_m - m.x_m) > settings_.start_tolerance_m) {
    return "the plan starts at " + num(task.start_m) + " m, the trolley is at " + num(m.x_m) + " m";
  }
  if (std::abs(task.cable_start_m - m.cable_m) > settings_.start_tolerance_m) {
    return "the plan starts with a " + num(task.cable_start_m) + " m cable, the cable is " + num(m.cable_m) + " m";
  }
  const auto violations = plan::check_trajectory(trajectory, settings_.limits);
  if (!violations.empty()) {
    std::string text = "fails " + violations.front().name + ": " + violations.front().message;
    if (violations.size() > 1) text += " (and " + std::to_string(violations.size() - 1) + " more)";
    return text;
  }
  return std::nullopt;
}

void ControllerCore::refuse(const std::string& job_id, const std::string& code, const std::string& text,
                            StepOutput& out) {
  ++status_.refusals;
  status_.refused_job_id = job_id;
  status_.refusal_code = code;
  status_.refusal_text = text;
  out.log.push_back(
      {Severity::kWarn, (job_id.empty() ? std::string("reset") : "job '" + job_id + "'") + " refused: " + code + ": " + text});
  if (!job_id.empty()) remember(job_id);
  report(status_.state, out);
}

// --------------------------------------------------------------------------------- stops

void ControllerCore::begin_stop(const char* why, Severity severity, StepOutput& out) {
  const plan::Trajectory& trajectory = move_->trajectory;
  const double t = crane_now_s_ - move_->start_s;
  Stop stop;
  stop.start_s = crane_now_s_;
  if (mode_ == Mode::kTracking && t < trajectory.tf2_s()) {
    // Accelerating or cruising: a swing-free stop ramp from the reference's state now.
    const plan::TrajectorySample r = trajectory.at(t);
    plan::StopStart start;
    start.x_m = r.x_m;
    start.xd_mps = r.xd_mps;
    start.theta_rad = r.theta_rad;
    start.thetad_radps = r.thetad_radps;
    start.thetadd_radps2 = r.thetadd_radps2;
    start.cable_m = r.cable_m;
    start.cabled_mps = r.cabled_mps;
    start.cabledd_mps2 = r.cabledd_mps2;
    auto ramp = plan::StopRamp::plan(start, settings_.limits);
    const double d = trajectory.task().direction();
    if (ramp && d * (ramp->stop_position_m() - trajectory.task().target_m) <= 1e-9 &&
        ramp->stop_position_m() >= settings_.limits.rail_min_m && ramp->stop_position_m() <= settings_.limits.rail_max_m) {
      stop.end_s = crane_now_s_ + ramp->duration_s();
      stop.ramp = std::move(ramp).value();
    }
  }
  if (!stop.ramp) {
    stop.plan_tail = move_;  // already decelerating (or no shorter stop): the plan itself stops
    stop.end_s = move_->start_s + trajectory.duration_s();
  }
  out.log.push_back({severity, "job '" + move_->job_id + "': " + why + ": swing-free stop, at rest in " +
                                   num(std::max(0.0, stop.end_s - crane_now_s_)) + " s" +
                                   (stop.ramp ? " at " + num(stop.ramp->stop_position_m()) + " m"
                                              : " (the plan's own deceleration)")});
  stopping_job_ = move_->job_id;
  remember(move_->job_id);
  status_.move_duration_s = stop.end_s - stop.start_s;
  move_.reset();
  stop_ = std::move(stop);
  brake_.reset();
  set_mode(Mode::kStopping, out);
}

void ControllerCore::begin_brake(const Measurement* m, bool latch, const std::string& why, Severity severity,
                                 StepOutput& out) {
  std::string job = stopping_job_;
  if (move_) job = move_->job_id;
  if (!job.empty()) remember(job);
  stopping_job_ = job;
  Brake brake;
  brake.start_s = crane_now_s_;
  brake.decel_mps2 = settings_.emergency_decel_mps2;
  if (m) {
    brake.x0_m = m->x_m;
    brake.v0_mps = m->xd_mps;
    brake.cable_m = m->cable_m;
  } else {
    brake.x0_m = hold_x_m_;
    brake.cable_m = fault_cable_m_;
  }
  out.log.push_back({severity, why + (job.empty() ? std::string() : " (job '" + job + "')") + ": braking at " +
                                   num(brake.decel_mps2) + " m/s² from " + num(brake.v0_mps) + " m/s, hoist held" +
                                   (latch ? "; latched until reset" : "")});
  move_.reset();
  stop_.reset();
  brake_ = m ? std::optional<Brake>(brake) : std::nullopt;
  brake_reached_rest_ = false;
  status_.move_duration_s = brake.end_s() - brake.start_s;
  if (latch) latched_ = true;
  if (!m) fault_cable_m_ = brake.cable_m;
  set_mode(latch ? Mode::kEmergencyStop : Mode::kStopping, out);
}

plan::TrajectorySample ControllerCore::Stop::at(double clock) const {
  if (ramp) {
    plan::TrajectorySample s = ramp->at(clock - start_s);
    return s;
  }
  return plan_tail->trajectory.at(clock - plan_tail->start_s);
}

double ControllerCore::Brake::end_s() const { return start_s + std::abs(v0_mps) / decel_mps2; }

plan::TrajectorySample ControllerCore::Brake::at(double clock) const {
  // Constant deceleration from the measured speed to rest, then hold.
  const double t = std::clamp(clock - start_s, 0.0, end_s() - start_s);
  const double sign = v0_mps > 0.0 ? 1.0 : (v0_mps < 0.0 ? -1.0 : 0.0);
  plan::TrajectorySample s;
  s.time_s = clock - start_s;
  s.x_m = x0_m + v0_mps * t - 0.5 * sign * decel_mps2 * t * t;
  s.xd_mps = v0_mps - sign * decel_mps2 * t;
  s.xdd_mps2 = clock < end_s() ? -sign * decel_mps2 : 0.0;
  s.cable_m = cable_m;
  return s;
}

void ControllerCore::enter_fault(StepOutput& out) {
  std::string line = "telemetry stale for " + num(settings_.telemetry_timeout_s) + " s: fault, zero trolley force";
  fault_cable_m_ = hold_cable_m_;
  if (move_) fault_cable_m_ = move_->trajectory.at(crane_now_s_ - move_->start_s).cable_m;
  if (stop_) fault_cable_m_ = stop_->at(crane_now_s_).cable_m;
  if (brake_) fault_cable_m_ = brake_->cable_m;
  std::string job = move_ ? move_->job_id : stopping_job_;
  if (!job.empty()) {
    line += ", job '" + job + "' abandoned";
    remember(job);
    stopping_job_ = job;
    end_move(MoveEnd::kAbandoned, last_x_m_, out);
  }
  out.log.push_back({Severity::kWarn, line});
  move_.reset();
  stop_.reset();
  brake_.reset();
  stopping_job_.clear();
  set_mode(Mode::kFault, out);
}

void ControllerCore::end_move(MoveEnd end, double x_m, StepOutput& out) {
  const std::string job = move_ ? move_->job_id : (stopping_job_.empty() ? status_.job_id : stopping_job_);
  // An abandoned move (telemetry lost mid-move) is trouble; a completed or stopped one is not.
  const Severity severity = end == MoveEnd::kAbandoned ? Severity::kWarn : Severity::kInfo;
  out.log.push_back({severity, "job '" + job + "': move " + to_string(end) + " at " + num(x_m) + " m (max swing " +
                                   num(status_.max_swing_rad) + " rad, residual " + num(status_.residual_swing_rad) +
                                   " rad)"});
  status_.last_job_id = job;
  status_.last_job_end = end;
  status_.last_job_end_position_m = x_m;
}

// ------------------------------------------------------------------------------ bookkeeping

void ControllerCore::set_mode(Mode mode, StepOutput& out) {
  mode_ = mode;
  if (mode == Mode::kIdle) {
    status_.job_id.clear();
    status_.move_duration_s = 0.0;
    hold_ref_clock_s_ = -1.0;
  }
  report(reported(mode), out);
}

void ControllerCore::report(Reported state, StepOutput& out) {
  status_.state = state;
  // A crane clock that went back (a restarted simulator) never makes a negative move time.
  status_.move_time_s = std::max(0.0, status_.move_time_s);
  out.reports.push_back(status_);
}

void ControllerCore::remember(const std::string& job_id) {
  if (job_id.empty() || !finished_.insert(job_id).second) return;
  finished_order_.push_back(job_id);
  while (finished_order_.size() > settings_.remembered_jobs) {
    finished_.erase(finished_order_.front());
    finished_order_.pop_front();
  }
}

void ControllerCore::reset_hold(double x_m, double cable_m) {
  hold_x_m_ = hold_ref_x_m_ = x_m;
  hold_cable_m_ = cable_m;
  hold_ref_v_mps_ = 0.0;
  hold_ref_clock_s_ = -1.0;
}

void ControllerCore::correct_for_swing(plan::TrajectorySample& ref, const Measurement& m, double clock) {
  const SwingFeedback& fb = settings_.pd.swing;
  if (!settings_.pd.swing_feedback()) return;
  const double dt = swing_.clock_s < 0.0 ? 0.0 : std::clamp(clock - swing_.clock_s, 0.0, 0.01);
  swing_.clock_s = clock;
  const sim::CraneParams& model = settings_.pd.model;
  const double length = pendulum_length_m(model, m.cable_m);
  const double c = 2.0 * fb.damping_ratio * std::sqrt(model.gravity_mps2 * length);
  const double w = fb.return_radps;
  double damping = c * (m.thetad_radps - ref.thetad_radps);
  // At swing_max_offset_m from the plan the correction stops reaching further out and only
  // returns (smoothly: a hard stop there would itself jerk the trolley and swing the load).
  if (std::abs(swing_.x_m) >= fb.max_offset_m && damping * swing_.x_m > 0.0) damping = 0.0;
  const double a = std::clamp(damping - w * w * swing_.x_m - 2.0 * w * swing_.v_mps, -fb.max_accel_mps2,
                              fb.max_accel_mps2);
  // The corrected reference never asks for more than the crane's speed limit (the plan may cruise
  // at it): the correction saturates there and does not wind up.
  const double vmax = settings_.limits.trolley_speed_max_mps;
  const double v = std::clamp(swing_.v_mps + a * dt, -vmax - ref.xd_mps, vmax - ref.xd_mps);
  const double applied = dt > 0.0 ? (v - swing_.v_mps) / dt : 0.0;
  swing_.v_mps = v;
  swing_.x_m += swing_.v_mps * dt;
  ref.x_m += swing_.x_m;
  ref.xd_mps += swing_.v_mps;
  ref.xdd_mps2 += dt > 0.0 ? applied : a;
}

double ControllerCore::swing_return_bound_s() const {
  return settings_.pd.swing_feedback() ? kSwingReturnPeriods / settings_.pd.swing.return_radps : 0.0;
}

bool ControllerCore::swing_returned() const {
  return std::abs(swing_.x_m) <= kSwingReturnedM && std::abs(swing_.v_mps) <= kSwingReturnedM;
}

bool ControllerCore::hold_settled(const Measurement& m) const {
  // The swing the hold has yet to damp, as the payload's horizontal excursion L·A: damping it
  // moves the trolley by about as much.
  const sim::CraneParams& model = settings_.pd.model;
  const double length = pendulum_length_m(model, m.cable_m);
  const double omega = std::sqrt(model.gravity_mps2 / length);
  const double amplitude_rad = std::hypot(m.theta_rad, m.thetad_radps / omega);
  return length * amplitude_rad <= 0.5 * settings_.start_tolerance_m &&
         std::abs(hold_ref_x_m_ - hold_x_m_) <= 0.25 * settings_.start_tolerance_m &&
         std::abs(hold_ref_v_mps_) < settings_.rest_speed_mps;
}

plan::TrajectorySample ControllerCore::hold_reference(const Measurement& m, double clock) {
  const double dt = hold_ref_clock_s_ < 0.0 ? 0.0 : std::clamp(clock - hold_ref_clock_s_, 0.0, 0.01);
  hold_ref_clock_s_ = clock;
  const double cable_m = std::max(m.cable_m, 0.05);
  const double c = 2.0 * kHoldDampingRatio * std::sqrt(settings_.pd.model.gravity_mps2 * cable_m);
  const double w = kHoldReturnRadps;
  const double a = std::clamp(c * m.thetad_radps - w * w * (hold_ref_x_m_ - hold_x_m_) - 2.0 * w * hold_ref_v_mps_,
                              -kHoldAccelMaxMps2, kHoldAccelMaxMps2);
  hold_ref_v_mps_ += a * dt;
  hold_ref_x_m_ += hold_ref_v_mps_ * dt;
  const plan::CraneLimits& limits = settings_.limits;
  if (hold_ref_x_m_ < limits.rail_min_m || hold_ref_x_m_ > limits.rail_max_m) {
    hold_ref_x_m_ = std::clamp(hold_ref_x_m_, limits.rail_min_m, limits.rail_max_m);
    hold_ref_v_mps_ = 0.0;  // at the end of the rail: damp from the other side only
  }
  plan::TrajectorySample ref;
  ref.x_m = hold_ref_x_m_;
  ref.xd_mps = hold_ref_v_mps_;
  ref.xdd_mps2 = a;
  ref.cable_m = hold_cable_m_;
  return ref;
}

}  // namespace crane::control
