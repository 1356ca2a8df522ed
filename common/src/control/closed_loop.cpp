#include "crane/control/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

namespace crane::control {

ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const ControllerCoreSettings& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log) {
  const auto& task = trajectory.task();
  sim::CraneState initial;
  initial.x_m = task.start_m;
  initial.cable_m = task.cable_start_m;
  initial.theta_rad = settings.initial_swing_rad;
  sim::CraneDrive drive(crane, initial,
                        sim::drive_settings(crane, controller.limits, settings.end_stop_overtravel_m,
                                            settings.command_timeout_s, settings.sim_step_s));
  std::optional<sim::ReceivedCommand> accepted;  // the newest command within the drive's range
  sim::DriveStep drive_step;                     // what the crane's telemetry reports of its drive
  drive_step.braked = true;                      // the crane starts braked
  std::mt19937_64 noise_source(settings.noise_seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  // What the crane's telemetry said at each tick, for a delayed measurement (oldest first).
  std::deque<Measurement> sent;
  ControllerCoreSettings core_settings = controller;
  core_settings.rate_hz = settings.control_rate_hz;
  ControllerCore core(core_settings);
  core.execute(MoveOrder{"offline", trajectory});

  constexpr double kDeg = 180.0 / std::numbers::pi;
  const double period = 1.0 / settings.control_rate_hz;
  const double end = trajectory.duration_s();
  ClosedLoopResult result;
  result.duration_s = end;
  double sum_sq = 0.0;
  long tracked = 0;
  std::optional<double> stop_command_s, rest_s;
  double run_until = end + settings.settle_s;
  // Bounded: the planned move, a stop, and the settle window after whichever ends last.
  const long max_ticks = std::lround(std::ceil((end + 2.0 * settings.settle_s + 120.0) / period));
  for (long i = 0; i < max_ticks; ++i) {
    const double t = i * period;
    // A move's run lasts until the controller reports it done (the settle window, and with swing
    // feedback until its correction is back), a stop's until the settle window after its rest.
    if (t > run_until && (stop_command_s || core.mode() != Mode::kSettling)) break;
    if (!stop_command_s && settings.estop_at_s && t >= *settings.estop_at_s) {
      core.emergency_stop();
      stop_command_s = t;
    } else if (!stop_command_s && settings.cancel_at_s && t >= *settings.cancel_at_s) {
      core.cancel("");
      stop_command_s = t;
    }
    const sim::CraneState& state = drive.state();
    Measurement now;
    now.crane_time_s = drive.time_s();
    now.x_m = state.x_m;
    now.xd_mps = state.xd_mps;
    now.cable_m = state.cable_m;
    now.cabled_mps = state.cabled_mps;
    now.theta_rad = state.theta_rad;
    now.thetad_radps = state.thetad_radps;
    now.braked = drive_step.braked;
    now.end_stop = drive_step.end_stop;
    if (settings.sensor_noise_rad > 0.0) {
      const double length = sim::pendulum(crane, {state.cable_m, 0.0, 0.0}).length_m;
      now.theta_rad += settings.sensor_noise_rad * noise(noise_source);
      now.thetad_radps += settings.sensor_noise_rad * std::sqrt(crane.gravity_mps2 / length) * noise(noise_source);
    }
    sent.push_back(now);
    while (sent.size() > 1 && sent[1].crane_time_s <= now.crane_time_s - settings.telemetry_delay_s + 1e-12) {
      sent.pop_front();
    }
    Measurement m = sent.front();
    m.received_s = t;
    const StepOutput out = core.step(t, m);
    for (const Status& s : out.reports) {
      if (s.refusals > 0 && result.refusal.empty()) result.refusal = s.refusal_code + ": " + s.refusal_text;
      const bool at_rest = s.state == Reported::kStopped || (s.state == Reported::kEmergencyStop && s.trolley_at_rest);
      if (stop_command_s && !rest_s && at_rest) {
        rest_s = t;
        run_until = t + settings.settle_s;
      }
    }
    if (!result.refusal.empty()) break;
    const Command command = out.command.value_or(Command{0.0, state.cable_m, 0.0, 0.0, true});
    const auto ref = trajectory.at(t);
    if (t <= end && !stop_command_s) {
      const double e = ref.x_m - state.x_m;
      sum_sq += e * e;
      ++tracked;
    }
    if (log) log({t, ref, state, command.force_n, command.cable_m});
    result.max_force_n = std::max(result.max_force_n, std::abs(command.force_n));
    // The crane obeys the command as the deployed simulator does (sim::CraneDrive); it arrives at
    // once, on the crane's clock t.
    const sim::DriveCommand drive_command{command.force_n,
                                          {command.cable_m, command.cabled_mps, command.cabledd_mps2},
                                          command.brake};
    if (!drive.problem(drive_command)) accepted = sim::ReceivedCommand{drive_command, drive.time_s(), t};
    drive_step = drive.advance(accepted, period, t);
    const auto& next = drive.state();
    const double swing_deg = std::abs(next.theta_rad) * kDeg;
    result.max_swing_deg = std::max(result.max_swing_deg, swing_deg);
    result.max_speed_mps = std::max(result.max_speed_mps, std::abs(next.xd_mps));
    const bool after = stop_command_s ? rest_s.has_value() : t + period >= end;
    if (after) result.residual_swing_deg = std::max(result.residual_swing_deg, swing_deg);
  }
  result.final_position_m = drive.state().x_m;
  {
    const sim::CraneState& last = drive.state();
    const double length = sim::pendulum(crane, {last.cable_m, 0.0, 0.0}).length_m;
    result.end_swing_amplitude_deg =
        std::sqrt(last.theta_rad * last.theta_rad + last.thetad_radps * last.thetad_radps * length / crane.gravity_mps2) *
        kDeg;
  }
  result.final_position_error_mm = std::abs(drive.state().x_m - task.target_m) * 1e3;
  result.rms_tracking_error_mm = tracked > 0 ? std::sqrt(sum_sq / tracked) * 1e3 : 0.0;
  if (stop_command_s) {
    result.stop_time_s = rest_s ? *rest_s - *stop_command_s : std::numeric_limits<double>::quiet_NaN();
  }
  result.final_state = core.status().state;
  return result;
}

ClosedLoopResult run_closed_loop(const plan::Trajectory& trajectory, const PdController& controller,
                                 const sim::CraneParams& crane, const ClosedLoopSettings& settings,
                                 const std::function<void(const ClosedLoopRecord&)>& log) {
  ControllerCoreSettings core;
  core.pd = controller.settings();
  // No crane limits beyond what the trajectory itself needs (its own speed, swing and cable).
  core.limits = plan::CraneLimits{};
  core.limits.trolley_speed_max_mps = plan::CraneLimits::kNone;
  core.limits.hoist_speed_max_mps = plan::CraneLimits::kNone;
  core.limits.swing_limit_rad = std::numbers::pi / 2.0 - 1e-6;
  core.limits.gravity_mps2 = crane.gravity_mps2;
  core.settle_s = settings.settle_s;
  core.telemetry_timeout_s = std::numeric_limits<double>::infinity();
  return run_closed_loop(trajectory, core, crane, settings, log);
}

}  // namespace crane::control

