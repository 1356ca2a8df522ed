#pragma once
// The controller of one crane, free of DDS: a state machine stepped once per control tick.
//
// In:  step(now, measurement): the newest measurement of the crane (its telemetry, with the
//      local time it arrived), once per control period; now is this process's monotonic clock [s].
//      Commands between ticks: execute(order), cancel(job), emergency_stop(), reset(),
//      shutdown(), heard_supervisor(now), supervisor_lists(listed, heard): the supervising
//      dispatcher's emergency-stop latch of this crane, a second path to the brake. They take
//      effect at the next step, so within one control period of their arrival.
// Out: step() returns the actuator command for this tick (trolley force, bridge force on a crane
//      with a bridge, hoist set-point, brake)
//      and the statuses to publish now (one per state change, in order), and the lines for the
//      service log, each with its severity (warn: a fault, a loss, a refusal, an emergency stop);
//      status() is the current report at any time.
// Each step, in order: the newest measurement (fresh or not), fault detection, the commands
// received since the last step, supervision, the soft limits on the measured trolley, the
// reference for the mode, the command.
//
// Modes (what the crane does):
//   Idle           holds the trolley where the last move ended and damps any swing (below)
//   Tracking       follows the plan of the running job (PD, optional feedforward, optional
//                  swing feedback: see "Swing feedback" below)
//   Settling       planned move over, holds the target for settle_s (with swing feedback, until
//                  its correction is back within 1 mm of the target, at most 6/ω_r longer);
//                  then Done -> Idle
//   Stopping       a cancel (or shutdown, or loss of supervision under policy "stop"): a
//                  swing-free stop ramp from the reference's current speed, swing angle and its
//                  first two derivatives (plan::StopRamp), or the plan's own deceleration when it
//                  is already decelerating (a route: see "A route" below); then Stopped -> Idle
//                  once the trolley is at rest
//   EmergencyStop  latched: braking at emergency_decel_mps2 from the measured speed, the hoist
//                  held, then holding the trolley at rest; overrides every other mode (tracking,
//                  settling, a stop ramp, fault, supervision loss, a plan just arrived); left only
//                  by reset() once the trolley is at rest; plans are refused while latched
//   Fault          telemetry stale (telemetry_timeout_s) or not finite: zero trolley force, hoist
//                  held, the move abandoned; Idle again when telemetry returns (an emergency stop
//                  during a fault commands the holding brake instead: there is no feedback to
//                  brake with)
//
// A plan is executed only after the core has checked it against this crane's limits
// (plan::check_trajectory: rail, Vmax, cable range, hoist speed, swing limit, the sign and
// boundary conditions) and found that it starts where the trolley and the cable are, and, when
// settings.floor names blocked regions, that the load clears them: the whole move's reference
// (every leg, superposed, with its planned swing) sampled every 10 ms as plan::PlanarSample and
// checked by plan::check_clearance with the order's load_height_m (a load closer to a region's top
// than floor.clearance_m is refused, the text naming the region: ClearanceViolation::text()). A
// refused plan leaves the mode as it was and is reported (refusals, refused_job_id, refusal_*,
// code "plan_rejected_by_controller").
// Soft limits: whatever the reference, the commanded reference stays on the rail and within
// Vmax·(1 + speed_margin); a measured trolley beyond the rail by rail_margin_m or faster than
// that bound during a move triggers a protective stop (braking as for an emergency stop, not
// latched), and the move ends stopped.
//
// Idle hold with swing damping: the reference trolley acceleration is
// c·θ̇ − ω²·(x_ref − x_hold) − 2ω·ẋ_ref with c = 2ζ·√(g·L): with L·θ̈ + ẍ + g·θ = 0 (small swing,
// fixed cable) that is θ̈ + (c/L)·θ̇ + (g/L)·θ = 0, a swing dying out with damping ratio ζ, while
// the reference drifts back to the hold point at the much slower ω, within the rail.
//
// Swing feedback (mode pd-ff-swing; settings.pd.swing): while tracking, settling and stopping, the
// same idea acts on the swing error e = θ − θ_ref (the plan's θ is what the model predicts): the
// reference gains a correction δx with δẍ = c·ė − ω_r²·δx − 2ω_r·δẋ, c = 2ζ·√(g·L) for the
// model's pendulum length L at the measured cable. With the trolley following its reference,
// L·ë + c·ė + g·e = 0: the swing the model did not predict (a wrong length, mass or friction, a
// swing present at the start) dies out with damping ratio ζ at every cable length, and δx returns
// to the plan at ω_r. When the settle window ends the idle hold takes the correction over.
//
// A crane with a bridge (settings.bridge): the bridge travels along the runway (y) carrying the
// trolley (x) and the hoist; the payload swings in two planes (Measurement: θx = theta_rad, θy).
// Without settings.bridge every figure is the one-axis crane's above. With it:
//   - a move is an order with a path (MoveOrder::path): its trajectory is the plan along the
//     straight path (s from 0 to D, θ the total swing φ), mapped to both axes each tick
//     (plan::PathFrame::map; θ̈x, θ̈y from the 3-D swing equations). An order without a path is
//     refused, and so is an order with a path on a crane without a bridge. The check is
//     check_trajectory's in the path's coordinate (PathFrame::limits_along: s within the range
//     on the rail and the runway, the path's speed limit V = min(Vx/|cos ψ|, Vy/|sin ψ|), the
//     swing limit on φ, the cable range and the hoist speed), plus both ends of the path on the
//     rail and the runway, and a start within start_tolerance_m (a distance in the plane) of the
//     trolley and bridge and of the cable;
//   - the law is PlanarPdController (pd_controller.h): PD on each axis, the bridge's gains the
//     trolley's scaled by (M_y + m)/(M_x + m) from the model's masses (m the job's load when it
//     names one) so that both axes have the same closed-loop dynamics, and the 3-D model's
//     feedforward per axis (sim::travel_friction / runway_friction, the cable tension of the
//     reference);
//   - swing feedback and the idle hold act per axis, as above: θx's error (or rate) corrects the
//     trolley's reference, θy's the bridge's (for small swing the two planes decouple:
//     L·θ̈x + ẍ + g·θx = 0, L·θ̈y + ÿ + g·θy = 0);
//   - a cancel stops along the path (plan::StopRamp on the path's reference, against the path's
//     limits, or the plan's own deceleration), mapped to both axes; an emergency or protective
//     stop brakes each axis from its measured speed (the trolley at emergency_decel_mps2, the
//     bridge at bridge->emergency_decel_mps2), the hoist held; the holding brake holds both;
//   - soft limits on both axes: the runway as the rail (rail_margin_m beyond its ends), each
//     axis's speed bound Vmax·(1 + speed_margin);
//   - "at rest" is both axes below rest_speed_mps; the status's tracking error is the distance in
//     the plane from the reference, its swings the total swing φ = acos(cos θx·cos θy).
//
// A route (MoveOrder::legs, plan/route.h): a move of several straight legs, each a plan from rest
// to rest (along x on a one-axis crane, along its own path on a crane with a bridge), leg i
// starting start_s after the start of the move (the first at 0; a plain job is one leg at 0).
//   - the reference at move time t is the legs superposed: where the first leg starts, plus each
//     started leg's displacement so far (a finished leg its whole displacement); the speeds,
//     accelerations and swing (θx, θy and their rates, per axis) summed over the running legs;
//     the cable that of the latest leg started (overlapping legs are at one travel cable where
//     they overlap). With the legs one after the other (a stop at every corner) that is the
//     running leg's own sample, and a move of one leg is exactly that leg. The move ends when its
//     latest leg ends (Status::move_duration_s); then settling and Done as for one leg;
//   - the check: every leg as a plain move (its limits, its path's ends on the rail and the
//     runway); the first leg starts at 0 where the crane is (start_tolerance_m), each later one
//     no earlier than the one before it, within 1 mm of where the legs before it end and of the
//     cable the leg before it ends with; where legs overlap, the superposed reference (every
//     10 ms) keeps each axis's speed limit, the rail and the runway and the swing limit; then the
//     floor, over the whole move. A refusal of a leg names it ("leg 2 of 3: ...");
//   - a cancel: one leg running, that leg's stop as for a plain move (its StopRamp along its
//     path, or its own deceleration), displaced by the legs before it, and no further leg starts;
//     at a corner (no leg running, the next not begun) the crane is held where it is, and the
//     stop is complete (Stopped) as soon as it is at rest; legs overlapping (a corner passed
//     without stopping), a StopRamp on each axis from the superposed reference, each with its own
//     swing (small swings decouple per axis), the hoist at rest (the legs' travel cable); where
//     that ramp does not fit strictly, or the hoist moves, the running legs finish (their own
//     deceleration) and no further leg starts. A stop that leaves the plan (a ramp) is taken only
//     when it clears the floor, else the plan's own deceleration is the stop. An emergency or
//     protective stop brakes each axis as for a plain move.
//
// The move's pendulum (MoveOrder::pendulum_offset_m: the empty hook's, or the load's): the cable
// plus that offset replaces the model's pendulum_offset_m for the move and the idle hold after it,
// until the next order: in the feedforward, the swing feedback's c, the idle hold's check that the
// swing is damped, and a cancel's stop ramp (planned in pendulum lengths, as the plan's ramps are).
// A plan of ramps must be designed for that pendulum (its task's pendulum_offset_m), or it is
// refused. The idle hold's own damping coefficient uses the cable (as before).

