#pragma once
// Offline closed loop: the deployed controller (ControllerCore) tracking a trajectory on the
// simulated crane, faster than real time in one process, with optional cancel and emergency-stop
// commands at given move times. Used by `cranectl simulate`, by tests and benchmarks. The crane
// obeys the controller's commands as the deployed simulator does (sim::CraneDrive: brake, command
// age, hoist set-point, drive range, rail end stops `end_stop_overtravel_m` beyond the ends of
// controller.limits' rail, the hoist's range); each command reaches it at once. The controller
// sees the simulated crane's state once per control period (a fresh measurement each tick,
// optionally late and noisy) and its command is held until the next tick. The crane (`crane`) and
// the controller's model (controller.pd.model) are separate: a model error is a difference
// between the two. run_planar_closed_loop is the same for a crane with a bridge, on the exact 3-D
// model (sim::CraneSimulator3D), with a simple brake in place of the drive (see there).
// run_route_closed_loop tracks a route (plan/route.h: several straight legs, perhaps blended at
// the corners) with the tracking law alone (PlanarPdController, or PdController on a crane
// without a bridge) on the same drive, and measures the load's clearance above the floor.

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "crane/control/controller_core.h"
#include "crane/control/pd_controller.h"
#include "crane/plan/floor.h"
#include "crane/plan/path_plan.h"
#include "crane/plan/route.h"
#include "crane/plan/trajectory.h"
#include "crane/sim/crane_drive.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"

namespace crane::control {

struct ClosedLoopSettings {
  double control_rate_hz = 1000.0;  ///< controller update rate (zero-order hold between)
  double sim_step_s = 2.5e-4;       ///< integrator step (≤ one control period)
  double settle_s = 5.0;            ///< time simulated after the planned end, or after a stop's rest
  std::optional<double> cancel_at_s;  ///< cancel the move this long after its start
  std::optional<double> estop_at_s;   ///< emergency-stop the crane this long after the move's start
  double initial_swing_rad = 0.0;     ///< the payload swings this much (at rest) when the move starts
  /// White Gaussian noise on the measured swing: σ on θ [rad] and σ·√(g/L) on θ̇ [rad/s] (the
  /// same relative size at the pendulum's frequency); seeded, so a run is reproducible.
  double sensor_noise_rad = 0.0;
  std::uint64_t noise_seed = 1;
  /// The controller sees the crane's state this late [s] (the telemetry's age on arrival).
  double telemetry_delay_s = 0.0;
  /// The crane's drive (sim::CraneDrive): it brakes when the newest command is this old [s]
  /// (simulator.command_timeout_s; a command arrives every control period), and its rail end
  /// stops sit this far beyond the rail ends [m] (crane.end_stop_overtravel_m).
  double command_timeout_s = 0.1;
  double end_stop_overtravel_m = 0.02;
};

struct ClosedLoopResult {
  double duration_s = 0.0;              ///< planned move duration
  double max_swing_deg = 0.0;           ///< max |θ| over the whole run
  double residual_swing_deg = 0.0;      ///< max |θ| after the planned end (or after the stop's rest)
  double final_position_error_mm = 0.0; ///< |x − xtot| at the end of the run
  double final_position_m = 0.0;        ///< x at the end of the run
  double max_speed_mps = 0.0;           ///< max |ẋ|
  double rms_tracking_error_mm = 0.0;   ///< RMS of x_ref − x over the planned move
  double max_force_n = 0.0;             ///< max |F|
  /// A stop (cancel or emergency stop) was commanded: the time from the command until the
  /// controller reported the trolley at rest [s] (NaN when it never did within the run).
  std::optional<double> stop_time_s;
  double end_swing_amplitude_deg = 0.0; ///< swing amplitude √(θ² + θ̇²·L/g) at the end of the run
  std::string refusal;                  ///< the controller refused the plan: why ("" otherwise)
  Reported final_state = Reported::kIdle;  ///< the controller's state at the end of the run
};

/// One logged control tick.
struct ClosedLoopRecord {
  double time_s;
  plan::TrajectorySample ref;  ///< the move's planned reference at time_s (not a stop's)
  sim::CraneState state;
  double force_n;
  double cable_ref_m;          ///< the hoist set-point of this tick
};

/// The deployed controller core, configured by `controller`, on the simulated crane `crane`.
ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const ControllerCoreSettings& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log = {});

/// Same with a plain PD(+FF) controller and no crane limits beyond the trajectory's own.
ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const PdController& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log = {});