namespace crane::control {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

/// The simulated crane of the planar and route loops: sim::CraneDrive (with a bridge, or one axis)
/// as the simulator service drives it, what its telemetry tells the controller each tick, and the
/// figures both loops report of its motion. One tick: measure(), the law's command, apply().
class OfflineCrane {
 public:
  OfflineCrane(const sim::CraneParams& crane, const std::optional<sim::BridgeParams>& bridge,
               const sim::CraneState3D& initial, const plan::CraneLimits& limits,
               const plan::RunwayLimits& runway, const ClosedLoopSettings& settings)
      : drive_(make_drive(crane, bridge, initial, limits, runway, settings)) {
    step_.braked = true;  // the crane starts braked
  }

  sim::CraneState3D state() const { return drive_.state3d(); }

  /// The crane's telemetry at the caller's clock `t`: fresh and exact.
  Measurement measure(double t) const {
    const sim::CraneState3D state = drive_.state3d();
    Measurement m;
    m.crane_time_s = drive_.time_s();
    m.x_m = state.x_m;
    m.xd_mps = state.xd_mps;
    m.y_m = state.y_m;
    m.yd_mps = state.yd_mps;
    m.cable_m = state.cable_m;
    m.cabled_mps = state.cabled_mps;
    m.theta_rad = state.theta_x_rad;
    m.thetad_radps = state.theta_xd_radps;
    m.theta_y_rad = state.theta_y_rad;
    m.theta_yd_radps = state.theta_yd_radps;
    m.braked = step_.braked;
    m.end_stop = step_.end_stop;
    m.end_stop_y = step_.end_stop_y;
    m.received_s = t;
    return m;
  }