#include <algorithm>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "crane/control/pd_controller.h"
#include "crane/model/crane_states.h"
#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/stop_ramp.h"
#include "crane/plan/task.h"
#include "crane/plan/trajectory.h"
#include "crane/sim/crane_dynamics_3d.h"
#include "crane/util/severity.h"

namespace crane::control {

/// The crane's measured state (its telemetry), SI.
struct Measurement {
  double crane_time_s = 0.0;  ///< the crane's own clock
  double x_m = 0.0, xd_mps = 0.0;
  double cable_m = 1.0, cabled_mps = 0.0;
  double theta_rad = 0.0, thetad_radps = 0.0;
  bool braked = false;
  int end_stop = 0;           ///< +1 / −1: at a rail limit switch
  double received_s = 0.0;    ///< local monotonic time the sample arrived
  // A crane with a bridge (zero on a one-axis crane): the bridge along the runway, the swing out
  // of the trolley's plane (Lee's θy; theta_rad is then θx), the runway's limit switches.
  double y_m = 0.0, yd_mps = 0.0;
  double theta_y_rad = 0.0, theta_yd_radps = 0.0;
  int end_stop_y = 0;
};

/// One straight leg of a move (a route: plan/route.h's RouteLeg): a plan from rest to rest.
struct MoveLeg {
  plan::Trajectory trajectory;          ///< along x (a one-axis crane) or along `path`
  /// A crane with a bridge: the leg's straight path in the plane; `trajectory` is then the plan
  /// along it (its x is the path coordinate s, from 0 to the path's length; its θ the swing φ in
  /// the path's vertical plane). None: a leg of the trolley alone (a one-axis crane).
  std::optional<plan::PathFrame> path;
  double start_s = 0.0;                 ///< when the leg starts, from the start of the move [s]
};

/// A plan handed over for execution: the trajectories rebuilt from the plan's parameters, one per
/// leg (a plain job is one leg at 0; a route several, one after the other or overlapping).
struct MoveOrder {
  /// One leg at 0: a plain job.
  MoveOrder(std::string job_id, plan::Trajectory trajectory, double payload_mass_kg = 0.0,
            std::optional<plan::PathFrame> path = std::nullopt)
      : job_id(std::move(job_id)), payload_mass_kg(payload_mass_kg) {
    legs.push_back(MoveLeg{std::move(trajectory), path, 0.0});
  }
  /// A route: its legs in the order they start (the first at 0).
  MoveOrder(std::string job_id, std::vector<MoveLeg> legs, double payload_mass_kg = 0.0)
      : job_id(std::move(job_id)), legs(std::move(legs)), payload_mass_kg(payload_mass_kg) {}
  std::string job_id;
  std::vector<MoveLeg> legs;
  /// The load [kg] the feedforward assumes for this move and after it (the load is still on the
  /// hook); 0 = the model's payload.
  double payload_mass_kg = 0.0;
  /// The move's pendulum is the cable plus this [m] (the empty hook's, or the load's); none: the
  /// model's pendulum_offset_m. It replaces the model's for this move and the idle hold after it,
  /// until the next order: in the feedforward, the swing feedback and wherever the model's
  /// pendulum is used. A plan of ramps must then be designed for it (its task's pendulum_offset_m).
  std::optional<double> pendulum_offset_m;
  /// From the hook to the load's lowest point [m], for the floor check (plan/floor.h).
  double load_height_m = 0.0;
  /// When the latest leg ends, from the start of the move [s] (0 without legs).
  double duration_s() const {
    double end = 0.0;
    for (const MoveLeg& leg : legs) end = std::max(end, leg.start_s + leg.trajectory.duration_s());
    return end;
  }
};

/// The bridge axis of a crane that has one (ControllerCoreSettings::bridge).
struct BridgeAxisSettings {
  plan::RunwayLimits runway;           ///< range and speed limit of the bridge
  sim::BridgeParams model;             ///< what the feedforward believes moves along y
  double emergency_decel_mps2 = 1.0;   ///< bridge deceleration of an emergency stop
};

enum class Mode { kIdle, kTracking, kSettling, kStopping, kEmergencyStop, kFault };
/// What a status reports: the modes, plus the one-sample transitions Done and Stopped
/// (crane/model/crane_states.h; crane::to_string names them).
using Reported = ControllerState;
using crane::MoveEnd;
using crane::to_string;  // control::to_string(Reported) as before (cranectl's JSON)

struct ControllerCoreSettings {
  ControllerSettings pd;                ///< gains, feedforward, the model it assumes
  plan::CraneLimits limits;             ///< this crane's limits (rail, Vmax, cable, hoist, swing)
  double rate_hz = 1000.0;              ///< control rate (for the one-period bounds)
  double settle_s = 3.0;                ///< held at the target after the planned end
  double telemetry_timeout_s = 0.1;     ///< older telemetry is stale: fault
  double supervision_timeout_s = 1.0;   ///< no supervisor heard this long: supervision lost
  bool finish_on_supervision_loss = true;  ///< false: stop swing-free
  double emergency_decel_mps2 = 1.0;    ///< trolley deceleration of an emergency stop
  double start_tolerance_m = 0.02;      ///< a plan must start this close to the trolley and cable
  double speed_margin = 0.1;            ///< soft speed limit Vmax·(1 + margin)
  double rail_margin_m = 0.01;          ///< soft rail limit: this far beyond the rail stops the crane
  double rest_speed_mps = 0.005;        ///< trolley at rest below this speed
  double stop_hold_s = 0.5;             ///< held after a stop ramp before the stop is complete
  double order_wait_s = 5.0;            ///< a plan waits this long for the first telemetry
  double payload_max_kg = 1e6;          ///< the crane's rated load: a heavier order is refused
  std::size_t remembered_jobs = 1024;   ///< job ids kept to refuse a repeat
  /// The bridge (none: a one-axis crane, every figure as before).
  std::optional<BridgeAxisSettings> bridge;
  /// What stands on the floor (plant file): a plan whose load comes closer to a region than the
  /// clearance is refused. Empty (the default): no floor check.
  plan::Floor floor;
};

/// The actuator command of one tick.
struct Command {
  double force_n = 0.0;                                        ///< trolley force
  double cable_m = 1.0, cabled_mps = 0.0, cabledd_mps2 = 0.0;  ///< hoist set-point
  bool brake = false;                                          ///< holding brake on (both axes)
  double bridge_force_n = 0.0;                                 ///< bridge force (0 without one)
};

struct Status {
  Reported state = Reported::kIdle;
  std::string job_id;                 ///< job of the running (or stopping) move, "" when none
  double move_time_s = 0.0, move_duration_s = 0.0;
  /// Reference − measured trolley position [m] (a crane with a bridge: the distance in the plane
  /// between the two, ≥ 0), and its largest magnitude during the move.
  double tracking_error_m = 0.0, max_tracking_error_m = 0.0;
  bool supervised = false;
  /// Largest |θ| of the move, and after its planned end [rad] (with a bridge: the total swing φ).
  double max_swing_rad = 0.0, residual_swing_rad = 0.0;
  std::string last_job_id;
  MoveEnd last_job_end = MoveEnd::kNone;
  double last_job_end_position_m = 0.0;    ///< the trolley's x where the last job ended
  double last_job_end_position_y_m = 0.0;  ///< the bridge's y there (0 without a bridge)
  /// Nothing moves: the trolley (and the bridge, on a crane with one) at rest, idle with no swing
  /// left to damp, or held by a latched emergency stop.
  bool trolley_at_rest = false;
  std::uint32_t refusals = 0;
  std::string refused_job_id, refusal_code, refusal_text;
};

/// A line for the service log, with how serious it is (chosen where the line is written).
struct LogEntry {
  Severity severity = Severity::kInfo;
  std::string text;
};

struct StepOutput {
  std::optional<Command> command;  ///< nothing before the first measurement
  std::vector<Status> reports;     ///< statuses to publish now, in order (state changes)
  std::vector<LogEntry> log;       ///< lines for the service log, in order
};

class ControllerCore {
 public:
  explicit ControllerCore(const ControllerCoreSettings& settings);