/// What a planar closed loop measured (run_planar_closed_loop).
struct PlanarClosedLoopResult {
  double duration_s = 0.0;               ///< planned move duration
  double max_swing_deg = 0.0;            ///< max total swing φ = acos(cos θx·cos θy) over the run
  double residual_swing_deg = 0.0;       ///< max φ after the planned end (or after the stop's rest)
  double final_position_error_mm = 0.0;  ///< distance in the plane from the path's end at the end of the run
  double max_trolley_speed_mps = 0.0, max_bridge_speed_mps = 0.0;  ///< max |ẋ|, max |ẏ|
  double max_trolley_force_n = 0.0, max_bridge_force_n = 0.0;      ///< max |F_x|, max |F_y|
  /// A stop (cancel or emergency stop) was commanded: the time from the command until the
  /// controller reported both axes at rest [s] (NaN when it never did within the run).
  std::optional<double> stop_time_s;
  std::string refusal;                     ///< the controller refused the plan: why ("" otherwise)
  Reported final_state = Reported::kIdle;  ///< the controller's state at the end of the run
  sim::CraneState3D final_crane;           ///< the crane's state at the end of the run
};

/// One logged control tick of a planar closed loop.
struct PlanarClosedLoopRecord {
  double time_s;
  plan::PlanarSample ref;  ///< the move's planned reference at time_s (not a stop's)
  sim::CraneState3D state;
  double force_n, bridge_force_n;  ///< commanded
  double cable_ref_m;              ///< the hoist set-point of this tick
};

/// The deployed controller core on a simulated crane with a bridge (controller.bridge must be
/// set): the plan `along` on the straight path `path` (a MoveOrder with a path), the crane
/// `crane` (trolley and payload) and `bridge` (the runway axis) driven by sim::CraneDrive as the
/// simulator service drives it (brake on both axes, command age, rail and runway end stops
/// `end_stop_overtravel_m` beyond the ends of controller.limits' rail and controller.bridge's
/// runway, the hoist's range), each command arriving at once. The crane starts at rest at the
/// plan's start (initial_swing_rad as θx). Of `settings` it uses the control rate, the integrator
/// step, settle_s, cancel_at_s, estop_at_s, initial_swing_rad, command_timeout_s and
/// end_stop_overtravel_m; the telemetry is fresh and exact (no delay, no noise).
PlanarClosedLoopResult run_planar_closed_loop(const plan::Trajectory& along, const plan::PathFrame& path,
                                              const ControllerCoreSettings& controller,
                                              const sim::CraneParams& crane, const sim::BridgeParams& bridge,
                                              const ClosedLoopSettings& settings,
                                              const std::function<void(const PlanarClosedLoopRecord&)>& log = {});

/// What a route's closed loop measured: the planar loop's figures (refusal, stop_time_s and
/// final_state stay empty: no controller core runs, nothing is refused or stopped), and the
/// load's clearance above the floor, measured on the simulated state.
struct RouteClosedLoopResult : PlanarClosedLoopResult {
  /// The lowest the load's lowest point came above a region it was over, minus that region's top,
  /// measured on the simulated x, y, cable, θx, θy of every control tick (plan::min_clearance_m)
  /// [m]; +inf when it was over none (or the floor is empty).
  double min_clearance_m = std::numeric_limits<double>::infinity();
};

/// The load the route carries over the floor, for the measured clearance.
struct LoadOverFloor {
  plan::Floor floor;           ///< hoist height, clearance and regions (empty: nothing measured)
  double load_height_m = 0.0;  ///< from the hook to the load's lowest point
};

/// A route (plan::RoutePlan) tracked on the simulated crane: the reference each control tick is
/// route.at(t) mapped to the two travel axes (the swing's second derivatives from the 3-D model,
/// sim::swing_accelerations, on controller.pd.model's pendulum), the law controller.pd's
/// PlanarPdController (controller.bridge's model) or, on a crane without a bridge
/// (controller.bridge empty, the route on y = 0), its PdController; the hoist follows the route's
/// cable. The crane (`crane`, and `bridge` when it has one) obeys through sim::CraneDrive as in
/// run_planar_closed_loop (brake, command age, end stops beyond controller.limits' rail and
/// controller.bridge's runway, the hoist's range), starting at rest at the route's start
/// (initial_swing_rad as θx). The run lasts the route's duration plus settle_s, the reference
/// held at the target after the end. Of `settings` it uses the control rate, the integrator step,
/// settle_s, initial_swing_rad, command_timeout_s and end_stop_overtravel_m; the telemetry is
/// fresh and exact, there is no stop. The payload and pendulum are those of `crane` (truth) and
/// controller.pd.model (belief): an empty hook's travel passes the hook's mass and offset in both.
RouteClosedLoopResult run_route_closed_loop(
    const plan::RoutePlan& route, const ControllerCoreSettings& controller, const sim::CraneParams& crane,
    const std::optional<sim::BridgeParams>& bridge, const ClosedLoopSettings& settings,
    const LoadOverFloor& load = {}, const std::function<void(const PlanarClosedLoopRecord&)>& log = {});

}  // namespace crane::control