  /// The crane obeys `command` (arriving at once, on the crane's clock `t`) for one `period`;
  /// `after_end`: the tick counts towards the residual swing. Updates `result`'s maxima.
  void apply(const Command& command, double period, double t, bool after_end,
             PlanarClosedLoopResult& result) {
    const sim::DriveCommand drive_command{command.force_n,
                                          {command.cable_m, command.cabled_mps, command.cabledd_mps2},
                                          command.brake,
                                          command.bridge_force_n};
    if (!drive_.problem(drive_command)) accepted_ = sim::ReceivedCommand{drive_command, drive_.time_s(), t};
    step_ = drive_.advance(accepted_, period, t);
    result.max_trolley_force_n = std::max(result.max_trolley_force_n, std::abs(step_.applied_force_n));
    result.max_bridge_force_n = std::max(result.max_bridge_force_n, std::abs(step_.applied_bridge_force_n));
    const sim::CraneState3D next = drive_.state3d();
    const double swing_deg = sim::total_swing(next.theta_x_rad, next.theta_y_rad) * kDegPerRad;
    result.max_swing_deg = std::max(result.max_swing_deg, swing_deg);
    result.max_trolley_speed_mps = std::max(result.max_trolley_speed_mps, std::abs(next.xd_mps));
    result.max_bridge_speed_mps = std::max(result.max_bridge_speed_mps, std::abs(next.yd_mps));
    if (after_end) result.residual_swing_deg = std::max(result.residual_swing_deg, swing_deg);
  }

  /// The end of the run: the final state, and the distance in the plane from (x, y).
  void finish(double target_x_m, double target_y_m, PlanarClosedLoopResult& result) const {
    result.final_crane = drive_.state3d();
    result.final_position_error_mm =
        std::hypot(result.final_crane.x_m - target_x_m, result.final_crane.y_m - target_y_m) * 1e3;
  }

 private:
  static sim::CraneDrive make_drive(const sim::CraneParams& crane,
                                    const std::optional<sim::BridgeParams>& bridge,
                                    const sim::CraneState3D& initial, const plan::CraneLimits& limits,
                                    const plan::RunwayLimits& runway, const ClosedLoopSettings& settings) {
    // The crane obeys as the deployed simulator makes it obey (sim::CraneDrive: brake on both
    // axes, command age, end stops on the rail and the runway, the hoist's range).
    if (!bridge) {
      sim::CraneState one_axis;
      one_axis.x_m = initial.x_m;
      one_axis.cable_m = initial.cable_m;
      one_axis.theta_rad = initial.theta_x_rad;
      return sim::CraneDrive(crane, one_axis,
                             sim::drive_settings(crane, limits, settings.end_stop_overtravel_m,
                                                 settings.command_timeout_s, settings.sim_step_s));
    }
    return sim::CraneDrive(
        crane, *bridge, initial,
        sim::drive_settings(crane, *bridge, limits, runway, settings.end_stop_overtravel_m,
                            settings.end_stop_overtravel_m, settings.command_timeout_s, settings.sim_step_s));
  }

  sim::CraneDrive drive_;
  std::optional<sim::ReceivedCommand> accepted_;  // the newest command within the drive's range
  sim::DriveStep step_;                           // what the crane's telemetry reports of its drive
};

}  // namespace

