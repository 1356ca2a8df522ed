#include "crane/control/controller_core.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

#include "crane/plan/constraints.h"
#include "crane/util/text.h"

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
/// A leg of a route starts this close to where the legs before it end, and to the cable the leg
/// before it ends with [m].
constexpr double kLegJoinM = 0.001;
/// The plan check samples a route's overlapping legs and the whole move for the floor this often
/// [s], in at most kMaxCheckSamples samples (a longer move more coarsely).
constexpr double kCheckPeriodS = 0.01;
constexpr double kMaxCheckSamples = 100000.0;

std::string num(double v) { return text::number(v); }

/// The model's pendulum length at this cable (never below 5 cm, where the formulas would blow up).
double pendulum_length_m(const sim::CraneParams& model, double cable_m) {
  return std::max(sim::pendulum(model, {cable_m, 0.0, 0.0}).length_m, 0.05);
}

bool finite(const Measurement& m, bool bridge) {
  return std::isfinite(m.crane_time_s) && std::isfinite(m.x_m) && std::isfinite(m.xd_mps) &&
         std::isfinite(m.cable_m) && m.cable_m > 0.0 && std::isfinite(m.cabled_mps) &&
         std::isfinite(m.theta_rad) && std::isfinite(m.thetad_radps) && std::isfinite(m.received_s) &&
         (!bridge || (std::isfinite(m.y_m) && std::isfinite(m.yd_mps) && std::isfinite(m.theta_y_rad) &&
                      std::isfinite(m.theta_yd_radps)));
}

/// The feedforward's model with the job's load (0: the model's payload).
ControllerSettings with_payload(ControllerSettings pd, double payload_mass_kg) {
  if (payload_mass_kg > 0.0) pd.model.payload_mass_kg = payload_mass_kg;
  return pd;
}

std::optional<PlanarPdController> planar_law(const ControllerSettings& pd,
                                             const std::optional<BridgeAxisSettings>& bridge) {
  if (!bridge) return std::nullopt;
  return PlanarPdController(pd, bridge->model);
}

/// A reference sample at rest where it is: no speed, no swing, the hoist still.
void hanging_still(plan::TrajectorySample& s) {
  s.xd_mps = s.xdd_mps2 = 0.0;
  s.theta_rad = s.thetad_radps = s.thetadd_radps2 = 0.0;
  s.cabled_mps = s.cabledd_mps2 = 0.0;
}

/// The crane's limits for the bridge's axis alone (a stop ramp along y): the runway as the rail,
/// the bridge's speed limit.
plan::CraneLimits runway_axis(plan::CraneLimits limits, const plan::RunwayLimits& runway) {
  limits.rail_min_m = runway.runway_min_m;
  limits.rail_max_m = runway.runway_max_m;
  limits.trolley_speed_max_mps = runway.bridge_speed_max_mps;
  return limits;
}

/// Limits whose cable range is in pendulum lengths (the cable + `offset_m`), for a stop ramp.
plan::CraneLimits in_pendulum_lengths(plan::CraneLimits limits, double offset_m) {
  limits.cable_min_m += offset_m;
  limits.cable_max_m += offset_m;
  return limits;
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

ControllerCore::ControllerCore(const ControllerCoreSettings& settings)
    : settings_(settings), pd_(settings.pd), planar_pd_(planar_law(settings.pd, settings.bridge)) {}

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
  const Reference ref = reference(m, crane_now_s_, out);
  out.command = command(ref, m);
  return out;
}

const Measurement* ControllerCore::fresh_measurement(double now, const std::optional<Measurement>& latest) {
  if (!latest || !finite(*latest, settings_.bridge.has_value())) return nullptr;
  update_clock(now, *latest);
  last_x_m_ = latest->x_m;
  last_y_m_ = latest->y_m;
  return now - latest->received_s <= settings_.telemetry_timeout_s ? &*latest : nullptr;
}