  void execute(MoveOrder order);
  void cancel(const std::string& job_id);  ///< "" = whatever runs
  void emergency_stop();
  void reset();
  /// The newest heartbeat of the live supervising dispatcher, heard at `heard_s` (this process's
  /// monotonic clock), lists this crane as emergency-stopped (`listed`) or not. A listing latches
  /// the emergency stop as a stop command does, so an emergency stop the controller missed still
  /// reaches it within one heartbeat period; except a listing that may predate a reset this
  /// controller accepted: one heard within kResetGraceS of the release, before any heartbeat
  /// after the release has not listed the crane. A heartbeat never releases the latch. Calls
  /// with an `heard_s` already seen are ignored (the node passes the newest heartbeat every tick).
  void supervisor_lists(bool listed, double heard_s);
  /// After a release, a listing this long (the dispatcher still latched: it refused the reset or
  /// never read it) latches again [s].
  static constexpr double kResetGraceS = 1.0;
  void shutdown();                       ///< stop a running move swing-free; refuse new ones
  void heard_supervisor(double now);

  StepOutput step(double now, const std::optional<Measurement>& latest);

  const Status& status() const { return status_; }
  Mode mode() const { return mode_; }
  bool busy() const { return mode_ == Mode::kTracking || mode_ == Mode::kSettling || mode_ == Mode::kStopping; }
  /// Shutdown may complete: nothing moves under this controller's command.
  bool quiescent() const;