PlanarClosedLoopResult run_planar_closed_loop(const plan::Trajectory& along, const plan::PathFrame& path,
                                              const ControllerCoreSettings& controller,
                                              const sim::CraneParams& crane, const sim::BridgeParams& bridge,
                                              const ClosedLoopSettings& settings,
                                              const std::function<void(const PlanarClosedLoopRecord&)>& log) {
  const plan::PlanarSample start = path.map(along.at(0.0));
  const plan::PlanarSample target = path.map(along.at(along.duration_s()));
  sim::CraneState3D initial;
  initial.x_m = start.x_m;
  initial.y_m = start.y_m;
  initial.cable_m = start.cable_m;
  initial.theta_x_rad = settings.initial_swing_rad;
  const plan::RunwayLimits runway = controller.bridge ? controller.bridge->runway : plan::RunwayLimits{};
  OfflineCrane plant(crane, bridge, initial, controller.limits, runway, settings);
  ControllerCoreSettings core_settings = controller;
  core_settings.rate_hz = settings.control_rate_hz;
  ControllerCore core(core_settings);
  core.execute(MoveOrder{"offline", along, 0.0, path});

  const double period = 1.0 / settings.control_rate_hz;
  const double end = along.duration_s();
  PlanarClosedLoopResult result;
  result.duration_s = end;
  std::optional<double> stop_command_s, rest_s;
  double run_until = end + settings.settle_s;
  const long max_ticks = std::lround(std::ceil((end + 2.0 * settings.settle_s + 120.0) / period));
  for (long i = 0; i < max_ticks; ++i) {
    const double t = i * period;
    if (t > run_until && (stop_command_s || core.mode() != Mode::kSettling)) break;
    if (!stop_command_s && settings.estop_at_s && t >= *settings.estop_at_s) {
      core.emergency_stop();
      stop_command_s = t;
    } else if (!stop_command_s && settings.cancel_at_s && t >= *settings.cancel_at_s) {
      core.cancel("");
      stop_command_s = t;
    }
    const sim::CraneState3D state = plant.state();
    const StepOutput out = core.step(t, plant.measure(t));
    for (const Status& s : out.reports) {
      if (s.refusals > 0 && result.refusal.empty()) result.refusal = s.refusal_code + ": " + s.refusal_text;
      const bool at_rest =
          s.state == Reported::kStopped || (s.state == Reported::kEmergencyStop && s.trolley_at_rest);
      if (stop_command_s && !rest_s && at_rest) {
        rest_s = t;
        run_until = t + settings.settle_s;
      }
    }
    if (!result.refusal.empty()) break;
    const Command command = out.command.value_or(Command{0.0, state.cable_m, 0.0, 0.0, true});
    if (log) log({t, path.map(along.at(t)), state, command.force_n, command.bridge_force_n, command.cable_m});
    const bool after = stop_command_s ? rest_s.has_value() : t + period >= end;
    plant.apply(command, period, t, after, result);
  }
  plant.finish(target.x_m, target.y_m, result);
  if (stop_command_s) {
    result.stop_time_s = rest_s ? *rest_s - *stop_command_s : std::numeric_limits<double>::quiet_NaN();
  }
  result.final_state = core.status().state;
  return result;
}

namespace {

/// The reference of each travel axis for the route's sample `p` (the law's inputs): position,
/// speed, acceleration and swing of the axis, the cable, and the swing's second derivatives by
/// the 3-D model (E1)/(E2) on the model's pendulum, as ControllerCore maps a plan along a path.
std::pair<plan::TrajectorySample, plan::TrajectorySample> on_axes(const plan::PlanarSample& p,
                                                                  const sim::CraneParams& model) {
  plan::TrajectorySample trolley;
  trolley.time_s = p.time_s;
  trolley.x_m = p.x_m;
  trolley.xd_mps = p.xd_mps;
  trolley.xdd_mps2 = p.xdd_mps2;
  trolley.theta_rad = p.theta_x_rad;
  trolley.thetad_radps = p.theta_xd_radps;
  trolley.cable_m = p.cable_m;
  trolley.cabled_mps = p.cabled_mps;
  trolley.cabledd_mps2 = p.cabledd_mps2;
  plan::TrajectorySample bridge = trolley;
  bridge.x_m = p.y_m;
  bridge.xd_mps = p.yd_mps;
  bridge.xdd_mps2 = p.ydd_mps2;
  bridge.theta_rad = p.theta_y_rad;
  bridge.thetad_radps = p.theta_yd_radps;
  const model::Cable pendulum = sim::pendulum(model, {p.cable_m, p.cabled_mps, p.cabledd_mps2});
  std::tie(trolley.thetadd_radps2, bridge.thetadd_radps2) =
      sim::swing_accelerations(p.theta_x_rad, p.theta_xd_radps, p.theta_y_rad, p.theta_yd_radps, p.xdd_mps2,
                               p.ydd_mps2, pendulum, model.gravity_mps2);
  return {trolley, bridge};
}

/// The route's reference at `t`, held at rest at the target after the end.
plan::PlanarSample route_reference(const plan::RoutePlan& route, double t) {
  plan::PlanarSample p = route.at(std::min(t, route.duration_s()));
  if (t > route.duration_s()) {
    p.xd_mps = p.xdd_mps2 = p.yd_mps = p.ydd_mps2 = 0.0;
    p.theta_x_rad = p.theta_y_rad = p.theta_xd_radps = p.theta_yd_radps = 0.0;
    p.swing_rad = p.swing_rate_radps = 0.0;
    p.cabled_mps = p.cabledd_mps2 = 0.0;
  }
  p.time_s = t;
  return p;
}

/// The simulated state as a sample of the plane, for the floor (plan::min_clearance_m).
plan::PlanarSample as_sample(const sim::CraneState3D& state, double t) {
  plan::PlanarSample s;
  s.time_s = t;
  s.x_m = state.x_m;
  s.y_m = state.y_m;
  s.cable_m = state.cable_m;
  s.theta_x_rad = state.theta_x_rad;
  s.theta_y_rad = state.theta_y_rad;
  return s;
}

}  // namespace