void ControllerCore::detect_fault(const Measurement* m, bool on_time, StepOutput& out) {
  if (m && !seen_crane_) {
    seen_crane_ = true;
    reset_hold(m->x_m, m->y_m, m->cable_m);
  }
  if (!m && seen_crane_ && on_time && mode_ != Mode::kFault && mode_ != Mode::kEmergencyStop) enter_fault(out);
  if (m && mode_ == Mode::kFault) {
    out.log.push_back({Severity::kInfo, "telemetry back, holding the trolley where it is"});
    reset_hold(m->x_m, m->y_m, m->cable_m);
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

double ControllerCore::soft_bridge_speed_mps() const {
  return settings_.bridge ? settings_.bridge->runway.bridge_speed_max_mps * (1.0 + settings_.speed_margin)
                          : 0.0;
}

bool ControllerCore::at_rest(const Measurement& m) const {
  return std::abs(m.xd_mps) < settings_.rest_speed_mps &&
         (!settings_.bridge || std::abs(m.yd_mps) < settings_.rest_speed_mps);
}

double ControllerCore::swing_rad(const Measurement& m) const {
  return settings_.bridge ? sim::total_swing(m.theta_rad, m.theta_y_rad) : std::abs(m.theta_rad);
}

std::string ControllerCore::position_text(double x_m, double y_m) const {
  return settings_.bridge ? "(" + num(x_m) + ", " + num(y_m) + ") m" : num(x_m) + " m";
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
  if (off_rail || std::abs(m->xd_mps) > soft_speed_mps()) {
    begin_brake(m, false,
                off_rail
                    ? "soft limit: trolley at " + std::string(num(m->x_m)) + " m, beyond the rail"
                    : "soft limit: trolley at " + std::string(num(m->xd_mps)) + " m/s, above the speed limit",
                Severity::kInfo, out);
    return;
  }
  if (!settings_.bridge) return;
  // The bridge: the runway as the rail.
  const plan::RunwayLimits& runway = settings_.bridge->runway;
  const bool off_runway = m->y_m < runway.runway_min_m - settings_.rail_margin_m ||
                          m->y_m > runway.runway_max_m + settings_.rail_margin_m;
  if (!off_runway && std::abs(m->yd_mps) <= soft_bridge_speed_mps()) return;
  begin_brake(m, false,
              off_runway ? "soft limit: bridge at " + num(m->y_m) + " m, beyond the runway"
                         : "soft limit: bridge at " + num(m->yd_mps) + " m/s, above the speed limit",
              Severity::kInfo, out);
}

ControllerCore::Reference ControllerCore::reference(const Measurement* m, double clock, StepOutput& out) {
  Reference ref;
  ref.trolley.x_m = hold_trolley_.at_m;
  ref.trolley.cable_m = hold_cable_m_;
  ref.bridge.x_m = hold_bridge_.at_m;
  ref.bridge.cable_m = hold_cable_m_;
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
    swing_trolley_ = swing_bridge_ = {};
    swing_clock_s_ = -1.0;
  }

  // Soft limits on the reference itself: on the rail (and the runway), within the speed bounds.
  const plan::CraneLimits& limits = settings_.limits;
  ref.trolley.x_m = std::clamp(ref.trolley.x_m, limits.rail_min_m, limits.rail_max_m);
  ref.trolley.xd_mps = std::clamp(ref.trolley.xd_mps, -soft_speed_mps(), soft_speed_mps());
  if (settings_.bridge) {
    const plan::RunwayLimits& runway = settings_.bridge->runway;
    ref.bridge.x_m = std::clamp(ref.bridge.x_m, runway.runway_min_m, runway.runway_max_m);
    ref.bridge.xd_mps = std::clamp(ref.bridge.xd_mps, -soft_bridge_speed_mps(), soft_bridge_speed_mps());
  }
  return ref;
}

ControllerCore::Reference ControllerCore::on_axes(const plan::TrajectorySample& along,
                                                  const std::optional<plan::PathFrame>& path) const {
  if (!path) return Reference{along, {}};
  const plan::PlanarSample p = path->map(along);
  Reference ref;
  ref.trolley = along;
  ref.trolley.x_m = p.x_m;
  ref.trolley.xd_mps = p.xd_mps;
  ref.trolley.xdd_mps2 = p.xdd_mps2;
  ref.trolley.theta_rad = p.theta_x_rad;
  ref.trolley.thetad_radps = p.theta_xd_radps;
  ref.bridge = ref.trolley;
  ref.bridge.x_m = p.y_m;
  ref.bridge.xd_mps = p.yd_mps;
  ref.bridge.xdd_mps2 = p.ydd_mps2;
  ref.bridge.theta_rad = p.theta_y_rad;
  ref.bridge.thetad_radps = p.theta_yd_radps;
  // The swing's second derivatives that the axes' accelerations give by the 3-D model (E1)/(E2).
  const sim::CraneParams& model = pd_.settings().model;
  const model::Cable pendulum = sim::pendulum(model, {along.cable_m, along.cabled_mps, along.cabledd_mps2});
  std::tie(ref.trolley.thetadd_radps2, ref.bridge.thetadd_radps2) =
      sim::swing_accelerations(p.theta_x_rad, p.theta_xd_radps, p.theta_y_rad, p.theta_yd_radps, p.xdd_mps2,
                               p.ydd_mps2, pendulum, model.gravity_mps2);
  return ref;
}

ControllerCore::Reference ControllerCore::move_reference(const Measurement* m, double clock,
                                                         StepOutput& out) {
  status_.move_time_s = clock - move_->start_s;
  const double duration_s = move_->duration_s;
  Reference ref = move_at(*move_, status_.move_time_s);
  if (mode_ == Mode::kSettling) {
    // After the planned end the reference is the target at rest, with the payload hanging
    // still: what a plan of another method (a trapezoid) has left swinging is not wanted.
    hanging_still(ref.trolley);
    hanging_still(ref.bridge);
  }
  if (m) {
    status_.max_swing_rad = std::max(status_.max_swing_rad, swing_rad(*m));
    if (mode_ == Mode::kSettling) {
      status_.residual_swing_rad = std::max(status_.residual_swing_rad, swing_rad(*m));
    }
  }
  if (mode_ == Mode::kTracking && status_.move_time_s >= duration_s) {
    set_mode(Mode::kSettling, out);
  } else if (mode_ == Mode::kSettling && status_.move_time_s >= duration_s + settings_.settle_s &&
             (swing_returned() || status_.move_time_s >= duration_s + settings_.settle_s + swing_return_bound_s())) {
    reset_hold(ref.trolley.x_m, ref.bridge.x_m, ref.trolley.cable_m);
    // The idle hold takes over the swing correction where it stands (no jump in the reference).
    hold_trolley_.ref_m += swing_trolley_.x_m;
    hold_trolley_.ref_v_mps = swing_trolley_.v_mps;
    hold_bridge_.ref_m += swing_bridge_.x_m;
    hold_bridge_.ref_v_mps = swing_bridge_.v_mps;
    swing_trolley_ = swing_bridge_ = {};
    swing_clock_s_ = -1.0;
    remember(move_->job_id);
    end_move(MoveEnd::kCompleted, m ? m->x_m : ref.trolley.x_m, m ? m->y_m : ref.bridge.x_m, out);
    move_.reset();
    status_.trolley_at_rest = m && at_rest(*m);
    report(Reported::kDone, out);
    set_mode(Mode::kIdle, out);
    ref.trolley.x_m = hold_trolley_.at_m;
    ref.bridge.x_m = hold_bridge_.at_m;
  }
  return ref;
}

void ControllerCore::stop_reference(Reference& ref, const Measurement* m, double clock, StepOutput& out) {
  if (mode_ == Mode::kEmergencyStop && !brake_ && m) {
    begin_brake(m, true, "emergency stop (telemetry back)", Severity::kWarn, out);
  }
  if (stop_) {
    ref = stop_at(*stop_, clock);
    status_.move_time_s = clock - stop_->start_s;
  } else if (brake_) {
    ref = brake_->at(clock);
    status_.move_time_s = clock - brake_->start_s;
  }
  if (m) status_.max_swing_rad = std::max(status_.max_swing_rad, swing_rad(*m));
  // A stop ramp is held stop_hold_s before the stop is complete; a hold at a corner (already at
  // rest) is complete as soon as the crane is at rest.
  const double end_s = stop_ ? stop_->end_s + (shutting_down_ || stop_->hold ? 0.0 : settings_.stop_hold_s)
                             : (brake_ ? brake_->end_s() : clock);
  const bool still = m && at_rest(*m);
  if (!(clock >= end_s && still && (stop_ || brake_) && !(mode_ == Mode::kEmergencyStop && brake_reached_rest_))) {
    return;
  }
  if (!stopping_job_.empty()) end_move(MoveEnd::kStopped, m->x_m, m->y_m, out);
  stopping_job_.clear();
  if (mode_ == Mode::kEmergencyStop) {
    brake_reached_rest_ = true;
    brake_->trolley.x0_m = m->x_m;  // hold where it came to rest
    brake_->trolley.v0_mps = 0.0;
    if (brake_->bridge) {
      brake_->bridge->x0_m = m->y_m;
      brake_->bridge->v0_mps = 0.0;
    }
    out.log.push_back({Severity::kWarn, "emergency stop: trolley at rest at " +
                                            position_text(m->x_m, m->y_m) + "; latched until reset"});
    status_.job_id.clear();
    status_.trolley_at_rest = true;
    report(Reported::kEmergencyStop, out);
  } else {
    reset_hold(m->x_m, m->y_m, ref.trolley.cable_m);
    stop_.reset();
    brake_.reset();
    status_.trolley_at_rest = true;
    report(Reported::kStopped, out);
    set_mode(Mode::kIdle, out);
    ref.trolley.x_m = hold_trolley_.at_m;
    ref.bridge.x_m = hold_bridge_.at_m;
  }
}

std::optional<Command> ControllerCore::command(const Reference& ref, const Measurement* m) {
  status_.trolley_at_rest =
      m && at_rest(*m) &&
      ((mode_ == Mode::kIdle && hold_settled(*m)) || (mode_ == Mode::kEmergencyStop && brake_reached_rest_));
  if (mode_ == Mode::kFault) {
    // No (fresh) telemetry: nothing to feed back. Zero trolley force (the holding brake while an
    // emergency stop is latched), hoist held.
    return Command{0.0, fault_cable_m_, 0.0, 0.0, false};
  }
  if (mode_ == Mode::kEmergencyStop && (!m || brake_reached_rest_)) {
    return Command{0.0, brake_ ? brake_->cable_m : fault_cable_m_, 0.0, 0.0, true};
  }
  if (!m) return std::nullopt;
  const plan::TrajectorySample& trolley = ref.trolley;
  status_.tracking_error_m =
      settings_.bridge ? std::hypot(trolley.x_m - m->x_m, ref.bridge.x_m - m->y_m) : trolley.x_m - m->x_m;
  if (mode_ != Mode::kIdle) {
    status_.max_tracking_error_m = std::max(status_.max_tracking_error_m, std::abs(status_.tracking_error_m));
  }
  if (!planar_pd_) {
    return Command{pd_.update(trolley, m->x_m, m->xd_mps), trolley.cable_m, trolley.cabled_mps,
                   trolley.cabledd_mps2, false};
  }
  const PlanarPdController::Forces f =
      planar_pd_->update(trolley, ref.bridge, m->x_m, m->xd_mps, m->y_m, m->yd_mps);
  return Command{f.trolley_n, trolley.cable_m, trolley.cabled_mps, trolley.cabledd_mps2, false, f.bridge_n};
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
      status_.last_job_end_position_y_m = m ? m->y_m : status_.last_job_end_position_y_m;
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
    } else if (!brake_reached_rest_ || !at_rest(*m)) {
      refuse("", "reset_refused",
             settings_.bridge && std::abs(m->xd_mps) < settings_.rest_speed_mps
                 ? "the bridge still moves (" + num(m->yd_mps) + " m/s)"
                 : "the trolley still moves (" + num(m->xd_mps) + " m/s)",
             out);
    } else {
      out.log.push_back({Severity::kWarn, "reset: emergency stop released, holding the trolley at " +
                                              position_text(m->x_m, m->y_m)});
      latched_ = false;
      released_s_ = last_step_s_;
      unlisted_since_release_ = false;
      brake_.reset();
      reset_hold(m->x_m, m->y_m, m->cable_m);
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
  // The feedforward assumes the job's load and the move's pendulum from now on, until the next
  // order (0 / none: the model's).
  ControllerSettings pd = with_payload(settings_.pd, order.payload_mass_kg);
  if (order.pendulum_offset_m) pd.model.pendulum_offset_m = *order.pendulum_offset_m;
  pd_ = PdController(pd);
  planar_pd_ = planar_law(pd, settings_.bridge);
  Move move = move_of(order, crane_now_s_);
  status_.job_id = order.job_id;
  status_.move_time_s = 0.0;
  status_.move_duration_s = move.duration_s;
  status_.tracking_error_m = status_.max_tracking_error_m = 0.0;
  status_.max_swing_rad = status_.residual_swing_rad = 0.0;
  std::string line = "job '" + order.job_id + "': tracking " + num(move.duration_s) + " s ";
  const Leg& first = move.legs.front();
  if (move.legs.size() > 1) {
    const Reference to = move_at(move, move.duration_s);
    line += "route of " + std::to_string(move.legs.size()) + " legs " + position_text(first.from_x_m, first.from_y_m) +
            " -> " + position_text(to.trolley.x_m, to.bridge.x_m);
  } else if (first.path) {
    line += "move " + position_text(first.from_x_m, first.from_y_m) + " -> " +
            position_text(first.to_x_m, first.to_y_m);
  } else {
    const plan::Task& task = first.trajectory.task();
    line += "move " + num(task.start_m) + " -> " + num(task.target_m) + " m";
  }
  out.log.push_back({Severity::kInfo, line});
  move_ = std::move(move);
  set_mode(Mode::kTracking, out);
}

ControllerCore::Move ControllerCore::move_of(const MoveOrder& order, double start_s) const {
  Move move;
  move.job_id = order.job_id;
  move.start_s = start_s;
  move.load_height_m = order.load_height_m;
  for (const MoveLeg& leg : order.legs) {
    Leg l{leg.trajectory, leg.path, leg.start_s, settings_.limits};
    l.limits = leg.path && settings_.bridge ? leg.path->limits_along(settings_.limits, settings_.bridge->runway)
                                            : settings_.limits;
    const Reference from = on_axes(leg.trajectory.at(0.0), leg.path);
    const Reference to = on_axes(leg.trajectory.at(leg.trajectory.duration_s()), leg.path);
    l.from_x_m = from.trolley.x_m;
    l.to_x_m = to.trolley.x_m;
    if (leg.path) {
      l.from_y_m = from.bridge.x_m;
      l.to_y_m = to.bridge.x_m;
    }
    move.duration_s = std::max(move.duration_s, l.end_s());
    move.legs.push_back(std::move(l));
  }
  return move;
}

ControllerCore::Reference ControllerCore::move_at(const Move& move, double t) const {
  // The latest leg started gives the cable and the base of the sample; every other leg started
  // adds its displacement so far, and while it runs its speeds, accelerations and swing.
  std::size_t latest = 0;
  for (std::size_t i = 1; i < move.legs.size(); ++i) {
    if (move.legs[i].start_s <= t) latest = i;
  }
  const Leg& base = move.legs[latest];
  Reference ref = on_axes(base.trajectory.at(t - base.start_s), base.path);
  if (latest == 0) return ref;  // the first leg alone: its own sample (a one-leg move exactly)
  // Where the first leg starts, less where this one does: the legs between add their part.
  double dx = move.legs.front().from_x_m - base.from_x_m;
  double dy = move.legs.front().from_y_m - base.from_y_m;
  for (std::size_t j = 0; j < move.legs.size(); ++j) {
    const Leg& leg = move.legs[j];
    if (j == latest || leg.start_s > t) continue;
    if (t >= leg.end_s()) {
      dx += leg.to_x_m - leg.from_x_m;
      dy += leg.to_y_m - leg.from_y_m;
      continue;
    }
    const Reference r = on_axes(leg.trajectory.at(t - leg.start_s), leg.path);
    dx += r.trolley.x_m - leg.from_x_m;
    dy += leg.path ? r.bridge.x_m - leg.from_y_m : 0.0;
    for (auto [sum, add] : {std::pair{&ref.trolley, &r.trolley}, std::pair{&ref.bridge, &r.bridge}}) {
      sum->xd_mps += add->xd_mps;
      sum->xdd_mps2 += add->xdd_mps2;
      sum->theta_rad += add->theta_rad;
      sum->thetad_radps += add->thetad_radps;
      sum->thetadd_radps2 += add->thetadd_radps2;
    }
  }
  ref.trolley.x_m += dx;
  ref.bridge.x_m += dy;
  return ref;
}

std::optional<std::string> ControllerCore::check_order(const MoveOrder& order, const Measurement& m) const {
  if (order.job_id.empty()) return std::string("the plan names no job");
  if (latched_ || mode_ == Mode::kEmergencyStop) return std::string("emergency stop latched: no move until reset");
  if (shutting_down_) return std::string("the controller is shutting down");
  if (mode_ == Mode::kFault) return std::string("fault: no fresh telemetry from the crane");
  if (mode_ != Mode::kIdle) return "busy with job '" + status_.job_id + "'";
  if (order.legs.empty()) return std::string("the plan has no leg");
  if (!(order.payload_mass_kg >= 0.0 && order.payload_mass_kg <= settings_.payload_max_kg)) {
    return "the plan's payload " + num(order.payload_mass_kg) + " kg is beyond the crane's rated load " +
           num(settings_.payload_max_kg) + " kg";
  }
  if (order.pendulum_offset_m &&
      !(std::isfinite(*order.pendulum_offset_m) && settings_.limits.cable_min_m + *order.pendulum_offset_m >= 0.0)) {
    return "the move's pendulum offset " + num(*order.pendulum_offset_m) + " m gives no pendulum";
  }
  if (!(std::isfinite(order.load_height_m) && order.load_height_m >= 0.0)) {
    return "the load's height " + num(order.load_height_m) + " m is not a height";
  }
  // Each leg, and where it starts: the first where the crane is, each later one where the legs
  // before it end, at the cable the leg before it ends with.
  double x = m.x_m, y = settings_.bridge ? m.y_m : 0.0, cable = m.cable_m;
  for (std::size_t i = 0; i < order.legs.size(); ++i) {
    const MoveLeg& leg = order.legs[i];
    if (i == 0 ? leg.start_s != 0.0 : !(std::isfinite(leg.start_s) && leg.start_s >= order.legs[i - 1].start_s)) {
      return "leg " + std::to_string(i + 1) + " starts at " + num(leg.start_s) + " s" +
             (i == 0 ? std::string(": the first leg starts the move, at 0")
                     : ", before the leg before it (" + num(order.legs[i - 1].start_s) + " s)");
    }
    if (auto why = check_leg(order, i, x, y, cable)) return why;
    // The next leg starts where this one ends, displaced as the legs before put the trolley
    // (the first leg's own start, not the measured trolley: it was within the tolerance).
    const plan::TrajectorySample from = leg.trajectory.at(0.0), to = leg.trajectory.at(leg.trajectory.duration_s());
    const plan::PlanarSample a = leg.path ? leg.path->map(from) : plan::PlanarSample{};
    const plan::PlanarSample b = leg.path ? leg.path->map(to) : plan::PlanarSample{};
    const double ax = leg.path ? a.x_m : from.x_m, bx = leg.path ? b.x_m : to.x_m;
    if (i == 0) {
      x = ax;
      y = a.y_m;
    }
    x += bx - ax;
    y += b.y_m - a.y_m;
    cable = to.cable_m;
  }
  const Move move = move_of(order, 0.0);
  if (auto why = check_overlaps(move)) return why;
  const auto violation = floor_violation([&](double t) { return move_at(move, t); }, 0.0, move.duration_s,
                                         order.load_height_m);
  if (violation) return "the load does not clear the floor: " + violation->text();
  return std::nullopt;
}

std::optional<std::string> ControllerCore::check_leg(const MoveOrder& order, std::size_t index, double from_x_m,
                                                     double from_y_m, double from_cable_m) const {
  const MoveLeg& leg = order.legs[index];
  // A route names its legs; a plain job's messages are as they always were.
  const std::string prefix =
      order.legs.size() > 1 ? "leg " + std::to_string(index + 1) + " of " + std::to_string(order.legs.size()) + ": "
                            : std::string();
  const auto fail = [&](const std::string& text) { return std::optional<std::string>(prefix + text); };
  if (settings_.bridge && !leg.path) {
    return fail("the plan moves the trolley alone; this crane has a bridge: a move needs its path in the plane");
  }
  if (!settings_.bridge && leg.path) return fail("the plan is a move in the plane; this crane has no bridge");
  const plan::Trajectory& trajectory = leg.trajectory;
  const plan::Task& task = trajectory.task();
  const double d = task.direction();
  const plan::RampShape& a = trajectory.accel_ramp().shape();
  const plan::RampShape& b = trajectory.decel_ramp().shape();
  if (!(std::isfinite(trajectory.duration_s()) && trajectory.duration_s() >= 0.0)) {
    return fail("the plan's duration is " + num(trajectory.duration_s()) + " s");
  }
  if (task.travels() && !trajectory.tabulated() && (a.direction != d || b.direction != d)) {
    return fail("the plan's ramps do not travel in the direction of its target");
  }
  if (task.travels() && !trajectory.tabulated() &&
      (a.cable_from_m != task.pendulum(task.cable_start_m) || a.cable_to_m != task.pendulum(task.cable_travel_m) ||
       b.cable_from_m != task.pendulum(task.cable_end_m) || b.cable_to_m != task.pendulum(task.cable_travel_m))) {
    return fail("the plan's cable profile does not match its task");
  }
  if (order.pendulum_offset_m && task.travels() && !trajectory.tabulated() &&
      std::abs(task.pendulum_offset_m - *order.pendulum_offset_m) > 1e-9) {
    return fail("the plan is designed for a pendulum of the cable + " + num(task.pendulum_offset_m) +
                " m, the move's pendulum is the cable + " + num(*order.pendulum_offset_m) + " m");
  }
  // Where it starts: the first leg within start_tolerance_m of the crane, a later one within
  // kLegJoinM of where the legs before it end.
  const bool first = index == 0;
  const double tolerance_m = first ? settings_.start_tolerance_m : kLegJoinM;
  const std::string cable_is = first ? "the cable is " + num(from_cable_m) + " m"
                                     : "the leg before it ends with a " + num(from_cable_m) + " m cable";
  if (!leg.path) {
    if (std::abs(task.start_m - from_x_m) > tolerance_m) {
      return fail("the plan starts at " + num(task.start_m) + " m, " +
                  (first ? "the trolley is at " : "the legs before it end at ") + num(from_x_m) + " m");
    }
    if (std::abs(task.cable_start_m - from_cable_m) > tolerance_m) {
      return fail("the plan starts with a " + num(task.cable_start_m) + " m cable, " + cable_is);
    }
    const auto violations = plan::check_trajectory(trajectory, settings_.limits);
    if (!violations.empty()) {
      std::string text = "fails " + violations.front().name + ": " + violations.front().message;
      if (violations.size() > 1) text += " (and " + std::to_string(violations.size() - 1) + " more)";
      return fail(text);
    }
    return std::nullopt;
  }
  const plan::PathFrame& path = *leg.path;
  if (!(std::isfinite(path.x0_m) && std::isfinite(path.y0_m) &&
        std::abs(path.cos_psi * path.cos_psi + path.sin_psi * path.sin_psi - 1.0) <= 1e-9)) {
    return fail("the plan's path (" + num(path.x0_m) + ", " + num(path.y0_m) + ") m heading (" + num(path.cos_psi) +
                ", " + num(path.sin_psi) + ") is not a point and a unit direction");
  }
  if (std::abs(task.start_m) > plan::kPathRoundingM || task.target_m < task.start_m) {
    return fail("the plan along its path runs from s = " + num(task.start_m) + " m to " + num(task.target_m) +
                " m; it must start at 0 and run forwards");
  }
  const plan::PlanarSample start = path.map(trajectory.at(0.0));
  const plan::PlanarSample end = path.map(trajectory.at(trajectory.duration_s()));
  if (std::hypot(start.x_m - from_x_m, start.y_m - from_y_m) > tolerance_m) {
    return fail("the plan starts at " + position_text(start.x_m, start.y_m) + ", " +
                (first ? "the trolley and bridge are at " : "the legs before it end at ") +
                position_text(from_x_m, from_y_m));
  }
  if (std::abs(task.cable_start_m - from_cable_m) > tolerance_m) {
    return fail("the plan starts with a " + num(task.cable_start_m) + " m cable, " + cable_is);
  }
  // Both ends on the rail and the runway (then so is the straight path between them), named in the
  // plane; check_trajectory below checks the whole leg in the path's coordinate.
  const plan::CraneLimits& rail = settings_.limits;
  const plan::RunwayLimits& runway = settings_.bridge->runway;
  for (const plan::PlanarSample* p : {&start, &end}) {
    if (p->x_m < rail.rail_min_m - plan::kPathRoundingM || p->x_m > rail.rail_max_m + plan::kPathRoundingM) {
      return fail("the plan's path reaches x = " + num(p->x_m) + " m, beyond the rail [" + num(rail.rail_min_m) +
                  ", " + num(rail.rail_max_m) + "] m");
    }
    if (p->y_m < runway.runway_min_m - plan::kPathRoundingM || p->y_m > runway.runway_max_m + plan::kPathRoundingM) {
      return fail("the plan's path reaches y = " + num(p->y_m) + " m, beyond the runway [" + num(runway.runway_min_m) +
                  ", " + num(runway.runway_max_m) + "] m");
    }
  }
  const plan::CraneLimits along = path.limits_along(rail, runway);
  const auto violations = plan::check_trajectory(trajectory, along);
  if (!violations.empty()) {
    std::string text = "fails " + violations.front().name + " along its path: " + violations.front().message;
    if (violations.front().name == "speed_limit") {
      text += " (the path's speed limit: the trolley's " + num(rail.trolley_speed_max_mps) + " m/s and the bridge's " +
              num(runway.bridge_speed_max_mps) + " m/s)";
    }
    if (violations.size() > 1) text += " (and " + std::to_string(violations.size() - 1) + " more)";
    return fail(text);
  }
  return std::nullopt;
}

std::optional<std::string> ControllerCore::check_overlaps(const Move& move) const {
  // Where two legs or more run at once, their sum is what the crane does: each axis within its
  // speed limit, on the rail and the runway, the swing within the swing limit.
  const plan::CraneLimits& limits = settings_.limits;
  const auto running_at = [&](double t) {
    int n = 0;
    for (const Leg& leg : move.legs) n += leg.start_s <= t && t < leg.end_s();
    return n;
  };
  const double period = std::max(kCheckPeriodS, move.duration_s / kMaxCheckSamples);
  const long steps = std::lround(std::ceil(move.duration_s / period));
  for (long i = 0; i <= steps; ++i) {
    const double t = std::min(i * period, move.duration_s);
    if (running_at(t) < 2) continue;
    const Reference r = move_at(move, t);
    const std::string when = " at t = " + num(t) + " s, where legs overlap";
    if (std::abs(r.trolley.xd_mps) > limits.trolley_speed_max_mps * (1.0 + 1e-9)) {
      return "the trolley's speed " + num(r.trolley.xd_mps) + " m/s is beyond its limit " +
             num(limits.trolley_speed_max_mps) + " m/s" + when;
    }
    if (r.trolley.x_m < limits.rail_min_m - plan::kPathRoundingM || r.trolley.x_m > limits.rail_max_m + plan::kPathRoundingM) {
      return "the trolley at " + num(r.trolley.x_m) + " m is beyond the rail" + when;
    }
    double swing = std::abs(r.trolley.theta_rad);
    if (settings_.bridge) {
      const plan::RunwayLimits& runway = settings_.bridge->runway;
      if (std::abs(r.bridge.xd_mps) > runway.bridge_speed_max_mps * (1.0 + 1e-9)) {
        return "the bridge's speed " + num(r.bridge.xd_mps) + " m/s is beyond its limit " +
               num(runway.bridge_speed_max_mps) + " m/s" + when;
      }
      if (r.bridge.x_m < runway.runway_min_m - plan::kPathRoundingM ||
          r.bridge.x_m > runway.runway_max_m + plan::kPathRoundingM) {
        return "the bridge at " + num(r.bridge.x_m) + " m is beyond the runway" + when;
      }
      swing = sim::total_swing(r.trolley.theta_rad, r.bridge.theta_rad);
    }
    if (swing > limits.swing_limit_rad * (1.0 + 1e-9)) {
      return "the swing " + num(swing) + " rad is beyond the swing limit " + num(limits.swing_limit_rad) + " rad" + when;
    }
  }
  return std::nullopt;
}

std::optional<plan::ClearanceViolation> ControllerCore::floor_violation(const std::function<Reference(double)>& at,
                                                                        double from_s, double to_s,
                                                                        double load_height_m) const {
  if (settings_.floor.empty()) return std::nullopt;
  // Sampled every kCheckPeriodS (coarser for a very long move: check_clearance takes the load
  // anywhere between two samples at the lower of their heights, so a coarser sampling can only
  // refuse more).
  const double span = std::max(0.0, to_s - from_s);
  const double period = std::max(kCheckPeriodS, span / kMaxCheckSamples);
  const long steps = std::lround(std::ceil(span / period));
  std::vector<plan::PlanarSample> samples;
  samples.reserve(static_cast<std::size_t>(steps) + 1);
  for (long i = 0; i <= steps; ++i) {
    const double t = std::min(from_s + i * period, to_s);
    const Reference r = at(t);
    plan::PlanarSample p;
    p.time_s = t - from_s;
    p.x_m = r.trolley.x_m;
    p.xd_mps = r.trolley.xd_mps;
    p.xdd_mps2 = r.trolley.xdd_mps2;
    p.theta_x_rad = r.trolley.theta_rad;
    p.theta_xd_radps = r.trolley.thetad_radps;
    if (settings_.bridge) {
      p.y_m = r.bridge.x_m;
      p.yd_mps = r.bridge.xd_mps;
      p.ydd_mps2 = r.bridge.xdd_mps2;
      p.theta_y_rad = r.bridge.theta_rad;
      p.theta_yd_radps = r.bridge.thetad_radps;
    }
    p.swing_rad = sim::total_swing(p.theta_x_rad, p.theta_y_rad);
    p.cable_m = r.trolley.cable_m;
    p.cabled_mps = r.trolley.cabled_mps;
    p.cabledd_mps2 = r.trolley.cabledd_mps2;
    samples.push_back(p);
  }
  return plan::check_clearance(settings_.floor, samples, load_height_m);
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
  const Stop stop = plan_stop(crane_now_s_ - move_->start_s);
  std::string where = " (the plan's own deceleration)";
  if (stop.hold) {
    where = " where it is, at a corner of its route";
  } else if (stop.bridge_ramp) {
    where = " at " + position_text(stop.ramp->stop_position_m(), stop.bridge_ramp->stop_position_m()) +
            " (legs overlapping: each axis stops on its own)";
  } else if (stop.ramp && stop.path) {
    plan::TrajectorySample at_stop;
    at_stop.x_m = stop.ramp->stop_position_m();
    const plan::PlanarSample p = stop.path->map(at_stop);
    where = " at " + position_text(p.x_m + stop.offset_x_m, p.y_m + stop.offset_y_m) + " along the path";
  } else if (stop.ramp) {
    where = " at " + num(stop.ramp->stop_position_m() + stop.offset_x_m) + " m";
  } else if (move_->legs.size() > 1) {
    where = " (the running legs' own deceleration; no further leg starts)";
  }
  out.log.push_back({severity, "job '" + move_->job_id + "': " + why + ": swing-free stop, at rest in " +
                                   num(std::max(0.0, stop.end_s - crane_now_s_)) + " s" + where});
  stopping_job_ = move_->job_id;
  remember(move_->job_id);
  status_.move_duration_s = stop.end_s - stop.start_s;
  move_.reset();
  stop_ = stop;
  brake_.reset();
  set_mode(Mode::kStopping, out);
}

ControllerCore::Stop ControllerCore::plan_stop(double t) const {
  const Move& move = *move_;
  Stop stop;
  stop.start_s = crane_now_s_;
  // A stop ramp swings the pendulum: it is planned in pendulum lengths (the move's pendulum).
  stop.pendulum_offset_m = pd_.settings().model.pendulum_offset_m;
  // The plan itself as the stop: the legs started so far finish, no further one starts.
  Move tail = move;
  tail.legs.clear();
  tail.duration_s = 0.0;
  for (const Leg& leg : move.legs) {
    if (leg.start_s > t) continue;
    tail.legs.push_back(leg);
    tail.duration_s = std::max(tail.duration_s, leg.end_s());
  }
  Stop plan_tail = stop;
  plan_tail.end_s = move.start_s + tail.duration_s;
  plan_tail.plan_tail = std::move(tail);
  // A stop that leaves the plan is taken only when it clears the floor (a stop ramp may lower the
  // load short of where the plan lowers it).
  const auto clears = [&](const Stop& s) {
    return !floor_violation([&](double clock) { return stop_at(s, clock); }, s.start_s, s.end_s, move.load_height_m);
  };
  std::vector<std::size_t> running;
  for (std::size_t i = 0; i < move.legs.size(); ++i) {
    if (move.legs[i].start_s <= t && t < move.legs[i].end_s()) running.push_back(i);
  }
  if (mode_ != Mode::kTracking || running.empty()) {
    // Settling, or at a corner of a route (every leg started is over, the next not begun): at rest
    // there already, held where it is.
    if (mode_ != Mode::kTracking || move.legs.size() == 1) return plan_tail;
    Reference hold = move_at(move, t);
    hanging_still(hold.trolley);
    hanging_still(hold.bridge);
    stop.hold = hold;
    stop.end_s = crane_now_s_;
    return stop;
  }
  if (running.size() == 1) {
    // One leg runs: as a plain move, along its path, displaced by the legs before it.
    const Leg& leg = move.legs[running.front()];
    const plan::Trajectory& trajectory = leg.trajectory;
    const double tl = t - leg.start_s;
    if (tl >= trajectory.tf2_s()) return plan_tail;  // already decelerating
    // Accelerating or cruising: a swing-free stop ramp from the reference's state now.
    const plan::TrajectorySample r = trajectory.at(tl);
    plan::StopStart start;
    start.x_m = r.x_m;
    start.xd_mps = r.xd_mps;
    start.theta_rad = r.theta_rad;
    start.thetad_radps = r.thetad_radps;
    start.thetadd_radps2 = r.thetadd_radps2;
    start.cable_m = r.cable_m + stop.pendulum_offset_m;
    start.cabled_mps = r.cabled_mps;
    start.cabledd_mps2 = r.cabledd_mps2;
    // The limits in the leg's coordinate: the crane's on one axis, the path's on a path.
    const plan::CraneLimits limits = in_pendulum_lengths(leg.limits, stop.pendulum_offset_m);
    auto ramp = plan::StopRamp::plan(start, limits);
    const double d = trajectory.task().direction();
    if (!(ramp && d * (ramp->stop_position_m() - trajectory.task().target_m) <= 1e-9 &&
          ramp->stop_position_m() >= limits.rail_min_m && ramp->stop_position_m() <= limits.rail_max_m)) {
      return plan_tail;
    }
    stop.end_s = crane_now_s_ + ramp->duration_s();
    stop.ramp = std::move(ramp).value();
    stop.path = leg.path;
    // The ramp's reference is on the leg's own axes; the legs before it moved the trolley on from
    // the first leg's start (the offset move_at adds).
    const Reference base = on_axes(trajectory.at(tl), leg.path);
    const Reference sum = move_at(move, t);
    stop.offset_x_m = sum.trolley.x_m - base.trolley.x_m;
    stop.offset_y_m = sum.bridge.x_m - base.bridge.x_m;
    return clears(stop) ? stop : plan_tail;
  }
  // Legs overlap (a corner passed without stopping): a stop ramp on each axis from the superposed
  // reference, each axis with its own swing (small swings decouple: L·θ̈x + ẍ + g·θx = 0,
  // L·θ̈y + ÿ + g·θy = 0). It needs the hoist at rest (overlapping legs are at one travel cable);
  // otherwise, or when a ramp does not fit, the running legs finish.
  const Reference r = move_at(move, t);
  if (std::abs(r.trolley.cabled_mps) > 1e-9 || std::abs(r.trolley.cabledd_mps2) > 1e-9) return plan_tail;
  const auto fits = [](const Expected<plan::StopRamp>& ramp, const plan::CraneLimits& limits) {
    return ramp && (ramp->fit() == plan::StopFit::kStrict || ramp->fit() == plan::StopFit::kAtRest) &&
           ramp->stop_position_m() >= limits.rail_min_m && ramp->stop_position_m() <= limits.rail_max_m;
  };
  const plan::CraneLimits rail = in_pendulum_lengths(settings_.limits, stop.pendulum_offset_m);
  plan::StopStart x = plan::stop_start(r.trolley);
  x.cable_m += stop.pendulum_offset_m;
  auto trolley = plan::StopRamp::plan(x, rail);
  if (!fits(trolley, rail)) return plan_tail;
  stop.end_s = crane_now_s_ + trolley->duration_s();
  stop.ramp = std::move(trolley).value();
  if (settings_.bridge) {
    const plan::CraneLimits runway = runway_axis(rail, settings_.bridge->runway);
    plan::StopStart y = plan::stop_start(r.bridge);
    y.cable_m = x.cable_m;
    y.cabled_mps = x.cabled_mps;
    y.cabledd_mps2 = x.cabledd_mps2;
    auto bridge = plan::StopRamp::plan(y, runway);
    if (!fits(bridge, runway)) return plan_tail;
    stop.end_s = std::max(stop.end_s, crane_now_s_ + bridge->duration_s());
    stop.bridge_ramp = std::move(bridge).value();
  }
  return clears(stop) ? stop : plan_tail;
}

ControllerCore::Reference ControllerCore::stop_at(const Stop& stop, double clock) const {
  if (stop.hold) return *stop.hold;
  if (stop.plan_tail) return move_at(*stop.plan_tail, clock - stop.plan_tail->start_s);
  const double tau = clock - stop.start_s;
  if (stop.bridge_ramp) {
    Reference ref{stop.ramp->at(tau), stop.bridge_ramp->at(tau)};
    // One hoist: the trolley's ramp's (both keep the cable where it is).
    ref.trolley.cable_m -= stop.pendulum_offset_m;
    ref.bridge.cable_m = ref.trolley.cable_m;
    ref.bridge.cabled_mps = ref.trolley.cabled_mps;
    ref.bridge.cabledd_mps2 = ref.trolley.cabledd_mps2;
    return ref;
  }
  plan::TrajectorySample along = stop.ramp->at(tau);
  along.cable_m -= stop.pendulum_offset_m;
  Reference ref = on_axes(along, stop.path);
  ref.trolley.x_m += stop.offset_x_m;
  ref.bridge.x_m += stop.offset_y_m;
  return ref;
}

void ControllerCore::begin_brake(const Measurement* m, bool latch, const std::string& why, Severity severity,
                                 StepOutput& out) {
  std::string job = stopping_job_;
  if (move_) job = move_->job_id;
  if (!job.empty()) remember(job);
  stopping_job_ = job;
  Brake brake;
  brake.start_s = crane_now_s_;
  brake.trolley.decel_mps2 = settings_.emergency_decel_mps2;
  if (settings_.bridge)
    brake.bridge = BrakeAxis{hold_bridge_.at_m, 0.0, settings_.bridge->emergency_decel_mps2};
  if (m) {
    brake.trolley.x0_m = m->x_m;
    brake.trolley.v0_mps = m->xd_mps;
    brake.cable_m = m->cable_m;
    if (brake.bridge) {
      brake.bridge->x0_m = m->y_m;
      brake.bridge->v0_mps = m->yd_mps;
    }
  } else {
    brake.trolley.x0_m = hold_trolley_.at_m;
    brake.cable_m = fault_cable_m_;
  }
  const std::string bridge_text = brake.bridge ? ", the bridge at " + num(brake.bridge->decel_mps2) +
                                                     " m/s² from " + num(brake.bridge->v0_mps) + " m/s"
                                               : std::string();
  out.log.push_back({severity, why + (job.empty() ? std::string() : " (job '" + job + "')") +
                                   ": braking at " + num(brake.trolley.decel_mps2) + " m/s² from " +
                                   num(brake.trolley.v0_mps) + " m/s" + bridge_text + ", hoist held" +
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

double ControllerCore::BrakeAxis::end_s(double start_s) const {
  return start_s + std::abs(v0_mps) / decel_mps2;
}

plan::TrajectorySample ControllerCore::BrakeAxis::at(double start_s, double clock, double cable_m) const {
  // Constant deceleration from the measured speed to rest, then hold.
  const double end = end_s(start_s);
  const double t = std::clamp(clock - start_s, 0.0, end - start_s);
  const double sign = v0_mps > 0.0 ? 1.0 : (v0_mps < 0.0 ? -1.0 : 0.0);
  plan::TrajectorySample s;
  s.time_s = clock - start_s;
  s.x_m = x0_m + v0_mps * t - 0.5 * sign * decel_mps2 * t * t;
  s.xd_mps = v0_mps - sign * decel_mps2 * t;
  s.xdd_mps2 = clock < end ? -sign * decel_mps2 : 0.0;
  s.cable_m = cable_m;
  return s;
}

double ControllerCore::Brake::end_s() const {
  const double trolley_end = trolley.end_s(start_s);
  return bridge ? std::max(trolley_end, bridge->end_s(start_s)) : trolley_end;
}

ControllerCore::Reference ControllerCore::Brake::at(double clock) const {
  Reference ref;
  ref.trolley = trolley.at(start_s, clock, cable_m);
  if (bridge) ref.bridge = bridge->at(start_s, clock, cable_m);
  return ref;
}

void ControllerCore::enter_fault(StepOutput& out) {
  std::string line = "telemetry stale for " + num(settings_.telemetry_timeout_s) + " s: fault, zero trolley force";
  fault_cable_m_ = hold_cable_m_;
  if (move_) fault_cable_m_ = move_at(*move_, crane_now_s_ - move_->start_s).trolley.cable_m;
  if (stop_) fault_cable_m_ = stop_at(*stop_, crane_now_s_).trolley.cable_m;
  if (brake_) fault_cable_m_ = brake_->cable_m;
  std::string job = move_ ? move_->job_id : stopping_job_;
  if (!job.empty()) {
    line += ", job '" + job + "' abandoned";
    remember(job);
    stopping_job_ = job;
    end_move(MoveEnd::kAbandoned, last_x_m_, last_y_m_, out);
  }
  out.log.push_back({Severity::kWarn, line});
  move_.reset();
  stop_.reset();
  brake_.reset();
  stopping_job_.clear();
  set_mode(Mode::kFault, out);
}

void ControllerCore::end_move(MoveEnd end, double x_m, double y_m, StepOutput& out) {
  const std::string job = move_ ? move_->job_id : (stopping_job_.empty() ? status_.job_id : stopping_job_);
  // An abandoned move (telemetry lost mid-move) is trouble; a completed or stopped one is not.
  const Severity severity = end == MoveEnd::kAbandoned ? Severity::kWarn : Severity::kInfo;
  out.log.push_back({severity, "job '" + job + "': move " + to_string(end) + " at " +
                                   position_text(x_m, y_m) + " (max swing " + num(status_.max_swing_rad) +
                                   " rad, residual " + num(status_.residual_swing_rad) + " rad)"});
  status_.last_job_id = job;
  status_.last_job_end = end;
  status_.last_job_end_position_m = x_m;
  status_.last_job_end_position_y_m = y_m;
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

void ControllerCore::reset_hold(double x_m, double y_m, double cable_m) {
  hold_trolley_ = {x_m, x_m, 0.0};
  hold_bridge_ = {y_m, y_m, 0.0};
  hold_cable_m_ = cable_m;
  hold_ref_clock_s_ = -1.0;
}

void ControllerCore::correct_for_swing(Reference& ref, const Measurement& m, double clock) {
  const SwingFeedback& fb = settings_.pd.swing;
  if (!settings_.pd.swing_feedback()) return;
  const double dt = swing_clock_s_ < 0.0 ? 0.0 : std::clamp(clock - swing_clock_s_, 0.0, 0.01);
  swing_clock_s_ = clock;
  const sim::CraneParams& model = pd_.settings().model;
  const double length = pendulum_length_m(model, m.cable_m);
  const double c = 2.0 * fb.damping_ratio * std::sqrt(model.gravity_mps2 * length);
  // Each axis corrects for the swing in its own plane (θx the trolley, θy the bridge).
  correct_axis(ref.trolley, swing_trolley_, m.thetad_radps, c, dt, settings_.limits.trolley_speed_max_mps);
  if (settings_.bridge) {
    correct_axis(ref.bridge, swing_bridge_, m.theta_yd_radps, c, dt,
                 settings_.bridge->runway.bridge_speed_max_mps);
  }
}

void ControllerCore::correct_axis(plan::TrajectorySample& ref, SwingCorrection& correction,
                                  double swing_rate_radps, double c, double dt, double vmax) const {
  const SwingFeedback& fb = settings_.pd.swing;
  const double w = fb.return_radps;
  double damping = c * (swing_rate_radps - ref.thetad_radps);
  // At swing_max_offset_m from the plan the correction stops reaching further out and only
  // returns (smoothly: a hard stop there would itself jerk the trolley and swing the load).
  if (std::abs(correction.x_m) >= fb.max_offset_m && damping * correction.x_m > 0.0) damping = 0.0;
  const double a = std::clamp(damping - w * w * correction.x_m - 2.0 * w * correction.v_mps,
                              -fb.max_accel_mps2, fb.max_accel_mps2);
  // The corrected reference never asks for more than the axis's speed limit (the plan may cruise
  // at it): the correction saturates there and does not wind up.
  const double v = std::clamp(correction.v_mps + a * dt, -vmax - ref.xd_mps, vmax - ref.xd_mps);
  const double applied = dt > 0.0 ? (v - correction.v_mps) / dt : 0.0;
  correction.v_mps = v;
  correction.x_m += correction.v_mps * dt;
  ref.x_m += correction.x_m;
  ref.xd_mps += correction.v_mps;
  ref.xdd_mps2 += dt > 0.0 ? applied : a;
}

double ControllerCore::swing_return_bound_s() const {
  return settings_.pd.swing_feedback() ? kSwingReturnPeriods / settings_.pd.swing.return_radps : 0.0;
}

bool ControllerCore::swing_returned() const {
  const auto returned = [](const SwingCorrection& s) {
    return std::abs(s.x_m) <= kSwingReturnedM && std::abs(s.v_mps) <= kSwingReturnedM;
  };
  return returned(swing_trolley_) && (!settings_.bridge || returned(swing_bridge_));
}

bool ControllerCore::hold_settled(const Measurement& m) const {
  // The swing the hold has yet to damp, as the payload's horizontal excursion L·A: damping it
  // moves the trolley by about as much.
  const sim::CraneParams& model = pd_.settings().model;
  const double length = pendulum_length_m(model, m.cable_m);
  const double omega = std::sqrt(model.gravity_mps2 / length);
  if (!settings_.bridge) {
    const double amplitude_rad = std::hypot(m.theta_rad, m.thetad_radps / omega);
    return length * amplitude_rad <= 0.5 * settings_.start_tolerance_m &&
           std::abs(hold_trolley_.ref_m - hold_trolley_.at_m) <= 0.25 * settings_.start_tolerance_m &&
           std::abs(hold_trolley_.ref_v_mps) < settings_.rest_speed_mps;
  }
  // Both planes: the excursion, the distance from the hold point and the speed in the plane.
  const double amplitude_rad = std::hypot(std::hypot(m.theta_rad, m.thetad_radps / omega),
                                          std::hypot(m.theta_y_rad, m.theta_yd_radps / omega));
  return length * amplitude_rad <= 0.5 * settings_.start_tolerance_m &&
         std::hypot(hold_trolley_.ref_m - hold_trolley_.at_m, hold_bridge_.ref_m - hold_bridge_.at_m) <=
             0.25 * settings_.start_tolerance_m &&
         std::hypot(hold_trolley_.ref_v_mps, hold_bridge_.ref_v_mps) < settings_.rest_speed_mps;
}

ControllerCore::Reference ControllerCore::hold_reference(const Measurement& m, double clock) {
  const double dt = hold_ref_clock_s_ < 0.0 ? 0.0 : std::clamp(clock - hold_ref_clock_s_, 0.0, 0.01);
  hold_ref_clock_s_ = clock;
  const double cable_m = std::max(m.cable_m, 0.05);
  const double c = 2.0 * kHoldDampingRatio * std::sqrt(settings_.pd.model.gravity_mps2 * cable_m);
  const plan::CraneLimits& limits = settings_.limits;
  Reference ref;
  ref.trolley = hold_axis(hold_trolley_, m.thetad_radps, c, dt, limits.rail_min_m, limits.rail_max_m);
  if (settings_.bridge) {
    const plan::RunwayLimits& runway = settings_.bridge->runway;
    ref.bridge = hold_axis(hold_bridge_, m.theta_yd_radps, c, dt, runway.runway_min_m, runway.runway_max_m);
  }
  return ref;
}

plan::TrajectorySample ControllerCore::hold_axis(AxisHold& hold, double swing_rate_radps, double c, double dt,
                                                 double min_m, double max_m) const {
  const double w = kHoldReturnRadps;
  const double a =
      std::clamp(c * swing_rate_radps - w * w * (hold.ref_m - hold.at_m) - 2.0 * w * hold.ref_v_mps,
                 -kHoldAccelMaxMps2, kHoldAccelMaxMps2);
  hold.ref_v_mps += a * dt;
  hold.ref_m += hold.ref_v_mps * dt;
  if (hold.ref_m < min_m || hold.ref_m > max_m) {
    hold.ref_m = std::clamp(hold.ref_m, min_m, max_m);
    hold.ref_v_mps = 0.0;  // at the end of the rail: damp from the other side only
  }
  plan::TrajectorySample ref;
  ref.x_m = hold.ref_m;
  ref.xd_mps = hold.ref_v_mps;
  ref.xdd_mps2 = a;
  ref.cable_m = hold_cable_m_;
  return ref;
}

}  // namespace crane::control