 private:
  /// The reference of one tick, one sample per travel axis: the trolley's (x; θ is θx, the whole
  /// reference of a one-axis crane) and the bridge's in the same fields (x_m is y, θ is θy;
  /// unused without a bridge). Both carry the hoist set-point.
  struct Reference {
    plan::TrajectorySample trolley, bridge;
  };
  /// One leg of the running move, with what the core derives from it once.
  struct Leg {
    plan::Trajectory trajectory;          ///< along x, or along the path
    std::optional<plan::PathFrame> path;  ///< a crane with a bridge: the leg's path
    double start_s = 0.0;                 ///< from the start of the move
    plan::CraneLimits limits;             ///< the crane's limits in the trajectory's coordinate
    double from_x_m = 0.0, from_y_m = 0.0;  ///< where the leg starts (the trolley, the bridge)
    double to_x_m = 0.0, to_y_m = 0.0;      ///< where it ends
    double end_s() const { return start_s + trajectory.duration_s(); }
  };
  struct Move {
    std::string job_id;
    std::vector<Leg> legs;                ///< in the order they start; the first at 0
    double start_s = 0.0;                 ///< crane clock at t = 0
    double duration_s = 0.0;              ///< the latest leg's end
    double load_height_m = 0.0;           ///< the order's, for the floor check of a stop
  };
  /// The reference of a stop: a StopRamp along the running leg (displaced by the legs before
  /// it), a StopRamp per axis (legs overlapping), the tail of the move's own plan (the running
  /// legs finish, no further leg starts), or a hold where the reference is (at a corner).
  struct Stop {
    double start_s = 0.0;       ///< crane clock when it began
    std::optional<plan::StopRamp> ramp;
    std::optional<plan::PathFrame> path;  ///< the path `ramp` runs along (a crane with a bridge)
    double offset_x_m = 0.0, offset_y_m = 0.0;  ///< added to `ramp`'s reference on the axes
    std::optional<plan::StopRamp> bridge_ramp;  ///< per axis: `ramp` the trolley's x, this the bridge's y
    /// The ramps' cable is the pendulum: the hoist's set-point is theirs less this [m].
    double pendulum_offset_m = 0.0;
    std::optional<Move> plan_tail;  ///< the plan itself is the stop (already decelerating)
    std::optional<Reference> hold;  ///< at a corner: held at rest where it is
    double end_s = 0.0;         ///< crane clock the reference is at rest
  };
  /// One axis braking at constant deceleration from its measured speed, then held.
  struct BrakeAxis {
    double x0_m = 0.0, v0_mps = 0.0, decel_mps2 = 1.0;
    plan::TrajectorySample at(double start_s, double clock, double cable_m) const;
    double end_s(double start_s) const;
  };
  /// The braking reference of an emergency (or protective) stop: the trolley, and the bridge on a
  /// crane with one.
  struct Brake {
    double start_s = 0.0, cable_m = 1.0;
    BrakeAxis trolley;
    std::optional<BrakeAxis> bridge;
    Reference at(double clock) const;
    double end_s() const;  ///< both axes at rest
  };
  /// The idle hold of one axis: its hold point and its reference (see the header).
  struct AxisHold {
    double at_m = 0.0, ref_m = 0.0, ref_v_mps = 0.0;
  };
  /// The swing feedback's correction of one axis's reference (δx, δẋ).
  struct SwingCorrection {
    double x_m = 0.0, v_mps = 0.0;
  };