RouteClosedLoopResult run_route_closed_loop(const plan::RoutePlan& route,
                                            const ControllerCoreSettings& controller,
                                            const sim::CraneParams& crane,
                                            const std::optional<sim::BridgeParams>& bridge,
                                            const ClosedLoopSettings& settings, const LoadOverFloor& load,
                                            const std::function<void(const PlanarClosedLoopRecord&)>& log) {
  const plan::PlanarSample start = route.at(0.0);
  const plan::PlanarSample target = route.at(route.duration_s());
  sim::CraneState3D initial;
  initial.x_m = start.x_m;
  initial.y_m = start.y_m;
  initial.cable_m = start.cable_m;
  initial.theta_x_rad = settings.initial_swing_rad;
  const bool planar = controller.bridge && bridge;
  const plan::RunwayLimits runway = controller.bridge ? controller.bridge->runway : plan::RunwayLimits{};
  OfflineCrane plant(crane, planar ? bridge : std::optional<sim::BridgeParams>{}, initial, controller.limits,
                     runway, settings);
  const PdController trolley_law(controller.pd);
  const std::optional<PlanarPdController> planar_law =
      planar ? std::optional(PlanarPdController(controller.pd, controller.bridge->model)) : std::nullopt;

  const double period = 1.0 / settings.control_rate_hz;
  const double end = route.duration_s();
  RouteClosedLoopResult result;
  result.duration_s = end;
  std::vector<plan::PlanarSample> simulated;  // the crane's states, for the measured clearance
  const long ticks = std::lround(std::ceil((end + settings.settle_s) / period));
  for (long i = 0; i <= ticks; ++i) {
    const double t = i * period;
    const sim::CraneState3D state = plant.state();
    if (!load.floor.empty()) simulated.push_back(as_sample(state, t));
    const plan::PlanarSample ref = route_reference(route, t);
    const auto [trolley_ref, bridge_ref] = on_axes(ref, controller.pd.model);
    Command command{0.0, ref.cable_m, ref.cabled_mps, ref.cabledd_mps2, false, 0.0};
    if (planar_law) {
      const PlanarPdController::Forces f =
          planar_law->update(trolley_ref, bridge_ref, state.x_m, state.xd_mps, state.y_m, state.yd_mps);
      command.force_n = f.trolley_n;
      command.bridge_force_n = f.bridge_n;
    } else {
      command.force_n = trolley_law.update(trolley_ref, state.x_m, state.xd_mps);
    }
    if (log) log({t, ref, state, command.force_n, command.bridge_force_n, command.cable_m});
    plant.apply(command, period, t, t + period >= end, result);
  }
  if (!load.floor.empty()) {
    simulated.push_back(as_sample(plant.state(), (ticks + 1) * period));
    result.min_clearance_m = plan::min_clearance_m(load.floor, simulated, load.load_height_m);
  }
  plant.finish(target.x_m, target.y_m, result);
  result.final_state = Reported::kIdle;
  return result;
}

}  // namespace crane::control