  // The steps of step(), in order.
  /// The newest measurement when it is finite and fresh, else nullptr; advances the crane clock.
  const Measurement* fresh_measurement(double now, const std::optional<Measurement>& latest);
  /// Telemetry stale: fault (the move abandoned); telemetry back: idle again.
  void detect_fault(const Measurement* m, bool on_time, StepOutput& out);
  void process_commands(const Measurement* m, StepOutput& out);
  /// The supervisor heard or lost (on loss under policy "stop", a swing-free stop).
  void supervise(double now, bool on_time, StepOutput& out);
  /// A measured trolley beyond the rail or too fast during a move: a protective stop.
  void check_soft_limits(const Measurement* m, StepOutput& out);
  /// The reference of this tick for the mode, with swing feedback, within the soft limits.
  Reference reference(const Measurement* m, double clock, StepOutput& out);
  /// The actuator command of this tick (nothing before the first fresh measurement).
  std::optional<Command> command(const Reference& ref, const Measurement* m);

  /// Tracking and settling: the plan's reference (after its end the target at rest); ends the
  /// move (Done, then Idle) when the settle window is over.
  Reference move_reference(const Measurement* m, double clock, StepOutput& out);
  /// Stopping and emergency stop: the stop ramp's or the brake's reference (`ref` kept when there
  /// is neither); at rest, Stopped then Idle, or the emergency stop held.
  void stop_reference(Reference& ref, const Measurement* m, double clock, StepOutput& out);
  /// A sample along the move's coordinate on the axes: itself on a one-axis crane, mapped from the
  /// path on a crane with a bridge.
  Reference on_axes(const plan::TrajectorySample& along, const std::optional<plan::PathFrame>& path) const;
  /// Tracking, settling or on a stop ramp: the soft limits and the swing feedback apply.
  bool moving_under_plan() const;
  double soft_speed_mps() const;  ///< Vmax·(1 + speed_margin)
  double soft_bridge_speed_mps() const;  ///< the bridge's Vmax·(1 + speed_margin)
  /// The axes below rest_speed_mps (the trolley, and the bridge on a crane with one).
  bool at_rest(const Measurement& m) const;
  /// The measured swing: |θ|, or on a crane with a bridge the total swing φ.
  double swing_rad(const Measurement& m) const;
  /// A position for the log: "x m", or "(x, y) m" on a crane with a bridge.
  std::string position_text(double x_m, double y_m) const;
  /// The reference of the move at move time t: the legs superposed (see the header).
  Reference move_at(const Move& move, double t) const;
  /// The reference of the stop at `clock`.
  Reference stop_at(const Stop& stop, double clock) const;
  /// The move of `order` (its legs with their ends and limits), starting at crane clock `start_s`.
  Move move_of(const MoveOrder& order, double start_s) const;
  /// The swing-free stop of the running move at move time t (see begin_stop).
  Stop plan_stop(double t) const;
  /// The first place the reference `at` (from `from_s` to `to_s`, crane clock or move time)
  /// comes too close to a region of the floor; none with an empty floor.
  std::optional<plan::ClearanceViolation> floor_violation(const std::function<Reference(double)>& at,
                                                          double from_s, double to_s,
                                                          double load_height_m) const;
  void begin_move(MoveOrder order, const Measurement& m, StepOutput& out);
  std::optional<std::string> check_order(const MoveOrder& order, const Measurement& m) const;
  /// The part of check_order for leg `index` of the order: its trajectory (and path: its ends on
  /// the rail and the runway, check_trajectory in the path's coordinate), and that it starts at
  /// (from_x_m, from_y_m) with the cable from_cable_m: the first leg where the trolley (and the
  /// bridge) and the cable are (start_tolerance_m), a later one where the legs before it end and
  /// at the cable of the leg before it (kLegJoinM).
  std::optional<std::string> check_leg(const MoveOrder& order, std::size_t index, double from_x_m,
                                       double from_y_m, double from_cable_m) const;
  /// A route's legs overlapping: the superposed reference within each axis's speed limit, the rail
  /// and the runway, and the swing limit.
  std::optional<std::string> check_overlaps(const Move& move) const;
  void refuse(const std::string& job_id, const std::string& code, const std::string& text, StepOutput& out);
  void begin_stop(const char* why, Severity severity, StepOutput& out);
  void begin_brake(const Measurement* m, bool latch, const std::string& why, Severity severity,
                   StepOutput& out);
  void enter_fault(StepOutput& out);
  void end_move(MoveEnd end, double x_m, double y_m, StepOutput& out);
  void set_mode(Mode mode, StepOutput& out);
  void report(Reported state, StepOutput& out);
  void remember(const std::string& job_id);
  Reference hold_reference(const Measurement& m, double clock);
  /// One axis of the idle hold: its reference this tick, damping the swing rate `swing_rate_radps`
  /// with damping coefficient c, within [min_m, max_m].
  plan::TrajectorySample hold_axis(AxisHold& hold, double swing_rate_radps, double c, double dt, double min_m,
                                   double max_m) const;
  /// Swing feedback (settings.pd.swing): adds the correction to the reference of this tick.
  void correct_for_swing(Reference& ref, const Measurement& m, double clock);
  /// One axis of it: `ref` corrected for the measured swing rate, the speed within ±vmax.
  void correct_axis(plan::TrajectorySample& ref, SwingCorrection& correction, double swing_rate_radps,
                    double c, double dt, double vmax_mps) const;
  bool swing_returned() const;  ///< the correction is back at the plan (1 mm, 1 mm/s)
  /// The idle hold has no swing left to damp (the payload's excursion within half the start
  /// tolerance) and is back at its hold point (within a quarter) and slow: a plan made from the
  /// trolley's position now still starts within the start tolerance when it arrives.
  bool hold_settled(const Measurement& m) const;
  double swing_return_bound_s() const;  ///< longest wait for it after the settle window
  void reset_hold(double x_m, double y_m, double cable_m);
  double update_clock(double now, const Measurement& m);

  ControllerCoreSettings settings_;
  PdController pd_;
  std::optional<PlanarPdController> planar_pd_;  ///< a crane with a bridge: the law of both axes
  Mode mode_ = Mode::kIdle;
  Status status_;

  // commands received since the last step
  std::optional<MoveOrder> pending_order_;
  double pending_order_since_s_ = -1.0;
  std::optional<std::string> pending_cancel_;
  bool pending_estop_ = false, pending_reset_ = false, pending_shutdown_ = false;
  std::string pending_estop_why_ = "emergency stop";  ///< what the log says of the pending stop
  // the supervisor's latch list (supervisor_lists)
  double listing_heard_s_ = -1.0;      ///< the heartbeat judged last
  double released_s_ = -1.0;           ///< when a reset last released the latch (-1: never)
  bool unlisted_since_release_ = false;  ///< a heartbeat after it no longer listed the crane
  bool shutting_down_ = false;

  std::optional<Move> move_;
  std::optional<Stop> stop_;
  std::optional<Brake> brake_;
  bool latched_ = false;           ///< emergency stop latched (Brake is then an e-stop)
  bool brake_reached_rest_ = false;
  std::string stopping_job_;       ///< job of the move a stop / brake is ending

  // supervision
  double last_supervisor_s_ = -1.0;

  // clock and measurement bookkeeping
  bool seen_crane_ = false;
  double crane_now_s_ = 0.0, last_sample_time_s_ = 0.0, last_step_s_ = -1.0;
  AxisHold hold_trolley_, hold_bridge_;
  double hold_cable_m_ = 1.0, hold_ref_clock_s_ = -1.0;
  double fault_cable_m_ = 1.0;
  double last_x_m_ = 0.0, last_y_m_ = 0.0;  ///< newest measured trolley (and bridge) position, fresh or not

  /// The swing feedback's corrections of the trolley's and the bridge's reference, and the clock
  /// of their last update.
  SwingCorrection swing_trolley_, swing_bridge_;
  double swing_clock_s_ = -1.0;

  std::deque<std::string> finished_order_;  ///< remembered job ids, oldest first (bounded)
  std::set<std::string> finished_;
};

}  // namespace crane::control
